"""The co-simulation master (fmpy): Hull -> PitchController -> Wing, forces back to the hull.

Coupling and its delay
----------------------
Each macro step t -> t + h:

* ``gauss-seidel`` (default): the hull steps with the wing force held from
  t (zero-order hold); the controller then sees the hull at t + h and
  commands theta(t + h); the wing sees both and returns the force at t + h,
  which the hull holds over the next step.  The only lag is that hold: the
  force acting over [t, t + h] is the one of t, an O(h) coupling error
  (first order; the hull's own integration is exact).
* ``jacobi``: all units step at once from the outputs at t (as libcosim's
  fixed-step algorithm does), so the controller and the wing also see the
  hull one step late: one extra step of lag, still O(h).

docs/orchestrator.md reports the step-size study (error against h/4).
"""

from __future__ import annotations

import ctypes
import math
from collections import deque
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks


from flapfoil.models.lift_curves import LIFT_MODELS
from .scenario import Scenario, ScenarioError

SEA_KIND_CODES = {("irregular", "jonswap"): 1, ("irregular", "pierson-moskowitz"): 2}

HULL_OUT = ("heave", "pitch", "heave_velocity", "pitch_velocity", "heave_acceleration", "pitch_acceleration",
            "wave_elevation")
CONTROLLER_ROLES = ("heave", "pitch", "heave_velocity", "pitch_velocity", "speed", "wing_vertical_velocity")
WING_IN = ("heave", "pitch", "heave_velocity", "pitch_velocity", "heave_acceleration", "pitch_acceleration", "theta")
WING_OUT = ("heave_force", "pitch_moment", "thrust", "lift", "drag", "angle_of_attack", "inflow_angle",
            "pivot_torque", "actuator_power", "wing_vertical_velocity", "wing_vertical_displacement",
            "incident_vertical_velocity", "stalled")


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


class FMUUnit:
    """One FMU instance with batched, preallocated setReal/getReal (a thin layer over fmpy's FMI calls)."""

    def __init__(self, name, fmu_path, unzipdir, inputs=(), outputs=(), role_names=None):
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
        self._in_val = (ctypes.c_double * len(self.input_names))()
        self._out_val = (ctypes.c_double * len(self.output_names))()
        self.outputs = np.ctypeslib.as_array(self._out_val) if self.output_names else np.zeros(0)
        self.inputs = np.ctypeslib.as_array(self._in_val) if self.input_names else np.zeros(0)
        self.instantiated = False

    def bind_outputs(self, bus, offset):
        """Make this unit's output buffer a slice of the master's bus (one ctypes array for all units),
        so fmi2GetReal writes straight into it: no copies between units and the record."""
        n = self._n_out
        self._out_val = (ctypes.c_double * n).from_buffer(bus, offset * ctypes.sizeof(ctypes.c_double))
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

    def instantiate(self):
        # our own logger callback keeps the FMU's messages (tracebacks of failing slaves) for the error report
        self.messages = deque(maxlen=20)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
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


def sea_parameters(scenario: Scenario, length):
    sea = scenario.sea
    if sea.kind == "calm":
        kind = 0
    elif sea.kind == "regular":
        kind = 3
    else:
        kind = SEA_KIND_CODES[(sea.kind, sea.spectrum)]
    omega_regular = math.sqrt(2 * math.pi * 9.81 / (sea.wavelength_over_length * length))
    return {"sea_state_kind": kind, "significant_wave_height": sea.hs, "peak_period": sea.tp, "gamma": sea.gamma,
            "n_components": sea.components, "seed": sea.seed, "ramp_duration": sea.ramp,
            "omega_min_factor": sea.omega_min_factor, "omega_max_factor": sea.omega_max_factor,
            "regular_wave_height": sea.height, "regular_wave_frequency": omega_regular}


def sea_components(scenario: Scenario, length):
    """The sea the FMUs build, built here by the same code (for statistics and the reference model)."""
    from flapfoil.models.waves import RegularWave, SeaState, WaveComponents

    p = sea_parameters(scenario, length)
    if p["sea_state_kind"] == 0:
        return WaveComponents([1.0], [0.0], [0.0], [0.0], scenario.sea.ramp)
    if p["sea_state_kind"] == 3:
        return RegularWave(p["regular_wave_height"], p["regular_wave_frequency"], 0.0, p["ramp_duration"]).components()
    return SeaState.from_parameters(scenario.sea.spectrum, p["significant_wave_height"], p["peak_period"],
                                    p["gamma"], p["n_components"], p["seed"], p["ramp_duration"],
                                    p["omega_min_factor"], p["omega_max_factor"]).components()


@dataclass
class RunRecord:
    """Every macro step's values, preallocated: time and one column per recorded variable."""

    time: np.ndarray
    columns: dict = field(default_factory=dict)
    wall_time: float = 0.0
    failed: str = ""
    steps_done: int = 0


class CoSimulation:
    """Builds, connects and steps the units of one scenario."""

    def __init__(self, scenario: Scenario, db, *, cache_root=None):
        self.scenario = scenario
        self.db = db
        self.cache_root = cache_root
        self.length = float(db.dataset.attrs.get("length_m", 50.0))
        self.speed = float(db.speeds[np.argmin(np.abs(db.speeds - scenario.ship.speed))])
        self.x_r, self.z_r = db.rotation_centre

    # --- parameters ----------------------------------------------------------
    def hull_parameters(self):
        from flapfoil.models.hydrodynamic_database import database_source

        return {"hull_data_set": database_source(self.scenario.ship.hull)[0], "speed": self.speed,
                **sea_parameters(self.scenario, self.length)}

    def wing_parameters(self):
        w = self.scenario.wing
        return {"span": w.span, "root_chord": w.root_chord, "tip_chord": w.tip_chord, "sweep_le_deg": w.sweep_deg,
                "pivot_fraction": w.pivot_fraction, "x_position": w.x_position, "depth": w.depth,
                "rotation_centre_x": self.x_r, "rotation_centre_z": self.z_r,
                "lift_model": LIFT_MODELS.index(w.lift_model), "reynolds": w.reynolds or 0.0,  # 0: U c_mac / nu
                "unsteady": int(w.unsteady),
                "chi": w.chi, "include_thrust_moment": int(w.include_thrust_moment),
                "water_density": float(self.db.dataset.attrs.get("rho", 1025.0)), "speed": self.speed,
                **sea_parameters(self.scenario, self.length)}

    def controller_gains(self):
        c = self.scenario.controller
        if c.gains is not None:
            return tuple(c.gains)
        from flapfoil.models.controllers import design_lqr_gains
        from flapfoil.models.coupled_frequency_domain import wing_linear_terms

        wing = self.model_wing()
        we, A, B = self.db.radiation(self.speed)
        i = int(np.argmin(np.abs(we - 1.5)))  # design point near the heave-pitch resonance of encounter
        bw, cw, _ = wing_linear_terms(wing, 0.0, [1.0])
        return design_lqr_gains(self.db.mass_matrix() + A[i], B[i] + bw, self.db.restoring_matrix() + cw,
                                wing.linear_gain(), wing.arm, self.speed, tuple(c.motion_weight), c.theta_weight)

    def controller_parameters(self):
        c = self.scenario.controller
        params = {"law": {"paper": 0, "state_feedback": 1}[c.law], "feathering": c.feathering,
                  "theta_max": math.radians(c.theta_max_deg), "theta_rate_max": math.radians(c.theta_rate_max_deg),
                  "wing_arm": self.scenario.wing.x_position - self.x_r}
        if c.law == "state_feedback":
            params.update(zip(("k_heave", "k_pitch", "k_heave_rate", "k_pitch_rate"), self.controller_gains()))
        return params

    def model_wing(self):
        from flapfoil.models.wing import FlappingWing, WingGeometry

        w = self.scenario.wing
        return FlappingWing(WingGeometry(w.span, w.root_chord, w.tip_chord, w.sweep_deg, w.pivot_fraction),
                            w.x_position, w.depth, self.speed, (self.x_r, self.z_r), w.lift_model, w.chi,
                            w.unsteady, w.include_thrust_moment, float(self.db.dataset.attrs.get("rho", 1025.0)),
                            w.reynolds)

    # --- units -----------------------------------------------------------------
    def _units(self, with_wing):
        from .fmu_cache import ensure_fmu

        units = {}
        fmu, unz = ensure_fmu("hull", (self.scenario.ship.hull,), self.cache_root)
        units["hull"] = FMUUnit("hull", fmu, unz, ("external_heave_force", "external_pitch_moment"), HULL_OUT)
        if with_wing:
            c = self.scenario.controller
            if c.fmu is not None:
                units["controller"] = self._foreign_controller(c.fmu)
            else:
                fmu, unz = ensure_fmu("controller", root=self.cache_root)
                units["controller"] = FMUUnit("controller", fmu, unz, CONTROLLER_ROLES[:5], ("theta",))
                units["controller"].roles = CONTROLLER_ROLES[:5]
            fmu, unz = ensure_fmu("wing", root=self.cache_root)
            units["wing"] = FMUUnit("wing", fmu, unz, WING_IN, WING_OUT)
        return units

    def _foreign_controller(self, spec):
        from .foreign import controller_unit

        return controller_unit(spec, CONTROLLER_ROLES)

    # --- the run ------------------------------------------------------------------
    def run(self, with_wing=None, progress=False, duration=None, checkpoint=None, checkpoint_every=600.0,
            resume=None):
        """Step the units over the scenario's duration; returns a :class:`RunRecord` (never raises on a
        unit's failure: the record says ``failed`` and why).

        checkpoint: a :class:`Checkpoint` saved every ``checkpoint_every`` simulated seconds;
        resume: a :class:`Checkpoint` to continue from (same scenario).
        """
        s = self.scenario.simulation
        with_wing = self.scenario.wing.enabled if with_wing is None else with_wing
        duration = s.duration if duration is None else duration
        h = s.step
        n = int(round(duration / h))
        units = self._units(with_wing)
        hull = units["hull"]
        ctl, wing = units.get("controller"), units.get("wing")
        names = ["hull." + v for v in HULL_OUT]
        if with_wing:
            names += ["controller.theta"] + ["wing." + v for v in WING_OUT]
        # the bus: every unit's outputs side by side (the record's columns), then the constant speed;
        # each unit's inputs are gathered from it by index, in one numpy call
        nrec = len(names)
        bus_c = (ctypes.c_double * (nrec + 1))()
        bus = np.ctypeslib.as_array(bus_c)
        bus[nrec] = self.speed
        hull.bind_outputs(bus_c, 0)
        if with_wing:
            nh = len(HULL_OUT)
            ctl.bind_outputs(bus_c, nh)
            wing.bind_outputs(bus_c, nh + 1)
            source = {"heave": 0, "pitch": 1, "heave_velocity": 2, "pitch_velocity": 3, "speed": nrec,
                      "wing_vertical_velocity": nh + 1 + WING_OUT.index("wing_vertical_velocity")}
            ctl_idx = np.array([source[r] for r in ctl.roles], dtype=np.intp)
            wing_idx = np.array([HULL_OUT.index(v) for v in WING_IN[:6]] + [nh], dtype=np.intp)
            hull_idx = np.array([nh + 1 + WING_OUT.index("heave_force"), nh + 1 + WING_OUT.index("pitch_moment")],
                                dtype=np.intp)
        data = np.empty((n + 1, len(names)))
        record = RunRecord(time=np.arange(n + 1) * h)
        jacobi = s.algorithm == "jacobi"
        bar = _ProgressBar(duration, progress)
        t_wall = time.perf_counter()
        t = 0.0
        current = "hull"
        steps_done = 0
        try:
            for u in units.values():
                current = u.name
                u.instantiate()
            current = "hull"
            hull.set_parameters(self.hull_parameters())
            hull.exit_initialization()
            hull.pull()
            if with_wing:
                current = "controller"
                if getattr(ctl, "foreign", False):
                    ctl.set_parameters(ctl.fixed_parameters)
                else:
                    ctl.set_parameters(self.controller_parameters())
                bus.take(ctl_idx, out=ctl.inputs)
                ctl.push()
                ctl.exit_initialization()
                ctl.pull()
                current = "wing"
                wing.set_parameters(self.wing_parameters())
                bus.take(wing_idx, out=wing.inputs)
                wing.push()
                wing.exit_initialization()
                wing.pull()
                bus.take(hull_idx, out=hull.inputs)
            hull.push()
            data[0] = bus[:nrec]
            checkpoint_steps = max(1, int(round(checkpoint_every / h))) if checkpoint is not None else 0
            start = 0
            if resume is not None:
                start = steps_done = resume.restore(units, data, names)
                if with_wing:
                    bus.take(hull_idx, out=hull.inputs)
                hull.push()
            # the loop's names bound once: it runs 216 000 times for the paper's 3 hours
            hull_step, hull_pull, hull_push = hull.step, hull.pull, hull.push
            if with_wing:
                ctl_step, ctl_pull, ctl_push, ctl_in = ctl.step, ctl.pull, ctl.push, ctl.inputs
                wing_step, wing_pull, wing_push, wing_in = wing.step, wing.pull, wing.push, wing.inputs
                hull_in, take = hull.inputs, bus.take
            gauss_seidel = with_wing and not jacobi
            record_row, ones = bus[:nrec], np.ones(nrec + 1)
            for k in range(start, n):
                t = k * h
                if gauss_seidel:
                    current = "hull"
                    hull_step(t, h)
                    hull_pull()
                    current = "controller"
                    take(ctl_idx, out=ctl_in)
                    ctl_push()
                    ctl_step(t, h)
                    ctl_pull()
                    current = "wing"
                    take(wing_idx, out=wing_in)
                    wing_push()
                    wing_step(t, h)
                    wing_pull()
                    take(hull_idx, out=hull_in)
                    current = "hull"
                    hull_push()
                elif with_wing:  # Jacobi: every unit steps from the same outputs
                    current = "hull"
                    hull_step(t, h)
                    current = "controller"
                    ctl_step(t, h)
                    current = "wing"
                    wing_step(t, h)
                    current = "hull"
                    hull_pull()
                    current = "controller"
                    ctl_pull()
                    current = "wing"
                    wing_pull()
                    take(ctl_idx, out=ctl_in)
                    take(wing_idx, out=wing_in)
                    current = "controller"
                    ctl_push()
                    current = "wing"
                    wing_push()
                    take(hull_idx, out=hull_in)
                    current = "hull"
                    hull_push()
                else:
                    current = "hull"
                    hull_step(t, h)
                    hull_pull()
                data[k + 1] = record_row
                steps_done = k + 1
                if not math.isfinite(bus.dot(ones)):  # NaN or inf anywhere on the bus: find it and stop
                    self._check_finite(data, k + 1, names, t + h)
                if (k + 1) % 20 == 0:
                    bar.update(t + h, time.perf_counter() - t_wall)
                if checkpoint is not None and (k + 1) % checkpoint_steps == 0 and k + 1 < n:
                    current = "checkpoint"
                    checkpoint.save(units, data, k + 1, names)
            self._check_finite(data, n, names, n * h)
            record.steps_done = n
        except ScenarioError:
            raise
        except CoSimulationError as err:
            record.failed = str(err)
            record.steps_done = int(round(err.time / h))
        except Exception as err:  # an FMI call failed: name the unit and the time, and pass on its own report
            unit = units.get(current)
            status = getattr(err, "status", None)
            if unit is not None and isinstance(status, int):
                unit.worst_status = max(getattr(unit, "worst_status", 0), status)
            detail = "\n".join(unit.messages) if unit is not None and getattr(unit, "messages", None) else ""
            record.failed = str(CoSimulationError(current, t, f"{type(err).__name__}: {err}"
                                                  + (f"\n{detail}" if detail else "")))
            record.steps_done = steps_done
        finally:
            bar.close()
            for u in units.values():
                u.close()
        record.wall_time = time.perf_counter() - t_wall
        m = record.steps_done + 1
        record.time = record.time[:m]
        record.columns = {name: data[:m, j].copy() for j, name in enumerate(names)}
        return record

    @staticmethod
    def _check_finite(data, k, names, t):
        row = data[k]
        if not np.all(np.isfinite(row)):
            bad = names[int(np.flatnonzero(~np.isfinite(row))[0])]
            unit, var = bad.split(".", 1)
            raise CoSimulationError(unit, t, f"output {var!r} is not finite ({row[names.index(bad)]})")


class Checkpoint:
    """FMU states (serialised by the FMUs themselves) and the master's record, in one file, atomically.

    Restoring sets each unit's FMU state after a normal initialisation, then the master's record
    and the units' last outputs, so the run continues exactly where it stopped.
    """

    def __init__(self, path, scenario_digest):
        self.path = Path(path)
        self.digest = scenario_digest

    def save(self, units, data, k, names):
        import json
        import os
        import tempfile

        states = {}
        for name, u in units.items():
            if not u.md.coSimulation.canGetAndSetFMUstate or not u.md.coSimulation.canSerializeFMUstate:
                raise CoSimulationError(name, k, "its FMU cannot save its state (canGetAndSetFMUstate/"
                                                 "canSerializeFMUstate false): no checkpoints with this unit")
            s = u.slave.getFMUstate()
            states[name] = np.frombuffer(bytes(u.slave.serializeFMUstate(s)), dtype=np.uint8)
            u.slave.freeFMUstate(s)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".checkpoint.", suffix=".npz", dir=self.path.parent)
        os.close(fd)
        try:
            with open(tmp, "wb") as fh:
                np.savez(fh, data=data[: k + 1], step=np.array(k), names=np.array(names),
                         meta=np.array(json.dumps({"digest": self.digest, "units": list(states)})),
                         **{f"state_{n}": v for n, v in states.items()})
            os.replace(tmp, self.path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)

    def exists(self):
        return self.path.is_file()

    def restore(self, units, data, names):
        import json

        with np.load(self.path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if meta["digest"] != self.digest:
                raise ScenarioError(f"checkpoint {self.path}: made for another scenario (digest {meta['digest']}, "
                                    f"this one {self.digest}); expected the scenario the run started with")
            if list(z["names"]) != list(names):
                raise ScenarioError(f"checkpoint {self.path}: recorded variables differ from this run's")
            k = int(z["step"])
            data[: k + 1] = z["data"]
            for name, u in units.items():
                blob = z[f"state_{name}"].tobytes()
                u.slave.setFMUstate(u.slave.deSerializeFMUstate(blob))
        row = data[k]
        hull = units["hull"]
        hull.outputs[:] = row[: hull.outputs.size]
        if "controller" in units:
            units["controller"].outputs[0] = row[hull.outputs.size]
            units["wing"].outputs[:] = row[hull.outputs.size + 1:]
        return k


class _ProgressBar:
    """Simulated time with the speed in multiples of real time (tqdm), when asked for."""

    def __init__(self, duration, enabled):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=round(duration), unit="s sim", desc="co-simulation", leave=False)
            self.last = 0

    def update(self, t, wall):
        if self.bar is not None and round(t) > self.last:
            self.bar.update(round(t) - self.last)
            self.last = round(t)
            if wall > 0:
                self.bar.set_postfix_str(f"{t / wall:.0f}x real time", refresh=False)

    def close(self):
        if self.bar is not None:
            self.bar.close()
