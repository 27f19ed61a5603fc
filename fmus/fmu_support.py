"""What every flapfoil slave shares: declaring variables with units, and full FMU state.

Embedded in each FMU next to the models it wraps (numpy and the FMU's own
copy of pythonfmu only).  Units and descriptions are declared here and
written into modelDescription.xml by :mod:`build` (pythonfmu has no unit
attribute of its own).
"""

from __future__ import annotations

import json
import math
import operator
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
}

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output, "local": Fmi2Causality.local}


SEA_KINDS = {0: "calm", 1: "jonswap", 2: "pierson-moskowitz", 3: "regular"}

#: set by flapfoil's master, which instantiates every unit with logging on and keeps their messages
MASTER_LOGS = "FLAPFOIL_MASTER_RECEIVES_FMU_LOGS"


def _list_reader(names):
    """A function returning [d[name] for name in names] (one C-level itemgetter call)."""
    if len(names) == 1:
        name = names[0]
        return lambda d: [d[name]]
    getter = operator.itemgetter(*names)
    return lambda d: list(getter(d))


class SlaveSupport:
    """Mixin for pythonfmu slaves: ``declare`` a variable bound to an attribute of the same name."""

    def _init_support(self):
        self.units = {}
        self.internal_state_names = []
        self._name_cache = {}

    def declare(self, name, causality, description, unit="1", start=0.0, kind="real", tunable=False):
        setattr(self, name, start)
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
        d("span", "parameter", "wing span b", "m", 6.0)
        d("root_chord", "parameter", "root chord", "m", 1.0)
        d("tip_chord", "parameter", "tip chord", "m", 0.5)
        d("sweep_le_deg", "parameter", "leading-edge sweep (geometry only)", "deg", 9.4)
        d("pivot_fraction", "parameter", "pivot position from the leading edge, fraction of chord", "1", 1.0 / 3.0)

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
            d("reynolds", "parameter", "Reynolds number of the NACA 0012 section data; 0: U c_mac / nu", "1", 0.0)
            d("kinematic_viscosity", "parameter", "nu of the water, for the Reynolds number", "m2/s",
              kinematic_viscosity)
        else:
            d("lift_model", "parameter", "0 linear (paper), 1 NACA 0012 static curve with stall", start=0,
              kind="integer")
        d("unsteady", "parameter", "1: Wagner lift states and added-mass lift", start=0, kind="integer")
        d("chi", "parameter", "lift correction factor", "1", 1.0)

    def declare_sea(self):
        """The sea parameters every unit that sees the waves takes (the same names in each FMU)."""
        d = self.declare
        d("sea_state_kind", "parameter", "0 calm, 1 JONSWAP, 2 Pierson-Moskowitz (ITTC), 3 regular wave",
          start=1, kind="integer")
        d("significant_wave_height", "parameter", "Hs of the irregular sea", "m", 5.0)
        d("peak_period", "parameter", "Tp of the irregular sea", "s", 11.0)
        d("gamma", "parameter", "JONSWAP peak enhancement factor", "1", 3.3)
        d("n_components", "parameter", "number of wave components", start=200, kind="integer")
        d("seed", "parameter", "random seed of the wave phases and frequencies", start=1, kind="integer")
        d("ramp_duration", "parameter", "cosine ramp of all wave forcing", "s", 20.0)
        d("omega_min_factor", "parameter", "lowest wave frequency / peak frequency", "1", 0.5)
        d("omega_max_factor", "parameter", "highest wave frequency / peak frequency", "1", 5.0)
        d("regular_wave_height", "parameter", "height of the regular wave (sea_state_kind 3)", "m", 1.0)
        d("regular_wave_frequency", "parameter", "absolute frequency of the regular wave", "rad/s", 0.8)
        d("heading_deg", "parameter", "wave heading: 180 head seas, 90 beam seas from starboard, 0 following",
          "deg", 180.0)
        d("spreading_s", "parameter", "cos-2s directional spreading exponent s (0: long-crested)", "1", 0.0)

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
            # get_real's reader: the C side wants a list back
            names = self._name_cache[key] = (names, _list_reader(names))
        return names

    def get_real(self, vrs):
        # Real attributes hold floats (or ints the C side converts alike)
        return self._real_names(vrs, False)[1](self.__dict__)

    def set_real(self, vrs, values):
        self.__dict__.update(zip(self._real_names(vrs, True)[0], values))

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

    def fail(self, what, time, err):
        """Log the full traceback (pythonfmu passes only the repr to the master) and re-raise with context."""
        tb = traceback.format_exc()
        report = f"{self.modelName} ({self.instance_name}) failed in {what} at t = {time:.6g} s:\n{tb}"
        try:  # reaches the master through the FMI logger (pythonfmu itself passes on only the repr)
            self.log(report, Fmi2Status.error)
        except Exception:
            pass
        if not os.environ.get(MASTER_LOGS):
            # pythonfmu's binary hands messages to the logger only when the master turned logging on
            # (loggingOn): for any other master the report goes to the process's stderr as well
            print(report, file=sys.stderr, flush=True)
        raise RuntimeError(f"{self.modelName} unit {self.instance_name!r}, {what} at t = {time:.6g} s: "
                           f"{type(err).__name__}: {err}") from err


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

    def do_step(self, current_time, step_size):
        try:
            self._evaluate(current_time + step_size, step_size)
        except Exception as err:
            self.fail("do_step", current_time, err)
        return True

    def _foil_state(self, wing, probe):
        return {"wagner": list(wing.wagner_state), "theta_prev": self._theta_prev,
                "theta_rate_prev": self._theta_rate_prev, "waves": probe.snapshot()}

    def _restore_foil_state(self, wing, probe, internal):
        wing.wagner_state = [float(v) for v in internal["wagner"]]
        self._theta_prev = float(internal["theta_prev"])
        self._theta_rate_prev = float(internal["theta_rate_prev"])
        probe.restore(internal.get("waves"))
