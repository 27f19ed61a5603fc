"""What every flapfoil slave shares: declaring variables with units and ranges, full FMU state, and the
FMI statuses of bad values.

Embedded in each FMU next to the models it wraps (numpy and the FMU's own
copy of pythonfmu only).  Units, descriptions and parameter ranges are declared here and
written into modelDescription.xml by :mod:`build` (pythonfmu has no unit
attribute of its own).

Statuses.  pythonfmu 0.7's C++ layer turns any exception out of a slave method into fmi2Fatal and then
releases the Python instance, its class and its log queue without forgetting the pointers: every later
call on the instance, fmi2FreeInstance included, uses freed objects (SIGSEGV).  A ``False`` from
``do_step`` is its only other failure: fmi2Discard (it also sets ``fmi2Terminated`` in
fmi2GetBooleanStatus).  No slave method can make it return fmi2Error or fmi2Warning.  libcosim, for its
part, aborts the process (std::terminate) on any error status during initialisation (setReal of an
initial value, fmi2ExitInitializationMode), where its thread pool does not pass the exception on, and
handles a failed step cleanly.  So nothing here raises out of a slave method:

- a non-finite value set is not stored (the variable keeps its last value); the next doStep logs an
  error naming the variable and the value and returns ``False`` without touching the unit's state:
  setting a finite value and stepping again goes on as if nothing had happened;
- a bad parameter (non-finite, out of its declared range, refused by the model) is logged with the
  parameter, its value and what was expected at fmi2ExitInitializationMode, and stops the unit: every
  later doStep logs it again and returns ``False``; fmi2Terminate and fmi2FreeInstance work as usual;
- an input beyond its physical range (:meth:`SlaveSupport.watch_inputs`: a reason per variable) is
  logged once per variable with status warning, and the step is taken;
- doStep after fmi2Terminate is refused likewise.

``error`` holds the message of the error that stopped the unit ("" while it runs).  The FMU's Linux
binary (``host_shim.c``) returns every refused step (pythonfmu's fmi2Discard) as fmi2Error: these slaves
refuse a step only for a reason they logged, never to ask for a shorter one.
"""

from __future__ import annotations

import json
import math
import operator
from math import isfinite
from operator import mul
import os
import sys
import traceback

from pythonfmu import Fmi2Causality, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

UNITS = {
    # name: (kg, m, s, rad) exponents, FMI BaseUnit style
    "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1}, "m/s": {"m": 1, "s": -1}, "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "rad/s2": {"rad": 1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3}, "1": {}, "m2": {"m": 2},
    "N.m.s": {"kg": 1, "m": 2, "s": -1}, "kg/m3": {"kg": 1, "m": -3}, "m2/s": {"m": 2, "s": -1},
    "rad/m": {"rad": 1, "m": -1}, "rad.s/m": {"rad": 1, "s": 1, "m": -1},
    "deg": {"rad": 1, "factor": math.pi / 180.0},  # value in deg x factor = value in rad
    "kg": {"kg": 1}, "kg.m2": {"kg": 1, "m": 2}, "s/rad": {"s": 1, "rad": -1}, "1/rad": {"rad": -1},
    "N.m.s2/rad2": {"kg": 1, "m": 2, "rad": -2},
}

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output, "local": Fmi2Causality.local}


SEA_KINDS = {0: "calm", 1: "jonswap", 2: "pierson-moskowitz", 3: "regular"}

#: set by flapfoil's master, which instantiates every unit with logging on and keeps their messages
MASTER_LOGS = "FLAPFOIL_MASTER_RECEIVES_FMU_LOGS"

GRAVITY = 9.81
#: a watched input's range is checked on the first fmi2SetReal of it and every this many after
RANGE_CHECK_EVERY = 8
#: the ranges of hull motion the foil and controller units watch (their inputs), with the reason; a foil's
#: heave range is a multiple of its depth (:func:`hull_motion_limits`).  Normal runs stay far inside: the
#: paper's case at Hs 5 m has significant heave 4.3 m, pitch 0.25 rad, heave rate below 3 m/s.
SEA_VELOCITY = (20.0, "3 x the orbital velocity pi H / T at the surface under the highest waves measured "
                      "(H 30 m, T 15 s: 6.3 m/s)")
ACCELERATION = (10.0 * GRAVITY, "10 g: a hull's own motion in waves stays under 1 g (slamming peaks at the bow "
                                "are of order 1 g)")
ANGLES = {"pitch": "a quarter turn: the hull would stand on end (the linear seakeeping model ends long before)",
          "roll": "a quarter turn: the hull would lie on its side (the linear seakeeping model ends long before)"}
ANGULAR_RATE = (math.pi, "half a turn per second: 30 x a ship's pitch or roll rate in a severe sea")
ANGULAR_ACCELERATION = (math.pi ** 2, "pi^2 rad/s^2: half a turn per second reached in a third of a second")
THETA = (math.pi / 2, "a quarter turn: the foil would stand across the flow, beyond every lift model's range")
SPEED_LOG = (30.0, "58 kn: twice what a displacement ship of this kind can make")


def hull_motion_limits(depth, modes=("heave", "pitch"), displacements=True):
    """{input name: (limit, reason)} of the hull motion a foil at ``depth`` [m] (or its controller) reads:
    the displacements (heave: twice the depth; pitch and roll: a quarter turn; sway and yaw are not watched:
    without a restoring they may drift), the rates and the accelerations."""
    limits = {}
    for m in modes:
        if m in ANGLES or m == "yaw":
            if displacements and m in ANGLES:
                limits[m] = (math.pi / 2, ANGLES[m])
            limits[f"{m}_velocity"] = ANGULAR_RATE
            limits[f"{m}_acceleration"] = ANGULAR_ACCELERATION
        else:
            if displacements and m == "heave":
                limits[m] = (2.0 * depth, f"twice the foil's depth {depth:g} m: the foil would be far out of the "
                                          "water, or the hull far under it")
            limits[f"{m}_velocity"] = SEA_VELOCITY
            limits[f"{m}_acceleration"] = ACCELERATION
    return limits


def _describe_range(minimum, maximum, above):
    if above is not None and maximum is not None:
        return f"expected > {above:g} and <= {maximum:g}"
    if above is not None:
        return f"expected > {above:g}"
    if minimum is not None and maximum is not None:
        return f"expected between {minimum:g} and {maximum:g}"
    if minimum is not None:
        return f"expected >= {minimum:g}"
    if maximum is not None:
        return f"expected <= {maximum:g}"
    return "expected a finite number"


def _list_reader(names):
    """A function returning [d[name] for name in names] (one C-level itemgetter call)."""
    if not names:  # fmi2GetReal with nvr = 0 (itemgetter takes at least one name)
        return lambda d: []
    if len(names) == 1:
        name = names[0]
        return lambda d: [d[name]]
    getter = operator.itemgetter(*names)
    return lambda d: list(getter(d))


class SlaveSupport:
    """Mixin for pythonfmu slaves: ``declare`` a variable bound to an attribute of the same name."""

    def _init_support(self):
        self.units = {}
        #: parameter name -> (minimum, maximum, above): inclusive bounds, and a strict lower bound
        self.ranges = {}
        self.internal_state_names = []
        self._name_cache = {}
        self._input_limits = {}  # input name -> (limit on |value|, reason)
        self._rejected = {}  # name -> the non-finite value refused (not stored)
        self._beyond = {}  # input name -> times a value beyond its limit was set
        self._halt = False  # True while doStep must be refused (a rejected value, an error, after terminate)
        self._terminated = False
        self.error = ""

    def declare(self, name, causality, description, unit="1", start=0.0, kind="real", tunable=False,
                minimum=None, maximum=None, above=None):
        """A variable bound to the attribute ``name``; a parameter's range: ``minimum``/``maximum`` inclusive,
        ``above`` a strict lower bound (lengths, densities); checked at fmi2ExitInitializationMode."""
        setattr(self, name, start)
        if minimum is not None or maximum is not None or above is not None:
            self.ranges[name] = (minimum, maximum, above)
        if kind == "real":
            cls = Real
        elif kind == "integer":
            cls = Integer
        else:
            cls = String
        if causality == "parameter":
            variability = Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
        elif kind == "real":
            variability = Fmi2Variability.continuous
        else:
            variability = Fmi2Variability.discrete
        needs_setter = causality in ("parameter", "input")
        self.register_variable(cls(name, causality=_CAUSALITY[causality], variability=variability,
                                   description=description,
                                   getter=lambda n=name: getattr(self, n),
                                   setter=(lambda v, n=name: setattr(self, n, v)) if needs_setter else None))
        if kind == "real":
            self.units[name] = unit

    def declare_planform(self):
        """The foil's planform (the Wing and VerticalFoil FMUs: the same names)."""
        d = self.declare
        d("span", "parameter", "wing span b", "m", 6.0, above=0.0)
        d("root_chord", "parameter", "root chord", "m", 1.0, above=0.0)
        d("tip_chord", "parameter", "tip chord", "m", 0.5, above=0.0)
        d("sweep_le_deg", "parameter", "leading-edge sweep (geometry only)", "deg", 9.4, minimum=-60.0, maximum=60.0)
        d("pivot_fraction", "parameter", "pivot position from the leading edge, fraction of chord", "1", 1.0 / 3.0,
          minimum=0.0, maximum=1.0)

    def declare_lift_model(self, rotation_centre, kinematic_viscosity=None):
        """The hull's rotation centre and the foil's lift model (the Wing and VerticalFoil FMUs).

        kinematic_viscosity [m^2/s]: given (the Wing), also dynamic stall (lift_model 2) and the Reynolds
        number of the NACA 0012 section data, with this nu as the default; the VerticalFoil takes U c_mac / nu."""
        d = self.declare
        d("rotation_centre_x", "parameter", "hull rotation centre x from midship", "m", rotation_centre[0])
        d("rotation_centre_z", "parameter", "hull rotation centre z from the waterline", "m", rotation_centre[1])
        if kinematic_viscosity is not None:
            d("lift_model", "parameter", "0 linear (paper), 1 NACA 0012 static curve with stall, "
              "2 NACA 0012 with Leishman-Beddoes dynamic stall", start=0, kind="integer")
            d("reynolds", "parameter", "Reynolds number of the NACA 0012 section data; 0: U c_mac / nu", "1", 0.0,
              minimum=0.0)
            d("kinematic_viscosity", "parameter", "nu of the water, for the Reynolds number", "m2/s",
              kinematic_viscosity, above=0.0)
        else:
            d("lift_model", "parameter", "0 linear (paper), 1 NACA 0012 static curve with stall", start=0,
              kind="integer")
        d("unsteady", "parameter", "1: Wagner lift states and added-mass lift", start=0, kind="integer")
        d("chi", "parameter", "lift correction factor", "1", 1.0, minimum=0.0)

    def declare_sea(self):
        """The sea parameters every unit that sees the waves takes (the same names in each FMU)."""
        d = self.declare
        d("sea_state_kind", "parameter", "0 calm, 1 JONSWAP, 2 Pierson-Moskowitz (ITTC), 3 regular wave",
          start=1, kind="integer")
        d("significant_wave_height", "parameter", "Hs of the irregular sea", "m", 5.0, minimum=0.0)
        d("peak_period", "parameter", "Tp of the irregular sea", "s", 11.0, above=0.0)
        d("gamma", "parameter", "JONSWAP peak enhancement factor", "1", 3.3, minimum=1.0, maximum=10.0)
        d("n_components", "parameter", "number of wave components", start=200, kind="integer")
        d("seed", "parameter", "random seed of the wave phases and frequencies", start=1, kind="integer")
        d("ramp_duration", "parameter", "cosine ramp of all wave forcing", "s", 20.0, minimum=0.0)
        d("omega_min_factor", "parameter", "lowest wave frequency / peak frequency", "1", 0.5, above=0.0)
        d("omega_max_factor", "parameter", "highest wave frequency / peak frequency", "1", 5.0, above=0.0)
        d("regular_wave_height", "parameter", "height of the regular wave (sea_state_kind 3)", "m", 1.0, minimum=0.0)
        d("regular_wave_frequency", "parameter", "absolute frequency of the regular wave", "rad/s", 0.8, above=0.0)
        d("heading_deg", "parameter", "wave heading: 180 head seas, 90 beam seas from starboard, 0 following",
          "deg", 180.0)
        d("spreading_s", "parameter", "cos-2s directional spreading exponent s (0: long-crested)", "1", 0.0,
          minimum=0.0)

    def sea_components(self, waves):
        """The sea's components from the declared parameters, built by models.waves (one sea everywhere)."""
        kind = SEA_KINDS.get(int(self.sea_state_kind))
        if kind is None:
            raise ValueError(f"sea_state_kind = {self.sea_state_kind}: expected 0, 1, 2 or 3")
        if kind == "calm":
            return waves.WaveComponents([1.0], [0.0], [0.0], [0.0], float(self.ramp_duration))
        if kind == "regular":
            return waves.RegularWave(float(self.regular_wave_height), float(self.regular_wave_frequency),
                                     0.0, float(self.ramp_duration), float(self.heading_deg)).components()
        spreading = float(self.spreading_s)
        return waves.SeaState.from_parameters(kind, self.significant_wave_height, self.peak_period, self.gamma,
                                              int(self.n_components), int(self.seed), self.ramp_duration,
                                              self.omega_min_factor, self.omega_max_factor, float(self.heading_deg),
                                              spreading if spreading > 0 else None).components()

    # Fast paths for the per-step calls: every flapfoil variable is a plain attribute of its own name,
    # so the names for a list of value references are looked up once and cached (pythonfmu's own
    # get_real/set_real walk the variable objects and call a getter per value).
    def _real_names(self, vrs, setting):
        key = (tuple(vrs), setting)
        names = self._name_cache.get(key)
        if names is None:
            names = []
            for vr in vrs:
                var = self.vars[vr]
                if not isinstance(var, Real):
                    raise TypeError(f"Variable with valueReference={vr} is not of type Real!")
                if setting and var.setter is None:
                    raise TypeError(f"Variable {var.name!r} (valueReference={vr}) cannot be set: it is an "
                                    f"{var.causality.name}")
                names.append(var.name)
            # set_real's check: 1/limit of each watched input, 0 elsewhere (a non-finite value still makes
            # the sum non-finite: 0 x inf is nan)
            scale = tuple(1.0 / self._input_limits[n][0] if n in self._input_limits else 0.0 for n in names)
            # get_real's reader: the C side wants a list back; the calls left before the next range check
            names = self._name_cache[key] = (names, _list_reader(names), scale, [1])
        return names

    def get_real(self, vrs):
        # Real attributes hold floats (or ints the C side converts alike)
        try:
            return self._real_names(vrs, False)[1](self.__dict__)
        except Exception as err:
            self._stop(f"fmi2GetReal: {err}")
            return [math.nan] * len(vrs)

    def set_real(self, vrs, values):
        try:
            entry = self._real_names(vrs, True)
        except Exception as err:
            self._stop(f"fmi2SetReal: {err}")
            return
        if isfinite(sum(values)):  # the per-step path: one sum (a NaN or an inf makes it non-finite)
            self.__dict__.update(zip(entry[0], values))
            if self._rejected:
                self._accept(entry[0])
            left = entry[3]
            left[0] -= 1
            if left[0] <= 0:
                self._check_ranges(entry, values)
        else:
            self._set_checked(entry, values)

    def _set_checked(self, entry, values):
        for name, value in zip(entry[0], values):
            if isfinite(value):
                setattr(self, name, value)
                self._accept((name,))
            else:
                self._rejected[name] = value
                self._halt = True
        self._check_ranges(entry, [v if isfinite(v) else 0.0 for v in values])

    def _check_ranges(self, entry, values):
        """The watched inputs' ranges: on the first call for these variables and every RANGE_CHECK_EVERY-th
        after (a warning, not worth a pass over the values every step; an excursion that lasts is seen)."""
        entry[3][0] = RANGE_CHECK_EVERY
        # every |value| / limit summed is <= 1 only when each is within its limit (0 for unwatched ones)
        if sum(map(mul, map(abs, values), entry[2])) <= 1.0:
            return
        for name, value in zip(entry[0], values):
            limit = self._input_limits.get(name)
            if limit is not None and abs(value) > limit[0]:
                count = self._beyond[name] = self._beyond.get(name, 0) + 1
                if count == 1:  # once per variable: a run may stay beyond it for a while
                    self._report(f"input {name} = {value!r}{self._unit_of(name)} is beyond +/-{limit[0]:.4g} "
                                 f"({limit[1]}); the step is taken (logged once per variable; fmi2Terminate logs "
                                 "how often it was seen)", Fmi2Status.warning)

    def _unit_of(self, name):
        unit = self.units.get(name, "1")
        return "" if unit == "1" else f" {unit}"

    def _accept(self, names):
        for n in names:
            self._rejected.pop(n, None)
        self._halt = bool(self._rejected) or bool(self.error) or self._terminated

    def watch_inputs(self, limits):
        """Log a warning when an input goes beyond its physical range: {name: (limit on |value|, reason)}."""
        self._input_limits = dict(limits)
        self._name_cache.clear()

    # the FMI calls that can fail: what each slave does is in _initialise and _step
    def exit_initialization_mode(self):
        problems = [f"{name} = {value!r}{self._unit_of(name)}: expected a finite number"
                    + (f" ({_describe_range(*self.ranges[name])})" if name in self.ranges else "")
                    for name, value in self._rejected.items()
                    if self.vars[self._vr_of(name)].causality == Fmi2Causality.parameter]
        for name, (minimum, maximum, above) in self.ranges.items():
            value = getattr(self, name)
            if name in self._rejected:
                continue
            if not (math.isfinite(value) and (minimum is None or value >= minimum)
                    and (maximum is None or value <= maximum) and (above is None or value > above)):
                problems.append(f"{name} = {value!r}{self._unit_of(name)}: "
                                f"{_describe_range(minimum, maximum, above)}")
        if problems:
            self._stop("fmi2ExitInitializationMode: " + "; ".join(problems))
            return
        try:
            self._initialise()
        except Exception as err:
            self._stop(f"fmi2ExitInitializationMode: {self._explain(err)}")

    def _vr_of(self, name):
        for vr, var in self.vars.items():
            if var.name == name:
                return vr
        raise KeyError(name)

    def do_step(self, current_time, step_size):
        if self._halt:
            return self._refuse(current_time)
        try:
            self._step(current_time, step_size)
        except Exception as err:
            self._stop(f"fmi2DoStep at t = {current_time:.6g} s: {self._explain(err)}")
            return False
        return True

    def _refuse(self, current_time):
        if self.error:
            why = f"the unit stopped after an error: {self.error}"
        elif self._terminated:
            why = "fmi2Terminate was called"
        else:
            why = "; ".join(f"{n} = {v!r}: expected a finite number" for n, v in self._rejected.items()) + \
                  " (the value was not taken and the unit's state is as it was: set a finite value and step again)"
        self._report(f"fmi2DoStep at t = {current_time:.6g} s refused: {why}", Fmi2Status.error)
        return False

    def terminate(self):
        self._terminated = True
        self._halt = True
        for name, count in self._beyond.items():
            limit = self._input_limits[name][0]
            self._report(f"input {name} was seen beyond +/-{limit:.4g} in {count} range checks (every "
                         f"{RANGE_CHECK_EVERY}th fmi2SetReal of it)", Fmi2Status.warning)

    def _step(self, current_time, step_size):
        raise NotImplementedError

    def _initialise(self):
        raise NotImplementedError

    @staticmethod
    def not_finite(names, values):
        """Raise: a model returned a non-finite value (the slaves test ``isfinite(sum(values))`` first)."""
        bad = [f"{n} = {v!r}" for n, v in zip(names, values) if not isfinite(v)]
        raise FloatingPointError("the model's outputs are not finite (" + ", ".join(bad) + ")")

    @staticmethod
    def _explain(err):
        # a model's refusal of a value is its message; anything else is a defect worth its traceback
        if isinstance(err, (ValueError, FloatingPointError)):
            return str(err)
        return f"{type(err).__name__}: {err}\n{traceback.format_exc()}"

    def _stop(self, message):
        """Stop the unit: every later doStep is refused with this message (see the module docstring)."""
        if not self.error:
            self.error = message
        self._halt = True
        self._report(message, Fmi2Status.error)

    def _report(self, message, status):
        report = f"{self.modelName} ({self.instance_name}): {message}"
        try:  # reaches the master through the FMI logger when it turned logging on
            self.log(report, status)
        except Exception:
            pass
        if status >= Fmi2Status.error and not os.environ.get(MASTER_LOGS):
            # pythonfmu's binary hands messages to the logger only when the master turned logging on
            # (loggingOn): for any other master an error goes to the process's stderr as well
            print(report, file=sys.stderr, flush=True)

    # FMU state: the registered variables *and* the internal state the models hold
    def _get_fmu_state(self):
        state = {v.name: v.getter() for v in self.vars.values()}
        state["__internal__"] = self.internal_state()
        return state

    def _set_fmu_state(self, state):
        for v in self.vars.values():
            if v.name in state and v.setter is not None:
                v.setter(state[v.name])
            elif v.name in state:
                setattr(self, v.name, state[v.name])
        self.restore_internal_state(state.get("__internal__", {}))

    @staticmethod
    def _fmu_state_to_bytes(state):
        return json.dumps(state).encode("utf-8")  # floats round-trip exactly through repr

    @staticmethod
    def _fmu_state_from_bytes(data):
        return json.loads(data.decode("utf-8"))

    def internal_state(self):
        return {}

    def restore_internal_state(self, internal):
        pass


class FoilSlaveSupport(SlaveSupport):
    """What the two foil FMUs (Wing, VerticalFoil) share around their force models: the self-pitch rate and
    acceleration by backward differences of the theta input, the step (``_evaluate`` at the step's end), and
    the internal state that carries the theta history, the Wagner states and the wave probe's grid."""

    def _start_theta_history(self):
        self._theta_prev = float(self.theta)
        self._theta_rate_prev = 0.0

    def _theta_derivatives(self, dt):
        """(theta rate, theta acceleration) over the step dt just taken (0, 0 at initialisation)."""
        theta_rate = (float(self.theta) - self._theta_prev) / dt if dt > 0 else 0.0
        theta_acc = (theta_rate - self._theta_rate_prev) / dt if dt > 0 else 0.0
        return theta_rate, theta_acc

    def _remember_theta(self, theta_rate):
        self.theta_rate = theta_rate
        self._theta_prev = float(self.theta)
        self._theta_rate_prev = theta_rate

    def _step(self, current_time, step_size):
        self._evaluate(current_time + step_size, step_size)

    def _foil_state(self, wing, probe):
        return {"wagner": list(wing.wagner_state), "theta_prev": self._theta_prev,
                "theta_rate_prev": self._theta_rate_prev, "waves": probe.snapshot()}

    def _restore_foil_state(self, wing, probe, internal):
        wing.wagner_state = [float(v) for v in internal["wagner"]]
        self._theta_prev = float(internal["theta_prev"])
        self._theta_rate_prev = float(internal["theta_rate_prev"])
        probe.restore(internal.get("waves"))
