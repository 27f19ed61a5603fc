"""The co-simulation master (fmpy): one master for any system of units and connections.

The system (orchestrator/system.py) is data: units and connections.  The master
derives the step order from the connections and the units' direct feedthrough,
lays every unit's outputs side by side on one bus (the record's row), gathers
each unit's inputs from it by index (summing several outputs into one input),
and steps the units with a loop generated for the graph (:func:`_compile_loop`).
The built-in ship template is hull -> controller -> wing, forces back to the hull.

Coupling and its delay
----------------------
Each macro step t -> t + h:

* ``gauss-seidel`` (default): units step in the derived order, each from the
  bus as the units before it left it.  For the ship: the hull steps with the
  wing force held from t (zero-order hold: it has no direct feedthrough, so it
  goes first); the controller then sees the hull at t + h and commands
  theta(t + h); the wing sees both and returns the force at t + h, which the
  hull holds over the next step.  The only lag is that hold: an O(h) coupling
  error (first order; the hull's own integration is exact).
* ``jacobi``: all units step at once from the outputs at t (as libcosim's
  fixed-step algorithm does), so the controller and the wing also see the
  hull one step late: one extra step of lag, still O(h).

docs/orchestrator.md reports the step-size study (error against h/4).
"""

from __future__ import annotations

import ctypes
import math
import os
from collections import deque
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks

from flapfoil.fmus.fmu_support import MASTER_LOGS

from . import foreign, kinds
from flapfoil.files import OutputError, atomic_write

from .observers import events
from .observers.checkpoints import CheckpointEvery
from .observers.pacing import RealTimePacer
from .observers.progress import InterruptGuard, Progress, ProgressAndInterrupt, RunInterrupted
from .observers.recording import Recorder
from .observers.watchdog import UnitWatchdog
from .scenario import Scenario, ScenarioError
from .sea import sea_parameters
from .system import System, Unit, expand_connections, step_order
from .system_files import scenario_system


class CoSimulationError(RuntimeError):
    """A unit failed during the run: names the unit and the simulated time."""

    def __init__(self, unit, time, message):
        super().__init__(f"unit {unit!r} at t = {time:.4f} s: {message}")
        self.unit, self.time, self.message = unit, time, message


class FMIStatusError(RuntimeError):
    """An FMI call returned error or fatal: the unit, the call and the status."""

    STATUS = {2: "discard", 3: "error", 4: "fatal", 5: "pending"}

    def __init__(self, unit, call, status):
        super().__init__(f"{call} returned {self.STATUS.get(status, status)} ({status})")
        self.unit, self.call, self.status = unit, call, status


#: instances that may not be freed (after fmi2Fatal), kept referenced so their callbacks stay valid
_ABANDONED = []


def _forget_stale_embedded_modules():
    """Drop flapfoil FMUs' embedded modules whose files are gone from sys.modules.

    All pythonfmu FMUs in a process share sys.modules, and an FMU's embedded package (same content hash,
    same name) is imported once, from the first extraction that ran it.  If that extraction was another
    master's temporary folder (libcosim's, removed after its run), the module's data files (the airfoil
    tables the wing reads at initialisation) are gone with it: the next instance imports afresh from its
    own resources instead.  Instances already running keep the module objects they hold.
    """
    import sys

    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if name.startswith("flapfoil_") and path and not os.path.exists(path):
            del sys.modules[name]


class FMUUnit:
    """One FMU instance with batched, preallocated setReal/getReal (a thin layer over fmpy's FMI calls)."""

    def __init__(self, name, fmu_path, unzipdir, inputs=(), outputs=(), role_names=None, stepwise=None):
        """stepwise: how many of ``outputs`` (the first ones) the step loop reads every step, those another
        unit needs; the rest only when the master records (None: all of them every step)."""
        self.name = name
        self.fmu_path = str(fmu_path)
        self.md = read_model_description(str(fmu_path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        names = role_names or {}
        self.input_names = [names.get(r, r) for r in inputs]
        self.output_names = [names.get(r, r) for r in outputs]
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipdir),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self._in_vr = self._vr_array(self.input_names)
        self._out_vr = self._vr_array(self.output_names)
        self._n_in, self._n_out = len(self.input_names), len(self.output_names)
        self._n_step = self._n_out if stepwise is None else int(stepwise)
        if not 0 <= self._n_step <= self._n_out:
            raise ValueError(f"unit {name!r}: stepwise = {stepwise!r}: expected 0 to {self._n_out} outputs")
        self._n_rec = self._n_out - self._n_step
        # the recorded-only outputs: a view into the tail of the value references (one getReal at a record)
        self._rec_vr = (ctypes.c_uint * self._n_rec).from_buffer(self._out_vr,
                                                                 self._n_step * ctypes.sizeof(ctypes.c_uint))
        self._in_val = (ctypes.c_double * len(self.input_names))()
        self._out_val = (ctypes.c_double * len(self.output_names))()
        self._rec_val = (ctypes.c_double * self._n_rec).from_buffer(self._out_val,
                                                                     self._n_step * ctypes.sizeof(ctypes.c_double))
        self.outputs = np.ctypeslib.as_array(self._out_val) if self.output_names else np.zeros(0)
        self.inputs = np.ctypeslib.as_array(self._in_val) if self.input_names else np.zeros(0)
        self.instantiated = False

    def bind_outputs(self, bus, offset):
        """Make this unit's output buffer a slice of the master's bus (one ctypes array for all units),
        so fmi2GetReal writes straight into it: no copies between units and the record."""
        n = self._n_out
        size = ctypes.sizeof(ctypes.c_double)
        self._out_val = (ctypes.c_double * n).from_buffer(bus, offset * size)
        self._rec_val = (ctypes.c_double * self._n_rec).from_buffer(bus, (offset + self._n_step) * size)
        self.outputs = np.ctypeslib.as_array(self._out_val) if n else np.zeros(0)

    def _vr_array(self, names):
        arr = (ctypes.c_uint * len(names))()
        for i, n in enumerate(names):
            arr[i] = self.variables[n].valueReference
        return arr

    def _logger(self, env, instance, status, category, message):
        try:
            text = message.decode("utf-8", "replace") if message else ""
        except Exception:
            text = repr(message)
        self.messages.append(text)
        if status >= 3:  # fmi2Error: what the unit says went wrong, for the one-line report
            self.last_error = text

    def instantiate(self):
        # our own logger callback keeps the FMU's messages (tracebacks of failing slaves) for the error report
        self.messages = deque(maxlen=20)
        self.last_error = ""
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        os.environ[MASTER_LOGS] = "1"  # flapfoil's slaves need not also print their failures to stderr
        if self.runs_python():
            _forget_stale_embedded_modules()
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.instantiated = True
        self.worst_status = 0
        # the per-step calls go straight to the FMU's C functions (fmpy set their argtypes);
        # the status is checked here, where the unit and the call are known
        self._c = self.slave.component
        self._set_real, self._get_real, self._do_step = self._step_functions()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()

    def runs_python(self):
        """True for an FMU exported by pythonfmu: its C side takes the GIL for every call."""
        return "pythonfmu" in (self.md.generationTool or "").lower()

    def _step_functions(self):
        """fmi2SetReal, fmi2GetReal, fmi2DoStep of the loaded FMU for the per-step calls.

        ctypes releases the GIL around a foreign call, and a pythonfmu FMU's first act is to take
        it back: for those FMUs the same library is also opened as a ``ctypes.PyDLL`` (same handle,
        calls made holding the GIL), which saves the hand-over twice per call.  Any other FMU is
        called as fmpy loaded it, with the GIL released.
        """
        dll = self.slave.dll
        if not self.runs_python():
            return dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
        self._pydll = ctypes.PyDLL(dll._name)
        out = []
        for name in ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep"):
            f, loaded = getattr(self._pydll, name), getattr(dll, name)
            f.argtypes, f.restype = loaded.argtypes, loaded.restype
            out.append(f)
        return tuple(out)

    def set_parameters(self, params):
        for key, value in params.items():
            var = self.variables.get(key)
            if var is None:
                raise ScenarioError(f"{self.name} FMU {self.fmu_path}: no variable {key!r} to set")
            vr = [var.valueReference]
            if var.type == "Real":
                self.slave.setReal(vr, [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                self.slave.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                self.slave.setBoolean(vr, [bool(value)])
            else:
                self.slave.setString(vr, [str(value)])

    def exit_initialization(self):
        self.slave.exitInitializationMode()

    def _check(self, status, call):
        if status > 1:  # fmi2Warning = 1
            self.worst_status = max(self.worst_status, status)
            raise FMIStatusError(self.name, call, status)

    # the per-step calls: status checked inline (> fmi2Warning is a failure)
    def push(self):
        if self._n_in:
            status = self._set_real(self._c, self._in_vr, self._n_in, self._in_val)
            if status > 1:
                self._check(status, "fmi2SetReal")

    def pull(self):
        if self._n_out:
            status = self._get_real(self._c, self._out_vr, self._n_out, self._out_val)
            if status > 1:
                self._check(status, "fmi2GetReal")
        return self.outputs

    def step(self, t, h):
        status = self._do_step(self._c, t, h, 1)
        if status > 1:
            self._check(status, "fmi2DoStep")

    def close(self):
        """Terminate and free, as far as the FMI state machine allows after an error.

        After fmi2Error only fmi2FreeInstance may be called; after fmi2Fatal nothing may be called
        on the instance, so it is left as it is (and its logger callback kept alive for good).
        """
        if not self.instantiated:
            self._remove_extraction()
            return
        self.instantiated = False
        if self.worst_status >= 4:
            _ABANDONED.append((self.slave, self._callbacks))
            return
        if self.worst_status < 3:
            try:
                self.slave.terminate()
            except Exception:
                pass
        try:
            self.slave.freeInstance()
        except Exception:
            _ABANDONED.append((self.slave, self._callbacks))
            return
        self._remove_extraction()

    def _remove_extraction(self):
        folder = getattr(self, "cleanup_dir", None)
        if folder:
            import shutil

            shutil.rmtree(folder, ignore_errors=True)
            self.cleanup_dir = None


@dataclass
class RunRecord:
    """The recorded values, every ``interval`` seconds (simulation.output_interval, a whole number of macro
    steps): time and one column per recorded variable."""

    time: np.ndarray
    columns: dict = field(default_factory=dict)
    interval: float = 0.0  # s between records
    step: float = 0.0  # the macro step [s]
    wall_time: float = 0.0
    failed: str = ""
    steps_done: int = 0
    interrupted: bool = False  # Ctrl-C: ``failed`` says when; the partial record is kept
    pacing: dict = field(default_factory=dict)  # simulation.realtime: how the run kept to the wall clock
    #: per column, (unit, description) as the unit's model description gives them (its kind adds what it lacks)
    attributes: dict = field(default_factory=dict)

    @property
    def status(self):
        return "interrupted" if self.interrupted else "failed" if self.failed else "ok"


@dataclass
class UnitPlan:
    """One unit of a system as the master runs it: its FMU, what it reads from the bus and writes to it."""

    unit: Unit
    fmu: Path
    unzip: Path
    interface: dict  # name in the system -> Variable
    inputs: list  # connected inputs (names in the system)
    sources: list  # per input: the bus indices summed into it, in connection order
    outputs: list  # outputs on the bus (names in the system): those connections read first, then recorded-only
    parameters: dict  # FMU variable name -> value
    feedthrough: bool
    cleanup: bool = False
    stepwise: int = 0  # how many of ``outputs`` (the first) a connection reads: read every step, the rest per record
    every: int = 1  # the unit steps every so many macro steps (its own communication step, Unit.step)


@dataclass
class _Position:
    """Where a run is, for the report of a failure: the unit (or the work) in hand, the time, the steps done."""

    unit: str
    t: float = 0.0
    steps: int = 0


class CoSimulation:
    """Builds, connects and steps the units of one scenario's system (the built-in ship template, or the
    scenario's ``system:``)."""

    def __init__(self, scenario: Scenario, db, *, cache_root=None, system=None, source="scenario"):
        self.scenario = scenario
        self.db = db
        self.cache_root = cache_root
        self.length = float(db.dataset.attrs.get("length_m", 50.0))
        try:  # a stored speed within 1e-3 m/s, or any speed between the stored ones
            self.speed = db.resolve_speed(scenario.ship.speed, "key 'ship.speed_kn'")
        except ValueError as err:
            raise ScenarioError(f"{source}: {err}") from None
        self.x_r, self.z_r = db.rotation_centre
        self._system = system
        self.source = source  # where the scenario came from, for error messages

    @property
    def system(self) -> System:
        if self._system is None:
            self._system = scenario_system(self.scenario, self.source)
        return self._system

    def unit_parameters(self, unit: Unit, system: System, interface, connections):
        """A unit's parameter values (names in the system): what its kind takes from the scenario, then the
        unit's own ``parameters``."""
        kind = kinds.kind_of(unit)
        params = kind.parameters(unit, self, system, interface, connections)
        sea = {k: v for k, v in self.sea_given().items() if k in interface}
        if unit.from_file:  # the file's values, and the sea the scenario gives over them
            return {**params, **unit.parameters, **sea}
        return {**params, **(sea if kind.takes_given_sea else {}), **unit.parameters}

    def sea_given(self):
        """The FMU sea parameters of the ``sea:`` keys the scenario gives (in the file, by extends or --set)."""
        given = self.scenario.sea.model_fields_set
        p = sea_parameters(self.scenario, self.length)
        keys = {"kind": ["sea_state_kind"], "spectrum": ["sea_state_kind"], "hs": ["significant_wave_height"],
                "tp": ["peak_period"], "gamma": ["gamma"], "components": ["n_components"], "seed": ["seed"],
                "ramp": ["ramp_duration"], "omega_min_factor": ["omega_min_factor"],
                "omega_max_factor": ["omega_max_factor"], "height": ["regular_wave_height"],
                "wavelength_over_length": ["regular_wave_frequency"], "heading_deg": ["heading_deg"],
                "spreading_s": ["spreading_s"]}
        return {k: p[k] for field in given for k in keys.get(field, [])}

    # --- the system as the master runs it --------------------------------------
    def plan(self, system: System):
        """Resolve a system: FMUs, interfaces, checked connections, the bus and its gather indices, the
        step order.  Raises ScenarioError (naming the unit or the connection) before anything runs."""
        plans = {}
        for name, unit in system.units.items():
            fmu, unzip, cleanup, md = kinds.kind_of(unit).fmu(unit, self, f"{system.source}: unit {name!r}")
            interface = foreign.interface(md, unit.variables)
            outputs = md.outputs
            feedthrough = any(o.dependencies is None or any(d.causality == "input" for d in o.dependencies)
                              for o in outputs)
            plans[name] = UnitPlan(unit, fmu, unzip, interface, [], [], [], {}, feedthrough, cleanup)
        interfaces = {n: p.interface for n, p in plans.items()}
        connections = expand_connections(system, interfaces)
        # the bus: every unit's recorded and connected outputs side by side, those a connection reads first
        # (read every step), then those only recorded (read when the master records: simulation.output_interval)
        for name, p in plans.items():
            recorded = kinds.kind_of(p.unit).recorded_outputs(p.unit, self, p.interface)
            read = {c.output for c in connections if c.source == name}
            every = list(recorded) + [v for v in dict.fromkeys(c.output for c in connections if c.source == name)
                                      if v not in recorded]
            p.outputs = [v for v in every if v in read] + [v for v in every if v not in read]
            p.stepwise = sum(v in read for v in every)
            p.every = self.steps_per_unit_step(p.unit, system.source)
            if p.every > 1:  # its outputs change only when it steps: all read then, none at a record
                p.stepwise = len(p.outputs)
        offset, index = 0, {}
        for name, p in plans.items():
            for v in p.outputs:
                index[(name, v)] = offset
                offset += 1
        for c in connections:
            p = plans[c.target]
            if c.input not in p.inputs:
                p.inputs.append(c.input)
                p.sources.append([])
            p.sources[p.inputs.index(c.input)].append(index[(c.source, c.output)])
        for name, p in plans.items():
            values = self.unit_parameters(p.unit, system, p.interface, connections)
            connected = set(p.inputs)
            for key, value in values.items():
                v = p.interface.get(key)
                if v is None or v.causality not in ("parameter", "input"):
                    raise ScenarioError(f"{system.source}: unit {name!r}: no parameter {key!r} to set; expected "
                                        f"one of {', '.join(n for n, x in p.interface.items() if x.causality == 'parameter')}")
                if key in connected:
                    raise ScenarioError(f"{system.source}: unit {name!r}: {key!r} is given a value and is "
                                        "connected; expected one or the other")
                p.parameters[v.name] = value
        order = step_order(system, connections, {n: p.feedthrough for n, p in plans.items()})
        return plans, connections, order

    def steps_per_unit_step(self, unit: Unit, source="scenario"):
        """How many macro steps (simulation.step) the unit's own communication step spans: 1, or the whole
        number ``unit.step`` / simulation.step (refused when it is not one)."""
        if unit.step is None:
            return 1
        h = self.scenario.simulation.step
        m = int(round(unit.step / h))
        if m < 1 or abs(m * h - unit.step) > 1e-9 * unit.step:
            raise ScenarioError(f"{source}: unit {unit.name!r}: step {unit.step!r} s; expected a whole multiple of "
                                f"simulation.step = {h!r} s")
        return m

    def _units(self, plans):
        units = {}
        for name, p in plans.items():
            mapping = dict(p.unit.variables)
            unzip = _extract_for_run(p.fmu, name) if p.cleanup else p.unzip
            u = FMUUnit(name, p.fmu, unzip, p.inputs, p.outputs, role_names=mapping, stepwise=p.stepwise)
            if p.cleanup:
                u.cleanup_dir = unzip  # extracted for this run only
            units[name] = u
        return units

    # --- the run ------------------------------------------------------------------
    def run(self, with_wing=None, progress=False, duration=None, checkpoint=None, checkpoint_every=600.0,
            resume=None):
        """Step the units over the scenario's duration; returns a :class:`RunRecord` (never raises on a
        unit's failure: the record says ``failed`` and why).

        with_wing=False runs the system without its wings and controllers (the bare hull in the same sea);
        checkpoint: a :class:`Checkpoint` saved every ``checkpoint_every`` simulated seconds;
        resume: a :class:`Checkpoint` to continue from (same scenario).
        The step loop calls the run's observers (:mod:`.observers`): the recorder, the progress bar and the
        Ctrl-C flag, the checkpoints, the pacer and the watchdog, each only when the run has it.
        """
        s = self.scenario.simulation
        system = self.system if with_wing is not False else self.system.without_wings()
        duration = s.duration if duration is None else duration
        h = s.step
        n = int(round(duration / h))
        # outputs no connection reads are read only when the run records, every `stride` steps
        stride = max(1, int(round(s.output_interval / h)))
        plans, connections, order = self.plan(system)
        units = self._units(plans)
        names = [f"{name}.{v}" for name, p in plans.items() for v in p.outputs]
        bus = self._bus(plans, units, len(names))
        stepping = [units[name] for name in order.units]
        gathers = [_Gather(units[name], plans[name]) for name in order.units]
        recorder = Recorder(names, n, stride, h)
        record = RunRecord(time=recorder.time, interval=stride * h, step=h,
                           attributes={f"{name}.{v}": kinds.kind_of(p.unit).variable_attributes(v, p.interface[v])
                                       for name, p in plans.items() for v in p.outputs})
        jacobi = s.algorithm == "jacobi"
        bar = Progress(duration, progress)
        t_wall = time.perf_counter()
        at = _Position(order.units[0])  # the unit in hand, the time and the steps done: whom a failure names
        guard = InterruptGuard().__enter__()
        watchdog = UnitWatchdog(s.unit_timeout).__enter__() if s.unit_timeout else None
        # hardware in the loop: the run with the system's controllers paced to the wall clock (not the bare hull's)
        pacer = RealTimePacer(s.realtime, h, n) if s.realtime and with_wing is not False else None
        try:
            start = self._initialise(units, stepping, gathers, plans, bus, recorder, resume, jacobi, at)
            observers = [ProgressAndInterrupt(bar, guard, start)]
            if checkpoint is not None:  # a checkpoint falls on a record: the record up to it is whole
                every = stride * max(1, int(round(checkpoint_every / (stride * h))))
                observers.append(CheckpointEvery(checkpoint, every, n, h, units, recorder, start))

            def check_finite(k, t_now):
                self._check_finite(bus, names, t_now)

            where = [order.units.index(at.unit) if at.unit in order.units else 0, start]
            loop = _compile_loop(stepping, gathers, jacobi, bus, recorder.data, check_finite, events(observers),
                                 where, watchdog, pacer, stride, [plans[name].every for name in order.units])
            if pacer is not None:
                pacer.start(start)
            try:
                loop(start, n, h, min(o.due for o in observers))
            except CoSimulationError:
                raise
            except RunInterrupted:  # seen after step where[1] was whole
                at.steps = where[1] + 1
                raise
            except BaseException:  # KeyboardInterrupt too: the record keeps the steps done before it
                at.unit = where[0] if isinstance(where[0], str) else stepping[where[0]].name
                at.t, at.steps = where[1] * h, where[1]
                raise
            self._check_finite(bus, names, n * h)
            record.steps_done = n
        except (ScenarioError, OutputError):  # OutputError: a checkpoint that could not be written (a full disk)
            raise
        except CoSimulationError as err:
            record.failed = str(err)
            record.steps_done = int(round(err.time / h))
        except (RunInterrupted, KeyboardInterrupt):  # Ctrl-C, seen between FMI calls: every unit is intact
            record.interrupted = True
            record.failed = f"interrupted by the user at t = {at.steps * h:.4f} s"
            record.steps_done = at.steps
        except Exception as err:  # an FMI call failed: name the unit and the time, and pass on its own report
            record.interrupted, record.failed = self._failure(err, units, at, watchdog, guard, bus, names)
            record.steps_done = at.steps
        finally:
            bar.close()
            if watchdog is not None:
                watchdog.__exit__(None, None, None)
            for u in units.values():
                u.close()
            guard.__exit__(None, None, None)
        record.wall_time = time.perf_counter() - t_wall
        if pacer is not None:
            record.pacing = pacer.report(record.steps_done)
        recorder.finish(record, min(record.steps_done, n))
        self.last_order = order
        return record

    @staticmethod
    def _bus(plans, units, size):
        """The bus: every unit's outputs side by side in one ctypes array, each unit's getReal writing straight
        into its slice; until a unit is initialised, its outputs are its start values."""
        bus_c = (ctypes.c_double * max(size, 1))()
        bus = np.ctypeslib.as_array(bus_c)[:size]
        offset = 0
        for name, p in plans.items():
            units[name].bind_outputs(bus_c, offset)
            for j, v in enumerate(p.outputs):
                start = p.interface[v].start
                bus[offset + j] = float(start) if start not in (None, "") else 0.0
            offset += len(p.outputs)
        return bus

    @staticmethod
    def _initialise(units, stepping, gathers, plans, bus, recorder, resume, jacobi, at):
        """Instantiate the units, initialise them in the step order (each from the outputs before it), restore
        ``resume``'s checkpoint; the first row recorded.  Returns the step to start from."""
        for u in units.values():
            at.unit = u.name
            u.instantiate()
        for u, g in zip(stepping, gathers):
            at.unit = u.name
            u.set_parameters(plans[u.name].parameters)
            g(bus)
            u.push()
            u.exit_initialization()
            u.pull()
        recorder.data[0] = bus
        start = 0
        if resume is not None:
            at.unit = "resume"
            start = at.steps = resume.restore(units, recorder.data, recorder.names, recorder.stride)
            bus[:] = recorder.data[start // recorder.stride]
        if jacobi:  # every unit steps from the outputs it was last given: give them the bus's
            for u, g in zip(stepping, gathers):
                at.unit = u.name
                g(bus)
                u.push()
        return start

    def _failure(self, err, units, at, watchdog, guard, bus, names):
        """(interrupted, the record's ``failed``) for an exception out of a unit's FMI call: the unit that hung
        past the watchdog, a second Ctrl-C, the unit whose non-finite output another refused, or the failing
        unit with its own report."""
        h = self.scenario.simulation.step
        unit = units.get(at.unit)
        status = getattr(err, "status", None)
        if unit is not None and isinstance(status, int):
            unit.worst_status = max(getattr(unit, "worst_status", 0), status)
        detail = "\n".join(unit.messages) if unit is not None and getattr(unit, "messages", None) else ""
        if watchdog is not None and watchdog.fired is not None:
            name, took = watchdog.fired
            return False, str(CoSimulationError(
                name, at.t, f"no answer within simulation.unit_timeout = {watchdog.timeout:g} s of wall time: "
                            f"stopped after {took:.2f} s ({type(err).__name__})"))
        if guard.interrupted and "KeyboardInterrupt" in f"{err}{detail}":
            # a second Ctrl-C, raised inside a pythonfmu unit's Python code: that unit returned fatal
            return True, f"interrupted by the user at t = {at.steps * h:.4f} s"
        said = getattr(unit, "last_error", "") if unit is not None else ""
        bad = np.flatnonzero(~np.isfinite(bus))
        # a unit refused a non-finite input (its message says so): the unit whose output it was is the one to
        # name; any other failure is the failing unit's own, whatever else the bus holds
        if bad.size and ": expected a finite number" in said:
            source, var = names[int(bad[0])].split(".", 1)
            return False, str(CoSimulationError(source, at.t + h, f"output {var!r} is not finite "
                                                                  f"({bus[int(bad[0])]}); {at.unit} refused it"))
        return False, str(CoSimulationError(at.unit, at.t, f"{type(err).__name__}: {err}"
                                            + (f": {said.splitlines()[0]}" if said else "")
                                            + (f"\n{detail}" if detail else "")))

    @staticmethod
    def _check_finite(row, names, t):
        if not np.all(np.isfinite(row)):
            bad = names[int(np.flatnonzero(~np.isfinite(row))[0])]
            unit, var = bad.split(".", 1)
            raise CoSimulationError(unit, t, f"output {var!r} is not finite ({row[names.index(bad)]})")


class _Gather:
    """A unit's inputs from the bus: the first source of every input by one ``take``, then the further
    sources of summed inputs added in connection order (no 0.0 is ever added: a single source is copied)."""

    def __init__(self, unit, plan):
        self.inputs = unit.inputs
        self.first = np.array([s[0] for s in plan.sources], dtype=np.intp)
        self.extra = []  # (positions, sources) of the m-th source, m = 2, 3, ...
        level = 1
        while True:
            pos = [i for i, s in enumerate(plan.sources) if len(s) > level]
            if not pos:
                break
            self.extra.append((np.array(pos, dtype=np.intp),
                               np.array([plan.sources[i][level] for i in pos], dtype=np.intp)))
            level += 1

    def __call__(self, bus):
        if self.first.size:
            bus.take(self.first, out=self.inputs)
            for pos, src in self.extra:
                self.inputs[pos] += bus.take(src)


def _compile_loop(units, gathers, jacobi, bus, data, check_finite, events, where, watchdog=None, pacer=None,
                  stride=1, every=None):
    """The step loop for this graph, generated as Python source: each unit's calls straight to its FMU's C
    functions with its preallocated buffers, in the derived order (what the hand-written loop did for
    three units, for any graph).  ``where`` gets the unit index (or the label of the work in hand) and the
    step when something raises; any exception, KeyboardInterrupt included, leaves the loop after that.
    Per-step checks (the finite bus today) go after the record's row; work every few steps (progress,
    checkpoints) in ``events``, called when the step reaches the one it last returned.  ``watchdog``: a
    :class:`~flapfoil.orchestrator.observers.watchdog.UnitWatchdog` that times every unit's step (only when given);
    ``pacer``: a :class:`~flapfoil.orchestrator.observers.pacing.RealTimePacer` called after every step (only when
    given: a run that is not paced has no line for it).  ``stride``: the run records every ``stride`` steps
    (row k // stride of ``data``); a unit's outputs that no connection reads are read only then.

    ``every[j]`` = m > 1: unit j has its own communication step m h (Unit.step), as in libcosim's fixed-step
    algorithm (its decimation factor).  Jacobi, libcosim's scheme: the unit steps from t = k h to t + m h
    when k is a multiple of m, from the inputs it was given at t, and its outputs reach the bus when the
    master reaches t + m h.  Gauss-Seidel: it steps over the m h that end at the master's t + h, once the
    units before it have stepped there, from their outputs at t + h.  Either way its outputs are held
    between its steps, and a checkpoint between them finds it where it stepped last."""
    every = every or [1] * len(units)
    ns = {"take": bus.take, "row": bus, "data": data, "isfinite": math.isfinite, "ones": np.ones(bus.size),
          "check_finite": check_finite, "events": events, "where": where, "pace": pacer}
    gather, setr, step, getr, getrec = [], [], [], [], []
    for j, (u, g) in enumerate(zip(units, gathers)):
        ns.update({f"c{j}": u._c, f"set{j}": u._set_real, f"get{j}": u._get_real, f"do{j}": u._do_step,
                   f"ivr{j}": u._in_vr, f"nin{j}": u._n_in, f"ival{j}": u._in_val, f"inp{j}": u.inputs,
                   f"ovr{j}": u._out_vr, f"nout{j}": u._n_out, f"oval{j}": u._out_val,
                   f"idx{j}": g.first, f"fail{j}": u._check})
        if watchdog is not None:  # simulation.unit_timeout: each unit's step timed (only then)
            ns[f"do{j}"] = watchdog.wrap(u.name, u._do_step)
        lines = []
        if g.first.size:
            lines.append(f"take(idx{j}, out=inp{j})")
            for m, (pos, src) in enumerate(g.extra):
                ns[f"pos{j}_{m}"], ns[f"src{j}_{m}"] = pos, src
                lines.append(f"inp{j}[pos{j}_{m}] += take(src{j}_{m})")
        gather.append(lines)
        setr.append([f"s = set{j}(c{j}, ivr{j}, nin{j}, ival{j})", f"if s > 1: fail{j}(s, 'fmi2SetReal')"]
                    if u._n_in else [])
        m = every[j]
        if m > 1:
            start_at = "t" if jacobi else f"(k - {m - 1}) * h"
            step.append([f"s = do{j}(c{j}, {start_at}, {m} * h, 1)", f"if s > 1: fail{j}(s, 'fmi2DoStep')"])
        else:
            step.append([f"s = do{j}(c{j}, t, h, 1)", f"if s > 1: fail{j}(s, 'fmi2DoStep')"])
        getr.append([f"s = get{j}(c{j}, ovr{j}, nstep{j}, oval{j})", f"if s > 1: fail{j}(s, 'fmi2GetReal')"]
                    if u._n_step else [])
        ns.update({f"nstep{j}": u._n_step, f"rvr{j}": u._rec_vr, f"nrec{j}": u._n_rec, f"rval{j}": u._rec_val})
        if u._n_rec:
            getrec.append([f"u = {j}", f"s = get{j}(c{j}, rvr{j}, nrec{j}, rval{j})",
                           f"if s > 1: fail{j}(s, 'fmi2GetReal')"])

    def when(j, lines, phase):
        """``lines`` under the condition that unit j takes part in this macro step's ``phase``."""
        m = every[j]
        if m == 1 or not lines:
            return lines
        test = f"k % {m} == 0" if phase == "start" else f"(k + 1) % {m} == 0"
        return [f"if {test}:"] + ["    " + line for line in lines]

    body = []
    if jacobi:  # every unit steps from the outputs of t; then all outputs, then all inputs
        for j in range(len(units)):
            body += [f"u = {j}"] + when(j, step[j], "start")
        for j in range(len(units)):
            body += ([f"u = {j}"] + when(j, getr[j], "end")) if getr[j] else []
        for j in range(len(units)):
            body += ([f"u = {j}"] + when(j, gather[j] + setr[j], "end")) if setr[j] else []
    else:  # Gauss-Seidel: each unit reads the bus as the units before it left it
        for j in range(len(units)):
            body += [f"u = {j}"] + when(j, gather[j] + setr[j] + step[j] + getr[j], "end")
    src = ["def loop(start, n, h, next_event):",
           "    u = 0",
           "    k = start",
           f"    next_record = start + {stride}",
           "    rdot = row.dot",
           "    try:",
           "        for k in range(start, n):",
           "            t = k * h"]
    src += ["            " + line for line in body]
    src += ["            if k + 1 == next_record:  # simulation.output_interval: the outputs only recorded, the row"]
    src += ["                " + line for lines in getrec for line in lines]
    src += [f"                data[(k + 1) // {stride}] = row",
            f"                next_record += {stride}",
            "            if not isfinite(rdot(ones)):  # NaN or inf anywhere on the bus: find it and stop",
            "                check_finite(k + 1, t + h)",
            *(["            pace(k + 1)  # simulation.realtime"] if pacer is not None else []),
            "            if k + 1 == next_event:  # progress, checkpoints",
            "                u = 'checkpoint'",
            "                next_event = events(k + 1, t + h)",
            "    except BaseException:",
            "        where[0], where[1] = u, k",
            "        raise"]
    code = "\n".join(src)
    exec(compile(code, "<flapfoil step loop>", "exec"), ns)
    loop = ns["loop"]
    loop.source = code
    return loop


def _extract_for_run(fmu, name):
    """A foreign FMU extracted for this run only, where a pythonfmu FMU can find its code (an ASCII path:
    see fmu_cache), with pythonfmu's double release at exit fixed in this copy (see pythonfmu_fix)."""
    import tempfile

    from flapfoil.fmus.pythonfmu_fix import patch_extracted_fmu

    from .fmu_cache import extraction_root

    try:
        root = extraction_root(tempfile.gettempdir())
    except ValueError as err:
        raise ScenarioError(f"unit {name!r}: FMU {str(fmu)!r}: {err}") from None
    unzip = Path(extract(str(fmu), unzipdir=tempfile.mkdtemp(prefix=f"flapfoil-{name}-", dir=root)))
    patch_extracted_fmu(unzip)
    return unzip


class Checkpoint:
    """FMU states (serialised by the FMUs themselves) and the master's record, in one file, atomically.

    Restoring sets each unit's FMU state after a normal initialisation, then the master's record;
    the bus (the units' last outputs) is the record's last row, so the run continues exactly where it stopped.
    """

    def __init__(self, path, scenario_digest, folder=None, scenario=None):
        self.path = Path(path)
        self.digest = scenario_digest
        self._content = None
        # folder: the run's OutputFolder, through which it is written (with scenario.json, the scenario
        # ``--resume`` reads, the first time): nothing of a run is in the folder before its first checkpoint
        self.folder, self.scenario = folder, scenario

    def save(self, units, data, k, names, t):
        """The units' states after step ``k`` (simulated time ``t`` [s]) and ``data``, the run's records up
        to it."""
        import json

        states = {}
        for name, u in units.items():
            if not u.md.coSimulation.canGetAndSetFMUstate or not u.md.coSimulation.canSerializeFMUstate:
                raise CoSimulationError(name, t, "its FMU cannot save its state (canGetAndSetFMUstate/"
                                                 "canSerializeFMUstate false): no checkpoints with this unit")
            s = u.slave.getFMUstate()
            states[name] = np.frombuffer(bytes(u.slave.serializeFMUstate(s)), dtype=np.uint8)
            u.slave.freeFMUstate(s)

        def write(tmp):
            with open(tmp, "wb") as fh:
                np.savez(fh, data=data, step=np.array(k), names=np.array(names),
                         meta=np.array(json.dumps({"digest": self.digest, "units": list(states)})),
                         **{f"state_{n}": v for n, v in states.items()})

        if self.folder is None:
            atomic_write(self.path, write)
            return
        files = [(self.path.name, write)]
        if "scenario.json" not in self.folder.own and self.scenario is not None:
            scenario = self.scenario
            files.insert(0, ("scenario.json", lambda p: p.write_text(json.dumps(scenario))))
        self.folder.publish(files)

    def exists(self):
        return self.path.is_file()

    def load(self):
        """Read the whole checkpoint (before the run: an unreadable one is an error, not a unit's failure)."""
        import json

        try:
            with np.load(self.path, allow_pickle=False) as z:
                content = {key: z[key] for key in z.files}
            meta = json.loads(str(content["meta"]))
            units = meta["units"]
            for name in units:
                content[f"state_{name}"]
            int(content["step"])
        except Exception as err:
            raise ScenarioError(f"checkpoint {self.path}: unreadable ({type(err).__name__}: {err}); nothing was run or "
                                "written. Expected a checkpoint.npz written by `flapfoil run --checkpoint-every`: "
                                "restore it, or remove it and start the run again") from None
        if meta.get("digest") != self.digest:
            raise ScenarioError(f"checkpoint {self.path}: made for another scenario (digest {meta.get('digest')}, "
                                f"this one {self.digest}); expected the scenario the run started with")
        self._content = content
        return self

    def restore(self, units, data, names, stride=1):
        z = self._content if self._content is not None else self.load()._content
        if list(z["names"]) != list(names):
            raise ScenarioError(f"checkpoint {self.path}: recorded variables differ from this run's")
        k = int(z["step"])
        rows = len(z["data"])
        if rows * stride - stride != k:  # records at steps 0, stride, ..., k
            raise ScenarioError(f"checkpoint {self.path}: {rows} records up to step {k}, not one every {stride} "
                                "steps as this run records; expected a checkpoint of the run with this scenario")
        data[:rows] = z["data"]
        for name, u in units.items():
            blob = z[f"state_{name}"].tobytes()
            u.slave.setFMUstate(u.slave.deSerializeFMUstate(blob))
        return k
