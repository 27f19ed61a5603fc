"""Fuel and CO2 from an engine's brake power: SFOC over load, fuel types and their IMO CO2 factors.

Fuel rate of an engine at brake power P [W] with maximum continuous rating P_MCR [W]:

    m_dot [kg/h] = SFOC(P / P_MCR) [g/kWh] * P [kW] / 1000

SFOC over load, either
* the user's engine table (load fraction, g/kWh), interpolated by a monotone piecewise-cubic (PCHIP, the
  interpolation FEEMS uses for its BSFC curves, so a table gives the same fuel here and in FEEMS) and refused
  outside the table's loads (FEEMS extrapolates silently; a run outside the engine's measured range is the
  user's to see), or
* the Fourth IMO GHG Study 2020's generic curve (its Eq. for main engines, from the Third Study / Jalkanen et
  al. 2012): SFOC = SFC_base (0.455 L^2 - 0.710 L + 1.280), L = P / P_MCR, with SFC_base by engine type, fuel
  and year of build from the Study's Table 19 (models/data/published/imo4_sfc_base.csv).  The Study applies
  the curve to diesel and gas piston engines; turbines and boilers keep SFC_base at every load.

CO2 = Cf * fuel mass, Cf [t-CO2/t-fuel] of the fuel type from IMO MEPC.364(79) (= MEPC.308(73);
models/data/published/imo_fuel_co2_conversion_factors.csv): tank-to-wake CO2 as the IMO DCS and CII count it
(no methane slip, no N2O, no well-to-tank: FEEMS's FuelEU Maritime method has those).

From a time series of brake power (a run), :func:`fuel_from_power_series` integrates the fuel rate over time
(trapezoid: exact for a constant or piecewise-linear power) and gives the mean rate per hour and per day with a
95 % interval of the long-run mean by batch means (Law & Kelton, *Simulation modeling and analysis*, the
method of non-overlapping batch means): the series, after its ramp, cut into B equal batches, the interval
mean +- t_{0.975, B-1} s_B / sqrt(B) of the batch means.  It is honest only when batches are much longer than
the series' correlation time (the wave groups, the slow drift); the lag-1 autocorrelation of the batch means
is returned with it and the interval is left out (None) when it exceeds 0.5, or when there are fewer than
``min_batches`` batches.  It is the sampling uncertainty of one record of one sea state, not the spread over
seeds, added-resistance methods or the SFOC curve's own uncertainty.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

FUEL_FACTORS_FILE = "imo_fuel_co2_conversion_factors.csv"
SFC_BASE_FILE = "imo4_sfc_base.csv"

#: the Fourth IMO GHG Study's relative SFOC over load, SFOC / SFC_base = a L^2 + b L + c
IMO4_RELATIVE_SFOC = (0.455, -0.710, 1.280)
#: engine types the Study's load curve applies to (the others keep SFC_base at every load)
IMO4_LOAD_DEPENDENT = ("SSD", "MSD", "HSD", "LNG-Otto-MS", "LBSI")
#: the engine's reach: the load diagram gives at most MCR torque up to 105 % of MCR speed (machinery.Engine)
MAX_LOAD = 1.1
SECONDS_PER_HOUR = 3600.0


def _published_rows(name):
    from .validation import published_lines

    return list(csv.DictReader(published_lines(name)))


@dataclass(frozen=True)
class FuelType:
    """A fuel with its lower calorific value [J/kg], carbon mass fraction [-] and CO2 factor Cf [kg/kg]."""

    name: str
    description: str
    lower_calorific_value: float
    carbon_content: float
    cf: float


@lru_cache(maxsize=1)
def fuel_types():
    """{name: FuelType} from the packaged IMO table (MEPC.364(79))."""
    return {r["fuel"]: FuelType(r["fuel"], r["fuel_type"], float(r["lcv_kJ_per_kg"]) * 1e3,
                                float(r["carbon_content"]), float(r["cf_t_co2_per_t_fuel"]))
            for r in _published_rows(FUEL_FACTORS_FILE)}


def fuel_type(name):
    types = fuel_types()
    if name not in types:
        raise ValueError(f"fuel = {name!r}: expected one of {', '.join(types)} (IMO MEPC.364(79))")
    return types[name]


def imo4_sfc_base(engine_type, fuel, year_of_build="after_2001"):
    """SFC_base [g/kWh] of the Fourth IMO GHG Study's Table 19."""
    rows = _published_rows(SFC_BASE_FILE)
    for r in rows:
        if (r["engine_type"], r["fuel"], r["year_of_build"]) == (engine_type, fuel, year_of_build):
            return float(r["sfc_base_g_per_kWh"])
    have = sorted({(r["engine_type"], r["fuel"], r["year_of_build"]) for r in rows})
    raise ValueError(f"engine = ({engine_type!r}, {fuel!r}, {year_of_build!r}): expected an (engine_type, fuel, "
                     f"year_of_build) of the Fourth IMO GHG Study's Table 19, one of "
                     + ", ".join("/".join(h) for h in have))


def _finite_array(name, values, what):
    arr = np.asarray(values, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        bad = arr.ravel()[~np.isfinite(arr.ravel())][:1]
        raise ValueError(f"{name} = {float(bad[0]) if bad.size else '[]'!r}: expected finite {what}")
    return arr


class SfocCurve:
    """Specific fuel oil consumption [g/kWh] over load fraction L = P_B / P_MCR."""

    def __init__(self, loads, sfoc_g_per_kwh, source, load_range=None, relative=None, base=None):
        self.loads = np.asarray(loads, dtype=float)
        self.sfoc = np.asarray(sfoc_g_per_kwh, dtype=float)
        self.source = source
        self.load_range = load_range if load_range is not None else (float(self.loads[0]), float(self.loads[-1]))
        self._relative, self.base = relative, base
        self._interp = None
        if relative is None:
            from scipy.interpolate import PchipInterpolator

            self._interp = PchipInterpolator(self.loads, self.sfoc, extrapolate=False)

    @classmethod
    def from_table(cls, loads, sfoc_g_per_kwh, source="the user's engine table"):
        """The user's table: load fractions (0, 1.1], strictly increasing, and SFOC in (0, 1000) g/kWh."""
        loads = _finite_array("sfoc_table.load", loads, "load fractions")
        sfoc = _finite_array("sfoc_table.sfoc_g_per_kWh", sfoc_g_per_kwh, "specific fuel consumptions [g/kWh]")
        if loads.ndim != 1 or loads.shape != sfoc.shape or loads.size < 2:
            raise ValueError(f"sfoc_table: {loads.size} loads and {sfoc.size} SFOC values: expected two equal "
                             "columns of at least 2 rows")
        for x in loads:
            if not 0.0 < x <= MAX_LOAD:
                raise ValueError(f"sfoc_table.load = {float(x)!r}: expected a load fraction P/MCR in (0, {MAX_LOAD}]")
        if np.any(np.diff(loads) <= 0):
            i = int(np.argmax(np.diff(loads) <= 0))
            raise ValueError(f"sfoc_table.load = {float(loads[i + 1])!r} after {float(loads[i])!r}: expected strictly increasing "
                             "loads")
        for s in sfoc:
            if not 50.0 < s < 1000.0:
                raise ValueError(f"sfoc_table.sfoc_g_per_kWh = {float(s)!r}: expected a specific fuel consumption in "
                                 "(50, 1000) g/kWh")
        return cls(loads, sfoc, source)

    @classmethod
    def imo4(cls, engine_type="SSD", fuel="HFO", year_of_build="after_2001"):
        """The Fourth IMO GHG Study 2020's generic curve for an engine type, fuel and year of build."""
        base = imo4_sfc_base(engine_type, fuel, year_of_build)
        rel = IMO4_RELATIVE_SFOC if engine_type in IMO4_LOAD_DEPENDENT else (0.0, 0.0, 1.0)
        grid = np.linspace(0.0, MAX_LOAD, 23)
        return cls(grid, base * np.polyval(rel, grid), f"Fourth IMO GHG Study 2020, Table 19 and its load curve: "
                   f"{engine_type}, {fuel}, {year_of_build}, SFC_base {base:g} g/kWh", (0.0, MAX_LOAD), rel, base)

    def __call__(self, load):
        """SFOC [g/kWh] at load fraction(s) ``load``; refused outside the curve's loads."""
        load = np.asarray(load, dtype=float)
        lo, hi = self.load_range
        outside = ~((load >= lo - 1e-12) & (load <= hi + 1e-12))
        if np.any(outside):
            bad = load[outside].ravel()[0]
            raise ValueError(f"engine load = {bad:.4g}: expected a load fraction P/MCR within [{lo:g}, {hi:g}], "
                             f"the range of the SFOC curve ({self.source})")
        if self._relative is not None:
            return self.base * np.polyval(self._relative, load)
        return self._interp(np.clip(load, lo, hi))


def fuel_rate(brake_power, mcr_power, curve: SfocCurve):
    """Fuel mass rate [kg/s] at brake power(s) [W] of an engine of MCR ``mcr_power`` [W]."""
    if not (isinstance(mcr_power, (int, float)) and math.isfinite(mcr_power) and mcr_power > 0):
        raise ValueError(f"mcr_power = {mcr_power!r}: expected the engine's maximum continuous rating > 0 W")
    power = _finite_array("brake_power", brake_power, "brake powers [W]")
    if np.any(power < 0):
        raise ValueError(f"brake_power = {float(power[power < 0].ravel()[0])!r} W: expected >= 0 (the engine drives the "
                         "shaft)")
    # g/kWh * kW = g/h; / 1000 / 3600 -> kg/s
    return curve(power / mcr_power) * (power / 1e3) / 1e3 / SECONDS_PER_HOUR


@dataclass(frozen=True)
class FuelAccount:
    """Fuel and CO2 of a power record: totals over the record and mean rates with their 95 % interval."""

    duration_s: float
    fuel_kg: float
    co2_kg: float
    fuel_rate_kg_per_h: float
    co2_t_per_day: float
    fuel_rate_interval_kg_per_h: tuple | None  # (low, high) or None where batch means are not honest
    co2_interval_t_per_day: tuple | None
    batches: int
    batch_lag1_autocorrelation: float | None
    mean_brake_power_W: float
    fuel: str
    sfoc_source: str

    def as_summary(self, suffix=""):
        """The summary keys (the orchestrator's naming rule: ``suffix`` '_without_foil' before the unit)."""
        out = {f"fuel_rate{suffix}_kg_per_h": self.fuel_rate_kg_per_h, f"co2{suffix}_t_per_day": self.co2_t_per_day,
               f"fuel{suffix}_kg": self.fuel_kg, f"co2{suffix}_kg": self.co2_kg}
        if self.fuel_rate_interval_kg_per_h is not None:
            out[f"fuel_rate{suffix}_ci95_kg_per_h"] = list(self.fuel_rate_interval_kg_per_h)
            out[f"co2{suffix}_ci95_t_per_day"] = list(self.co2_interval_t_per_day)
        return out


def batch_means_interval(times, values, batches=10, min_batches=5, max_lag1=0.5):
    """(mean, (low, high) or None, batches used, lag-1 autocorrelation of the batch means or None).

    The time-weighted mean of ``values`` over equal-duration batches; the 95 % interval from Student's t on
    the batch means, left out when fewer than ``min_batches`` batches fit or the batch means are correlated
    (lag-1 autocorrelation above ``max_lag1``: batches too short against the record's correlation time)."""
    from scipy import stats

    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    total = float(np.trapezoid(v, t) / (t[-1] - t[0]))
    if batches < min_batches or t.size < 2 * batches:  # batches = 0: no interval asked
        return total, None, 0, None
    edges = np.linspace(t[0], t[-1], batches + 1)
    means = []
    for a, b in zip(edges[:-1], edges[1:]):
        inside = (t > a) & (t < b)
        tt = np.concatenate([[a], t[inside], [b]])
        vv = np.interp(tt, t, v)
        means.append(np.trapezoid(vv, tt) / (b - a))
    means = np.asarray(means)
    s = means.std(ddof=1)
    if s == 0.0:
        return total, (total, total), batches, 0.0
    d = means - means.mean()
    lag1 = float(np.sum(d[:-1] * d[1:]) / np.sum(d * d))
    if lag1 > max_lag1:
        return total, None, batches, lag1
    half = float(stats.t.ppf(0.975, batches - 1) * s / math.sqrt(batches))
    return total, (float(total - half), float(total + half)), batches, lag1


def interval_over_seeds(values):
    """The 95 % interval [low, high] of the mean of one figure over the sea realisations (Student's t over the
    seeds' values; None for fewer than two)."""
    from scipy import stats

    n = len(values)
    if n < 2:
        return None
    half = float(stats.t.ppf(0.975, n - 1) * np.std(values, ddof=1) / math.sqrt(n))
    return [float(np.mean(values)) - half, float(np.mean(values)) + half]


def fuel_from_power_series(times, brake_power, mcr_power, curve: SfocCurve, fuel="HFO", skip=0.0, batches=10):
    """Fuel and CO2 of a brake-power record [W] at ``times`` [s] (after ``skip`` [s], the ramp)."""
    ft = fuel_type(fuel)
    t = _finite_array("time", times, "times [s]")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"time: {t.size} samples: expected at least 2 strictly increasing times [s]")
    p = _finite_array("brake_power", brake_power, "brake powers [W]")
    if p.shape != t.shape:
        raise ValueError(f"brake_power: {p.size} samples for {t.size} times: expected one per time")
    if not (isinstance(skip, (int, float)) and 0 <= skip < t[-1] - t[0]):
        raise ValueError(f"skip = {skip!r} s: expected 0 <= skip < the record's duration {t[-1] - t[0]:g} s")
    keep = t >= t[0] + skip
    t, p = t[keep], p[keep]
    rate = fuel_rate(p, mcr_power, curve)  # kg/s
    duration = float(t[-1] - t[0])
    fuel_kg = float(np.trapezoid(rate, t))
    mean, interval, used, lag1 = batch_means_interval(t, rate, batches)
    per_h = SECONDS_PER_HOUR
    per_day_t = 86400.0 * ft.cf / 1e3
    return FuelAccount(
        duration_s=duration, fuel_kg=fuel_kg, co2_kg=fuel_kg * ft.cf,
        fuel_rate_kg_per_h=float(mean * per_h), co2_t_per_day=float(mean * per_day_t),
        fuel_rate_interval_kg_per_h=None if interval is None else (interval[0] * per_h, interval[1] * per_h),
        co2_interval_t_per_day=None if interval is None else (interval[0] * per_day_t, interval[1] * per_day_t),
        batches=used, batch_lag1_autocorrelation=lag1, mean_brake_power_W=float(np.trapezoid(p, t) / duration),
        fuel=fuel, sfoc_source=curve.source)


# --- FEEMS (SINTEF, MIT): optional, pip install -e ".[feems]" ---------------------------------------------

_FEEMS_FUELS = {"HFO": "HFO", "LFO": "LFO", "MDO": "DIESEL", "LNG": "NATURAL_GAS", "methanol": "METHANOL",
                "LPG_propane": "LPG_PROPANE", "LPG_butane": "LPG_BUTANE"}


def _feems():
    try:
        import feems  # noqa: F401
        from feems.components_model.component_mechanical import Engine
        from feems.fuel import FuelOrigin, FuelSpecifiedBy, TypeFuel
        from feems.types_for_feems import TypeComponent
    except ImportError as err:
        raise ImportError(f"FEEMS is not installed ({err}); expected `pip install -e \".[feems]\"` "
                          "(Python < 3.13)") from err
    return Engine, FuelOrigin, FuelSpecifiedBy, TypeFuel, TypeComponent


def feems_engine(curve: SfocCurve, mcr_power, fuel="HFO", rated_speed_rpm=100.0, name="main engine"):
    """The same engine as a FEEMS ``Engine`` (its BSFC curve the SFOC curve's points, its fuel the IMO-specified
    one), for a FEEMS machinery system (gensets of a diesel-electric ship, PTO/PTI) built around it."""
    Engine, FuelOrigin, _, TypeFuel, TypeComponent = _feems()
    if fuel not in _FEEMS_FUELS:
        raise ValueError(f"fuel = {fuel!r}: expected one FEEMS carries: {', '.join(_FEEMS_FUELS)}")
    lo, hi = curve.load_range
    loads = curve.loads[(curve.loads >= lo) & (curve.loads <= hi)]
    return Engine(type_=TypeComponent.MAIN_ENGINE, name=name, rated_power=mcr_power / 1e3,
                  rated_speed=rated_speed_rpm, bsfc_curve=np.column_stack([loads, curve(loads)]),
                  fuel_type=getattr(TypeFuel, _FEEMS_FUELS[fuel]), fuel_origin=FuelOrigin.FOSSIL)


def feems_fuel_and_co2_rate(engine, brake_power):
    """(fuel [kg/s], CO2 [kg/s]) of a FEEMS engine at brake power(s) [W], by FEEMS (IMO factors).  One call per
    sample: FEEMS 0.18's ``FuelConsumption`` totals of an array input give mass fractions, not masses."""
    _, _, FuelSpecifiedBy, _, _ = _feems()
    fuel, co2 = [], []
    for p in np.atleast_1d(np.asarray(brake_power, dtype=float)):
        fc = engine.get_engine_run_point_from_power_out_kw(float(p) / 1e3,
                                                           fuel_specified_by=FuelSpecifiedBy.IMO).fuel_flow_rate_kg_per_s
        fuel.append(float(fc.total_fuel_consumption))
        co2.append(float(fc.get_total_co2_emissions().tank_to_wake_kg_or_gco2eq_per_gfuel))
    return np.asarray(fuel), np.asarray(co2)


def main(argv=None):
    """python -m flapfoil.models.fuel [--speed-kn 10.6] [--engine HSD --fuel MDO --year after_2001] [--waves]:
    the paper's ship's calm-water fuel and CO2 with its engine sized by operating_point.paper_ship_propulsion."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--speed-kn", type=float, default=10.6)
    ap.add_argument("--engine", default="HSD")
    ap.add_argument("--fuel", default="MDO")
    ap.add_argument("--year", default="after_2001")
    ap.add_argument("--waves", action="store_true", help="also the paper's ship at a constant-speed setting in head "
                    "seas with and without a foil thrust (propulsion_reference's illustrative sea and R_aw curve)")
    a = ap.parse_args(argv)
    curve = SfocCurve.imo4(a.engine, a.fuel, a.year)
    design, acc = paper_ship_calm_water(a.speed_kn, curve, a.fuel)
    pb, mcr = design["brake_power_W"], design["mcr_power_W"]
    print(f"paper's ship, calm water, {a.speed_kn:g} kn: brake power {pb / 1e3:.1f} kW, MCR {mcr / 1e3:.1f} kW, "
          f"load {pb / mcr:.3f}, SFOC {float(curve(pb / mcr)):.1f} g/kWh ({curve.source})")
    print(f"  fuel {acc.fuel_rate_kg_per_h:.1f} kg/h, CO2 {acc.co2_t_per_day:.2f} t/day (Cf {fuel_type(a.fuel).cf})")
    if a.waves:
        for share, acc, u in paper_ship_fuel_in_waves(curve, a.fuel):
            ci = acc.fuel_rate_interval_kg_per_h
            interval = f"95 % {ci[0]:.2f} to {ci[1]:.2f}" if ci else "no honest interval"
            print(f"  head seas Hs 3 m Tp 7 s, design-speed setting, foil thrust {share:.0%} of R_calm: mean speed "
                  f"{u:.3f} kn, brake power {acc.mean_brake_power_W / 1e3:.1f} kW, fuel {acc.fuel_rate_kg_per_h:.2f} "
                  f"kg/h ({interval}), CO2 {acc.co2_t_per_day:.3f} t/day, batch lag-1 "
                  f"{acc.batch_lag1_autocorrelation:+.2f}")


def paper_ship_calm_water(speed_kn, curve, fuel="MDO"):
    """(design, FuelAccount) of the paper's ship in calm water at ``speed_kn`` with the propeller and engine of
    operating_point.paper_ship_propulsion."""
    from .operating_point import paper_ship_propulsion

    _, design = paper_ship_propulsion(speed_kn)
    pb = design["brake_power_W"]
    acc = fuel_from_power_series(np.array([0.0, 3600.0]), np.full(2, pb), design["mcr_power_W"], curve, fuel=fuel,
                                 batches=0)
    return design, acc


def paper_ship_fuel_in_waves(curve, fuel="MDO", duration=3600.0, dt=0.2, skip=600.0, foil_shares=(0.10, 0.0)):
    """The fuel accounting on a propulsion record: the paper's ship held at its design speed by the ship-speed
    controller in propulsion_reference's illustrative head sea (Hs 3 m, Tp 7 s, its R_aw(w) curve), with a
    foil thrust of each share of the calm-water resistance: rows (share, FuelAccount, mean speed [kn])."""
    from .constants import KNOT
    from .machinery import SetpointController
    from .operating_point import paper_ship_propulsion
    from .propulsion_reference import PropulsionSystem
    from .waves import SeaState

    particulars, design = paper_ship_propulsion()
    op = design["operating_point"]
    # the sea and R_aw(w)/zeta^2 curve of propulsion_reference.paper_ship_in_waves (docs/propulsion.md)
    comps = SeaState.from_parameters(hs=3.0, tp=7.0, n_components=80, seed=3).components()
    r_aw = 4.0e3 * np.exp(-((comps.encounter_frequency(op.ship_speed) - 1.3) / 0.4) ** 2)
    rows = []
    for share in foil_shares:
        system = PropulsionSystem.from_design(particulars, design)
        outer = SetpointController("ship_speed", op.ship_speed, op.shaft_speed, 40.0, 8.0,
                                   system.machinery.max_shaft_speed())
        rec = system.run(duration, dt, outer, comps, r_aw, share * op.resistance)
        acc = fuel_from_power_series(rec[:, 0], rec[:, 3], design["mcr_power_W"], curve, fuel, skip=skip)
        rows.append((share, acc, float(np.mean(rec[rec[:, 0] >= skip, 2])) / KNOT))
    return rows


if __name__ == "__main__":
    main()
