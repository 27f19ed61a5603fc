"""The ship's own propulsion, four kinds sharing the section ``propulsion:``: surge (Surge.fmu), the propeller
(Propeller.fmu), the engine and shaft with its governor (Machinery.fmu), and the operating mode
(PropulsionController.fmu).  The ship template adds them when the scenario's ``propulsion.mode`` is given
(orchestrator/system.py); docs/propulsion.md.

The propeller and engine are sized for the hull's calm-water resistance at ``design_speed_kn``
(models/operating_point.size_propulsion); a run starts at the calm-water operating point of its setting.  The
surge's speed is what the propeller, the foils' inflow and their pitch laws read; the hull's linear seakeeping
and the waves' encounter stay at the nominal speed (``ship.speed_kn``).  The four units step every
``propulsion.step`` (their own communication step, the master's multirate).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import asdict
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from flapfoil.fmus.build import UNITS
from flapfoil.models.constants import KNOT

from ..sea import sea_parameters
from ..sections import ScenarioError, Section
from . import UnitKind

#: what a voyage leg's or a fuel map cell's setting sets in the base scenario, by the propulsion mode it needs
SETTING_KEYS = {"speed_kn": ("constant_speed", ("propulsion.ship_speed_kn", "ship.speed_kn")),
                "power_kW": ("constant_power", ("propulsion.brake_power_kW",))}
MODE_CODES = {"constant_shaft_speed": 0, "constant_power": 1, "constant_speed": 2}


class PropulsionSection(Section):
    """The ship's propulsion (``propulsion:``): given a ``mode``, the ship template adds surge, a propeller, the
    machinery and the operating mode's controller; without one the ship runs at its constant speed."""

    mode: Optional[Literal["constant_power", "constant_speed", "constant_shaft_speed"]] = Field(
        default=None, description="what is held: the engine's brake power, the ship speed, or the shaft speed "
                                  "(default: no propulsion, the speed a constant)")
    design_speed_kn: float = Field(default=10.6, gt=0, le=40, description="the calm-water speed the propeller "
                                   "and engine are sized for [kn] (models/operating_point.size_propulsion)")
    brake_power_kW: Optional[float] = Field(default=None, gt=0, description="constant_power: the brake power "
                                            "held [kW] (default: the calm-water brake power at the design speed)")
    ship_speed_kn: Optional[float] = Field(default=None, gt=0, description="constant_speed: the ship speed "
                                           "held [kn] (default: the design speed)")
    shaft_speed_rpm: Optional[float] = Field(default=None, gt=0, description="constant_shaft_speed: the shaft "
                                             "speed held [rpm] (default: the design point's)")
    step: Optional[float] = Field(default=0.5, gt=0, description="the propulsion units' own communication "
                                  "step [s], a whole multiple of simulation.step (null: simulation.step); the "
                                  "surge and the engine are slow beside the waves, and a quarter of the encounter "
                                  "period still samples the propeller's inflow (docs/propulsion.md: the study)")
    settle_s: Optional[float] = Field(default=None, ge=0, description="the time after the sea's ramp the "
                                      "propulsion's statistics skip, the ship's speed settling from its calm-water "
                                      "start [s] (default: three surge time constants (m + A11)/R'(u) at the "
                                      "setting's calm-water point)")
    governor_bandwidth: float = Field(default=4.0, gt=0, le=50, description="the shaft-speed governor's "
                                      "closed-loop bandwidth [rad/s]")
    wave_inflow: bool = Field(default=True, description="the incident wave's axial velocity at the propeller")
    added_resistance_method: Literal["auto", "gerritsma_beukelman", "gerritsma_beukelman_faltinsen", "snnm"] = Field(
        default="auto", description="the added resistance R_waves the surge takes, its mean and Newman's slow "
        "variation; auto: SNNM above Fn 0.2, Gerritsma-Beukelman at or below it (docs/propulsion.md: why); "
        "the summary gives the mean balance by every method beside it")


@functools.lru_cache(maxsize=8)
def _design(particulars_json, design_speed):
    from flapfoil.models.calm_water_resistance import ResistanceParticulars
    from flapfoil.models.operating_point import size_propulsion

    return size_propulsion(ResistanceParticulars(**json.loads(particulars_json)), design_speed)


def particulars(sim):
    from flapfoil.models.added_resistance import load_sections, sections_path_for
    from flapfoil.models.hydrodynamic_database import database_source
    from flapfoil.models.resistance_balance import hull_particulars

    sections = load_sections(sections_path_for(*database_source(sim.scenario.ship.hull)))
    p = hull_particulars(sim.db, sections, sim.scenario.ship.form.overrides())
    if p is None:
        raise ScenarioError(f"key 'propulsion': hull {sim.scenario.ship.hull!r} has no Holtrop-Mennen "
                            "particulars; expected a hull with them (its mesh or its database)")
    return p


def _cached(sim, key, compute):
    """One value per run (the CoSimulation and its bare-hull comparison share it)."""
    cache = sim.__dict__.setdefault("_propulsion_cache", {})
    if key not in cache:
        cache[key] = compute()
    return cache[key]


def propulsion_design(sim):
    """(particulars, the design dict of size_propulsion, the calm-water operating point at the setting, the
    setting in SI, the surge's mass and added mass), once per run."""
    return _cached(sim, "design", lambda: _propulsion_design(sim))


def _propulsion_design(sim):
    from flapfoil.models.operating_point import operating_point, speed_at_delivered_power
    from flapfoil.models.surge import holtrop_mennen_resistance, soding_surge_added_mass

    s = sim.scenario.propulsion
    if s.mode is None:
        raise ScenarioError("key 'propulsion.mode': None; expected constant_power, constant_speed or "
                            "constant_shaft_speed for a system with propulsion units")
    p = particulars(sim)
    d = _design(json.dumps(asdict(p), sort_keys=True), s.design_speed_kn * KNOT)
    sp, t, eta = d["ship_propeller"], d["factors"].thrust_deduction, d["gearbox_efficiency"] * d["shaft_efficiency"]
    resistance = holtrop_mennen_resistance(p, d["version"])
    max_shaft = 1.05 * d["mcr_engine_speed_rad_s"] / d["gear_ratio"]
    if s.mode == "constant_power":
        setting = (s.brake_power_kW * 1e3 if s.brake_power_kW is not None else d["brake_power_W"])
        if setting > d["mcr_power_W"]:
            raise ScenarioError(f"key 'propulsion.brake_power_kW': {setting / 1e3:.6g} kW is above the engine's "
                                f"reach; expected 0 to {d['mcr_power_W'] / 1e3:.6g} kW (its MCR)")
        u = speed_at_delivered_power(sp, t, resistance, setting * eta)
    elif s.mode == "constant_speed":
        u = setting = (s.ship_speed_kn * KNOT if s.ship_speed_kn is not None else s.design_speed_kn * KNOT)
        reach = speed_at_delivered_power(sp, t, resistance, d["mcr_power_W"] * eta)
        if u > reach:
            raise ScenarioError(f"key 'propulsion.ship_speed_kn': {u / KNOT:.6g} kn is above the engine's reach; "
                                f"expected 0 to {reach / KNOT:.4g} kn (its MCR in calm water)")
    else:
        from flapfoil.models.operating_point import speed_at_shaft_speed

        setting = (s.shaft_speed_rpm * math.pi / 30 if s.shaft_speed_rpm is not None
                   else d["operating_point"].shaft_speed)
        if setting > max_shaft:
            raise ScenarioError(f"key 'propulsion.shaft_speed_rpm': {setting * 30 / math.pi:.6g} rpm is above the "
                                f"engine's reach; expected 0 to {max_shaft * 30 / math.pi:.6g} rpm (its overspeed "
                                "limit through the gearbox)")
        u = speed_at_shaft_speed(sp, t, resistance, setting)
    op = operating_point(sp, t, resistance(u), u)
    mass = p.rho * p.displacement_volume
    return p, d, op, setting, mass, soding_surge_added_mass(p.displacement_volume, p.length, p.rho)


def off_surge_heading(heading_deg, spreading_s=None):
    """Why the surge's added resistance R_waves does not cover a sea from ``heading_deg`` (flapfoil's wave
    heading, 180 head seas), or None where it does: its frequency-domain reference is of long-crested head
    seas only (off them the surge runs without R_waves)."""
    if float(heading_deg) != 180.0 or (spreading_s or 0.0) > 0:
        return "the frequency-domain RAOs are of long-crested head seas only"
    return None


def surge_method(sim):
    """The added-resistance method the surge takes: the section's, or for ``auto`` SNNM above Fn 0.2 (Fn on
    the length of the ship's database at the nominal speed) and Gerritsma-Beukelman at or below it.  At Fn 0.2
    the three methods are within 0.3 points of each other on Journee's Wigley hulls (docs/hull_pipeline.md);
    above it the strip method's peak keeps growing with speed and SNNM's does not, and Wigley I measured at
    Fn 0.3 has the strip method (with Faltinsen's reflection) 45 % off the peaks, SNNM 24 % (issue 35)."""
    from flapfoil.models.constants import GRAVITY

    method = sim.scenario.propulsion.added_resistance_method
    if method != "auto":
        return method
    return "snnm" if sim.speed / math.sqrt(GRAVITY * sim.length) > 0.2 else "gerritsma_beukelman"


def statistics_start(sim):
    """The time [s] the propulsion's statistics start: the sea's ramp, then ``propulsion.settle_s`` or three
    surge time constants (m + A11) / R'(u) at the calm-water point of the setting, the speed's settling from
    where the run starts to the waves' mean (e^-3: 5 % of the start's offset left, and falling)."""
    settle = sim.scenario.propulsion.settle_s
    if settle is not None:
        return float(sim.scenario.sea.ramp) + settle
    p, d, op, _, mass, added = propulsion_design(sim)
    from flapfoil.models.surge import holtrop_mennen_resistance

    r = _cached(sim, "resistance", lambda: holtrop_mennen_resistance(p, d["version"]))
    u = op.ship_speed
    slope = (r(u * 1.01) - r(u * 0.99)) / (0.02 * u)
    return float(sim.scenario.sea.ramp) + 3.0 * (mass + added) / slope


def _windows(sim, columns, bare):
    """The run's columns and its bare twin's (on the same times, which only the run's carry) from
    :func:`statistics_start` on; None for both when the record ends before it."""
    if columns is None or "time" not in columns:
        return columns, bare
    keep = np.asarray(columns["time"]) >= statistics_start(sim)
    if not keep.any():
        return None, None
    return ({k: np.asarray(v)[keep] for k, v in columns.items()},
            None if bare is None else {k: np.asarray(v)[keep] for k, v in bare.items()})


def _mean(columns, key):
    return float(np.mean(columns[key])) if columns is not None and key in columns and len(columns[key]) else None


def _with_twin(out, key, unit, columns, bare, variable, scale):
    """out[key_unit] from the run, out[key_without_foil_unit] from the bare run (the unit last)."""
    value = _mean(columns, variable)
    if value is not None:
        out[f"{key}_{unit}"] = value * scale
    twin = _mean(bare, variable)
    if twin is not None:
        out[f"{key}_without_foil_{unit}"] = twin * scale


class _AtSpeed:
    """The run's CoSimulation seen at another ship speed (what the frequency-domain models read of it)."""

    def __init__(self, sim, speed):
        self._sim, self.speed = sim, float(speed)

    def __getattr__(self, name):
        return getattr(self._sim, name)


@functools.lru_cache(maxsize=4)
def _hull(name):
    from flapfoil.models.hull_geometry import load_hull

    return load_hull(name)


def added_resistance_speeds(sim):
    """The ship speeds [m/s] the surge's added resistance is tabulated at: the database's stored speeds above
    rest (their own coefficients, nothing derived; the foils' linear model needs a forward speed), 0.5 m/s
    apart at least, up to the first past 1.15 times the faster of the nominal speed and the calm-water speed
    of the setting (a ship in waves runs slower).  Below the lowest the surge holds its row."""
    _, _, op, _, _, _ = propulsion_design(sim)
    top = 1.15 * max(sim.speed, op.ship_speed)
    grid = []
    for u in sorted(float(v) for v in sim.db.speeds if v > 0):
        if not grid or u - grid[-1] >= 0.5:
            grid.append(u)
            if u >= top:
                break
    return grid


def _curves_at(sim, system, speed):
    """{method: (R_aw/zeta_a^2 without the foils, with them)} at ``speed`` on the frequency-domain RAOs there
    (models/added_resistance_methods.added_resistance_curves_by_method), with the foils under the paper law
    when the system has them; (None, why not) where that reference does not model the system."""
    from flapfoil.models.added_resistance import load_sections, sections_path_for
    from flapfoil.models.added_resistance_methods import added_resistance_curves_by_method
    from flapfoil.models.coupled_frequency_domain import coupled_raos
    from flapfoil.models.hydrodynamic_database import database_source
    from flapfoil.models.seakeeping import response_amplitude_operators

    from ..sea import sea_components
    from . import role_of

    scenario = sim.scenario
    components = sea_components(scenario, sim.length)
    sections = load_sections(sections_path_for(*database_source(scenario.ship.hull)))
    at = _AtSpeed(sim, speed)
    bare = response_amplitude_operators(sim.db, speed, components.omega)
    foils = [(n, u) for n, u in system.units.items() if role_of(u).foil]
    raos = bare
    if foils:
        c = scenario.controller
        models = []
        for name, unit in foils:
            kind = role_of(unit)
            w, why = kind.reference_foil(name, unit, scenario)
            if w is None or c.law != "paper" or c.fmu is not None:
                return None, "; ".join(why) or "the foils' controller is not the paper law"
            models.append(kind.frequency_domain(w, at))
        raos = coupled_raos(sim.db, models, [c.feathering] * len(models), components.omega,
                            angle_reference=c.angle_reference, measures=c.measures)
    return added_resistance_curves_by_method(_hull(scenario.ship.hull), sections, bare, raos, speed, sim.x_r,
                                             components), ""


def added_resistance_table(sim, system, method=None):
    """(speeds [m/s], rows of R_aw(w_i; u)/zeta_a^2 [N/m^2], one per speed and sea component, what they are):
    the section's added-resistance method on the frequency-domain RAOs of this system at each speed of
    :func:`added_resistance_speeds` (its foils under the paper law when it has them, else the bare hull);
    (None, None, why not) where that reference does not model the system.  ``method``: another method
    than the surge's (:func:`surge_method`)."""
    from . import role_of

    scenario = sim.scenario
    method = surge_method(sim) if method is None else method
    if scenario.sea.kind == "calm":
        return None, None, "calm water"
    off = off_surge_heading(scenario.sea.heading_deg, scenario.sea.spreading_s)
    if off:
        return None, None, off
    n_foils = sum(1 for u in system.units.values() if role_of(u).foil)
    speeds, rows = [], []
    for u in added_resistance_speeds(sim):
        curves, why = _cached(sim, ("curves", u), lambda: _curves_at(sim, sim.system, u))
        if curves is None:
            return None, None, why
        if method not in curves:
            return None, None, f"added_resistance_method {method!r} does not cover the sea's heading"
        speeds.append(u)
        rows.append(curves[method][1 if n_foils else 0])
    whose = (f"the hull with {n_foils} foil{'s' if n_foils > 1 else ''} under the paper law" if n_foils
             else "the bare hull")
    return speeds, rows, (f"{method} on the frequency-domain RAOs of {whose}, at the running speed (tabulated at "
                          f"{', '.join(f'{u / KNOT:.2f}' for u in speeds)} kn)")


class _Propulsion(UnitKind):
    section_key, section = "propulsion", PropulsionSection

    def reference_foil(self, name, unit, scenario):
        return None, []  # it acts in surge only: the linear reference's heave and pitch are the same

    def check_unit(self, unit_section):
        section = getattr(unit_section, self.section_key, None)
        if section is not None and section.mode is None:
            raise ValueError("a propulsion unit's section needs a mode: constant_power, constant_speed or "
                             "constant_shaft_speed")

    def describe(self, name, unit, scenario):
        s = self.section_of(unit, scenario)
        return f"{name} ({self.name.replace('_', ' ')}, {s.mode or 'no mode'})"


class SurgeKind(_Propulsion):
    name = "surge"
    fmu_spec = UNITS["surge"]
    inputs = ("propeller_thrust", "foil_thrust")
    outputs = recorded = ("ship_speed", "calm_water_resistance", "wave_resistance")
    direct_feedthrough = False
    description = "the ship's speed as a state: surge under propeller, foils, calm-water and wave resistance"
    osp_groups = (("Force", "propeller_thrust_in", ["propeller_thrust"]),
                  ("Force", "foil_thrust_in", ["foil_thrust"]),
                  ("LinearVelocity", "ship_speed_out", ["ship_speed"]))

    def parameters(self, unit, sim, system, interface, connections):
        p, d, op, _, mass, added = propulsion_design(sim)
        speeds, rows, _ = added_resistance_table(sim, system)
        return {"mass": mass, "added_mass": added, "thrust_deduction": d["factors"].thrust_deduction,
                "initial_speed": op.ship_speed, "resistance_particulars": json.dumps(asdict(p)),
                "resistance_version": int(d["version"]),
                "added_resistance_coefficients": ";".join(",".join(repr(float(v)) for v in row) for row in rows)
                if rows is not None else "",
                "added_resistance_speeds": ",".join(repr(float(u)) for u in speeds) if speeds is not None else "",
                **sea_parameters(sim.scenario, sim.length)}

    def run_statistics(self, name, unit, sim, columns, bare):
        _, _, op, _, _, _ = propulsion_design(sim)
        columns, bare = _windows(sim, columns, bare)
        out = {"propulsion_statistics_from_s": statistics_start(sim)}
        _with_twin(out, "mean_ship_speed", "kn", columns, bare, "ship_speed", 1 / KNOT)
        _with_twin(out, "mean_wave_resistance", "N", columns, bare, "wave_resistance", 1.0)
        # against calm water at the same setting: the operating point the run starts from
        if "mean_ship_speed_kn" in out:
            out["speed_loss_kn"] = op.ship_speed / KNOT - out["mean_ship_speed_kn"]
        if "mean_ship_speed_without_foil_kn" in out:
            out["speed_loss_without_foil_kn"] = op.ship_speed / KNOT - out["mean_ship_speed_without_foil_kn"]
        out["calm_water_ship_speed_kn"] = op.ship_speed / KNOT
        return out


class PropellerKind(_Propulsion):
    name = "propeller"
    fmu_spec = UNITS["propeller"]
    inputs = ("shaft_speed", "ship_speed", "heave", "pitch")
    recorded = ("propeller_thrust", "propeller_torque", "advance_ratio", "propeller_immersion", "disc_fraction",
                "delivered_power", "axial_wave_velocity")
    outputs = recorded + ("propeller_torque_coefficient",)
    description = "a Wageningen B-series propeller behind the hull: thrust, torque, ventilation near the surface"
    osp_groups = (("AngularVelocity", "shaft_speed_in", ["shaft_speed"]),
                  ("LinearVelocity", "ship_speed_in", ["ship_speed"]),
                  ("Force", "propeller_thrust_out", ["propeller_thrust"]),
                  ("Torque", "propeller_torque_out", ["propeller_torque"]))

    def parameters(self, unit, sim, system, interface, connections):
        p, d, _, _, _, _ = propulsion_design(sim)
        sp = d["ship_propeller"]
        pr = sp.propeller
        return {"blades": pr.blades, "area_ratio": pr.area_ratio, "pitch_ratio": pr.pitch_ratio,
                "diameter": pr.diameter, "wake_fraction": sp.wake_fraction,
                "relative_rotative_efficiency": sp.relative_rotative_efficiency, "x_position": sp.x,
                "z_position": sp.z, "rotation_centre_x": sim.x_r, "water_density": sp.rho,
                "kinematic_viscosity": sp.kinematic_viscosity, "speed": sim.speed,
                "wave_inflow": int(sim.scenario.propulsion.wave_inflow), **sea_parameters(sim.scenario, sim.length)}

    def run_statistics(self, name, unit, sim, columns, bare):
        columns, bare = _windows(sim, columns, bare)
        out = {}
        _with_twin(out, "mean_delivered_power", "kW", columns, bare, "delivered_power", 1e-3)
        _with_twin(out, "mean_propeller_thrust", "N", columns, bare, "propeller_thrust", 1.0)
        for key, cols in (("propeller_emergence_fraction", columns), ("propeller_emergence_without_foil_fraction", bare)):
            if cols is not None and "disc_fraction" in cols and len(cols["disc_fraction"]):
                out[key] = float((cols["disc_fraction"] < 1.0).mean())
        return out


class MachineryKind(_Propulsion):
    name = "machinery"
    fmu_spec = UNITS["machinery"]
    inputs = ("propeller_torque", "propeller_torque_coefficient", "shaft_speed_setpoint")
    outputs = recorded = ("shaft_speed", "engine_speed", "fuel_index", "brake_power")
    direct_feedthrough = False
    description = "the engine (load diagram), gearbox and shaft with the shaft-speed governor"
    osp_groups = (("Torque", "propeller_torque_in", ["propeller_torque"]),
                  ("AngularVelocity", "shaft_speed_setpoint_in", ["shaft_speed_setpoint"]),
                  ("AngularVelocity", "shaft_speed_out", ["shaft_speed"]))

    def parameters(self, unit, sim, system, interface, connections):
        from flapfoil.models.machinery import Engine, Transmission, speed_governor_gains

        _, d, op, _, _, _ = propulsion_design(sim)
        engine = Engine(d["mcr_power_W"], d["mcr_engine_speed_rad_s"])
        trans = Transmission(d["gear_ratio"], d["gearbox_efficiency"], d["shaft_efficiency"])
        kp, ki = speed_governor_gains(d["shaft_inertia_kg_m2"], trans, engine, op.shaft_speed, op.torque,
                                      sim.scenario.propulsion.governor_bandwidth)
        return {"mcr_power": d["mcr_power_W"], "mcr_engine_speed": d["mcr_engine_speed_rad_s"],
                "gear_ratio": d["gear_ratio"], "gearbox_efficiency": d["gearbox_efficiency"],
                "shaft_efficiency": d["shaft_efficiency"], "shaft_inertia": d["shaft_inertia_kg_m2"],
                "governor_kp": kp, "governor_ki": ki, "initial_shaft_speed": op.shaft_speed,
                "initial_propeller_torque": op.torque}

    def run_statistics(self, name, unit, sim, columns, bare):
        columns, bare = _windows(sim, columns, bare)
        out = {}
        _with_twin(out, "mean_brake_power", "kW", columns, bare, "brake_power", 1e-3)
        _with_twin(out, "mean_fuel_index", "fraction", columns, bare, "fuel_index", 1.0)
        from ..fuel_summary import fuel_statistics  # the fuel and CO2 keys (docs/voyage.md)

        out.update(fuel_statistics(sim.scenario.fuel, self.section_of(unit, sim.scenario),
                                   propulsion_design(sim)[1]["mcr_power_W"], columns, bare))
        return out


class PropulsionControllerKind(_Propulsion):
    name = "propulsion_controller"
    fmu_spec = UNITS["propulsion_controller"]
    inputs = ("brake_power", "ship_speed")
    outputs = recorded = ("shaft_speed_setpoint",)
    description = "the operating mode: constant shaft speed, constant power or constant ship speed"
    osp_groups = (("AngularVelocity", "shaft_speed_setpoint_out", ["shaft_speed_setpoint"]),)

    def parameters(self, unit, sim, system, interface, connections):
        from flapfoil.models.machinery import outer_loop_gains

        p, d, op, setting, mass, added = propulsion_design(sim)
        s = sim.scenario.propulsion
        eta = d["gearbox_efficiency"] * d["shaft_efficiency"]
        brake = op.delivered_power / eta
        slope = 2.0 * op.resistance / op.ship_speed  # R ~ u^2 about the point: the surge's time constant
        kind = {"constant_power": "power", "constant_speed": "ship_speed"}.get(s.mode)
        kp, ki = (outer_loop_gains(kind, op.shaft_speed, brake, op.ship_speed, (mass + added) / slope,
                                   s.governor_bandwidth) if kind else (0.0, 0.0))
        return {"mode": MODE_CODES[s.mode], "setting": setting, "feedforward_shaft_speed": op.shaft_speed,
                "kp": kp, "ki": ki, "max_shaft_speed": 1.05 * d["mcr_engine_speed_rad_s"] / d["gear_ratio"]}

    def run_statistics(self, name, unit, sim, columns, bare):
        """The foils' saving: in power at the same speed (constant speed), in speed at the same power (constant
        power), each against the run without the foils on the same waves; and the mean balance of the same
        run by every added-resistance method (:func:`mean_balance_statistics`)."""
        section = self.section_of(unit, sim.scenario)
        mode = section.mode
        method = surge_method(sim)
        out = {"propulsion_added_resistance_method": method}
        if _windows(sim, columns, None)[0] is None:
            out["propulsion_statistics_note"] = (f"the record ends before the propulsion's statistics start at "
                                                 f"{statistics_start(sim):.0f} s (the sea's ramp and the surge's "
                                                 "settling, propulsion.settle_s): no speed, power or saving")
        columns, bare = _windows(sim, columns, bare)
        out.update(mean_balance_statistics(sim, columns, bare))
        if columns is None:
            return out
        if bare is None:
            out["propulsion_saving_note"] = "no run without the foils (the system has none): no saving"
            return out
        p, p0 = _mean(columns, "brake_power"), _mean(bare, "brake_power")
        u, u0 = _mean(columns, "ship_speed"), _mean(bare, "ship_speed")
        if mode == "constant_speed" and p is not None and p0:
            setting = (section.ship_speed_kn if section.ship_speed_kn is not None else section.design_speed_kn) * KNOT
            off = [who for who, v in (("with", u), ("without", u0)) if v is None or abs(v / setting - 1) > 0.01]
            if off:
                out["propulsion_saving_note"] = (f"the run {' and '.join(off)} the foils did not hold the speed "
                                                 "within 1 % (the engine at its limit, or the record too short "
                                                 "for the speed loop): no saving at the same speed")
            else:
                out["brake_power_saving_at_same_speed_fraction"] = 1.0 - p / p0
        astern = [who for who, cols in (("with", columns), ("without", bare))
                  if "ship_speed" in cols and len(cols["ship_speed"]) and np.min(cols["ship_speed"]) < 0]
        if mode == "constant_power" and astern:
            out["propulsion_saving_note"] = (f"the run {' and '.join(astern)} the foils was pushed astern "
                                             "(the resistance ahead beyond the engine's thrust): no saving at "
                                             "the same power")
        elif mode == "constant_power" and u is not None and u0:
            out["speed_gain_at_same_power_kn"] = (u - u0) / KNOT
            out["speed_gain_at_same_power_fraction"] = u / u0 - 1.0
        out["propulsion_note"] = (f"{mode}: the ship's speed a state (surge), read by the foils' controllers; the "
                                  "hull's linear seakeeping at the nominal speed ship.speed_kn "
                                  f"({sim.speed / KNOT:.4g} kn); R_waves: the mean added resistance and Newman's "
                                  f"slow variation by {method} on the frequency-domain RAOs of the system (its "
                                  "foils under the paper law) at the running speed; statistics from "
                                  f"{statistics_start(sim):.0f} s")
        return out


def _foil_thrust(sim, columns):
    """The mean thrust [N] of the system's foils in a run's columns (0 without foils)."""
    from . import role_of

    total = 0.0
    for n in (n for n, u in sim.system.units.items() if role_of(u).foil):
        for key in (f"{n}.thrust", "thrust"):
            if columns is not None and key in columns:
                total += _mean(columns, key)
                break
    return total


def mean_balance(sim, system, method, delivered_power=None, foil_thrust=0.0, speed=None):
    """The mean balance R_calm(u) + R_aw(u) - T_foil = (1 - t) T(u) in the frequency domain, R_aw(u) the mean
    added resistance of ``method`` in the run's sea at speed u (:func:`added_resistance_table`), T(u) the
    calm-water B-series thrust at the self-propulsion point: given ``delivered_power`` [W], the speed [m/s]
    it makes; given ``speed``, the delivered power [W] it takes.  None where the method does not model the
    system."""
    from flapfoil.models.operating_point import operating_point, speed_at_delivered_power
    from flapfoil.models.surge import holtrop_mennen_resistance, mean_added_resistance

    from ..sea import sea_components

    p, d, _, _, _, _ = propulsion_design(sim)
    speeds, rows, _ = added_resistance_table(sim, system, method)
    if rows is None:
        return None
    amplitudes = sea_components(sim.scenario, sim.length).amplitude
    r_calm = _cached(sim, "resistance", lambda: holtrop_mennen_resistance(p, d["version"]))

    def resistance(u):
        return r_calm(u) + mean_added_resistance(amplitudes, speeds, rows, u) - foil_thrust

    resistance.max_speed = r_calm.max_speed
    sp, t = d["ship_propeller"], d["factors"].thrust_deduction
    if speed is not None:
        return operating_point(sp, t, resistance(speed), speed).delivered_power
    return speed_at_delivered_power(sp, t, resistance, delivered_power)


def mean_balance_statistics(sim, columns, bare):
    """The mean balance of the run and of its bare twin by every added-resistance method, at the run's own
    mean delivered power (constant power, shaft speed) or its held speed (constant speed), with the run's mean
    foil thrust: the speed it makes and its loss against calm water, or the brake power it takes.  The
    surge's own method's value is given without ``_by_method`` (the run is checked against it)."""
    from flapfoil.models.added_resistance_methods import METHODS

    section = sim.scenario.propulsion
    if sim.scenario.sea.kind == "calm":
        return {}
    _, d, op, _, _, _ = propulsion_design(sim)
    eta = d["gearbox_efficiency"] * d["shaft_efficiency"]
    by = {}
    for twin, system, cols in (("", sim.system, columns), ("_without_foil", sim.system.without_wings(), bare)):
        if cols is None or "ship_speed" not in cols or not len(cols["ship_speed"]):
            continue
        foil = _foil_thrust(sim, cols) if twin == "" else 0.0
        for method in METHODS:
            if section.mode == "constant_speed":
                held = (section.ship_speed_kn or section.design_speed_kn) * KNOT
                value = mean_balance(sim, system, method, foil_thrust=foil, speed=held)
                if value is not None:
                    by.setdefault(f"mean_balance_brake_power{twin}_by_method_kW", {})[method] = value / eta / 1e3
            else:
                value = mean_balance(sim, system, method, _mean(cols, "delivered_power"), foil_thrust=foil)
                if value is not None:
                    by.setdefault(f"mean_balance_ship_speed{twin}_by_method_kn", {})[method] = value / KNOT
                    by.setdefault(f"speed_loss{twin}_by_method_kn", {})[method] = (op.ship_speed - value) / KNOT
    method = surge_method(sim)
    out = {}
    for key, values in by.items():
        out[key] = values
        if method in values and not key.startswith("speed_loss"):  # the surge's method: the run's check
            out[key.replace("_by_method", "")] = values[method]
        if not key.startswith("mean_balance_ship_speed"):
            out[key.replace("_by_method", "_range")] = [min(values.values()), max(values.values())]
    if section.mode == "constant_speed":
        a = by.get("mean_balance_brake_power_by_method_kW", {})
        b = by.get("mean_balance_brake_power_without_foil_by_method_kW", {})
        saving = {m: 1.0 - a[m] / b[m] for m in a if m in b}
        if saving:
            out["mean_balance_brake_power_saving_by_method_fraction"] = saving
            out["mean_balance_brake_power_saving_range"] = [min(saving.values()), max(saving.values())]
            out.update(_fuel_saving_by_method(sim, d["mcr_power_W"], a, b))
    return out


def _fuel_saving_by_method(sim, mcr_power, with_foil_kW, without_kW):
    """The fuel saving at the same speed by every method: 1 - F(P_B)/F(P_B,0) of the mean balance's brake
    powers through the ``fuel:`` section's SFOC curve (the run's own saving, from its records, is
    ``fuel_saving_at_same_speed_fraction``); left out, with the reason, where the curve does not reach a load."""
    from flapfoil.models.fuel import fuel_rate

    curve = sim.scenario.fuel.curve()
    try:
        saving = {m: 1.0 - float(fuel_rate(with_foil_kW[m] * 1e3, mcr_power, curve))
                  / float(fuel_rate(without_kW[m] * 1e3, mcr_power, curve)) for m in with_foil_kW if m in without_kW}
    except ValueError as err:
        return {"propulsion_saving_note": f"no fuel saving by method: {err}"}
    if not saving:
        return {}
    return {"fuel_saving_at_same_speed_by_method_fraction": saving,
            "fuel_saving_at_same_speed_range": [min(saving.values()), max(saving.values())]}
