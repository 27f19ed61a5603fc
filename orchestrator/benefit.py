"""The benefit map of a sweep over sea states and speeds: power saving contours, annual mean saving.

A sweep whose axes include ``sea.hs`` and ``sea.tp`` (and optionally ``ship.speed_kn``) and whose cases
carry ``effective_power_saving_fraction`` gets ``benefit.png`` (contours over Hs x Tp, one panel per speed)
and ``benefit.json``: for each speed, the annual mean saving over the North Atlantic sea states of
Bales (1983), each taken at its mean Hs and most probable Tp (the sweep's grid must contain those
points) and weighted by its occurrence, both as the occurrence-weighted mean of the saving fraction and as
the saved share of the year's propulsion energy at that speed (sum p_s dP_s / sum p_s P_s).
"""

from __future__ import annotations

import json

import numpy as np

BALES_FILE = "sea_state_bales1983.csv"


def bales_sea_states(basin="NorthAtlantic", data_dir=None):
    """Rows (sea state, Hs_mean, Tp most probable, probability [-]) of Bales' table that have them: the data
    layer's reader (:func:`flapfoil.models.voyage.scatter_sea_states`)."""
    from flapfoil.models.voyage import scatter_sea_states

    return scatter_sea_states(basin, data_dir)


def applies(ds):
    return "sea__hs" in ds.dims and "sea__tp" in ds.dims and "effective_power_saving_fraction" in ds


def annual_mean_saving(ds, states):
    """Per speed: occurrence-weighted mean saving fraction and saved share of the year's propulsion energy."""
    speeds = ds["ship__speed_kn"].values if "ship__speed_kn" in ds.dims else [None]
    out = []
    for kn in speeds:
        sub = ds if kn is None else ds.sel(ship__speed_kn=kn)
        num = den = energy_saved = energy = 0.0
        low = high = 0.0  # the same mean of each case's lowest and highest saving over the R_aw methods
        banded = "effective_power_saving_min_over_methods" in sub and "effective_power_saving_max_over_methods" in sub
        used = []
        for s in states:
            try:
                cell = sub.sel(sea__hs=s["hs"], sea__tp=s["tp"])
            except KeyError:
                continue
            f = float(cell["effective_power_saving_fraction"])
            r = float(cell["calm_water_resistance_N"]) + float(cell["added_resistance_without_foil_N"])
            if not np.isfinite(f):
                continue
            num += s["probability"] * f
            den += s["probability"]
            if banded:
                lo, hi = (float(cell[f"effective_power_saving_{m}_over_methods"]) for m in ("min", "max"))
                banded = np.isfinite(lo) and np.isfinite(hi)
                low, high = low + s["probability"] * lo, high + s["probability"] * hi
            energy_saved += s["probability"] * f * r
            energy += s["probability"] * r
            used.append(s["sea_state"])
        out.append({"speed_kn": None if kn is None else float(kn),
                    "occurrence_weighted_mean_saving": num / den if den else None,
                    "occurrence_weighted_mean_saving_over_methods": [low / den, high / den] if den and banded
                    else None,
                    "saved_share_of_propulsion_energy": energy_saved / energy if energy else None,
                    "occurrence_covered": den, "sea_states": used})
    return out


def write_benefit(out, ds, sweep):
    """benefit.png and benefit.json in the sweep's folder (when the sweep is a benefit map)."""
    from .plots import plot_benefit_map
    from flapfoil.files import atomic_write

    try:
        states = bales_sea_states()
    except (FileNotFoundError, ValueError) as err:  # the cases are saved: a sweep run again resumes from them
        raise type(err)(f"benefit map of sweep {sweep.name!r}: the annual mean needs Bales' sea states: {err}") from err
    annual = annual_mean_saving(ds, states)
    atomic_write(out / "benefit.json", lambda p: p.write_text(json.dumps(
        {"annual_mean": annual, "sea_states": states, "source": "Bales (1983), North Atlantic",
         "saving_range": [float(np.nanmin(ds["effective_power_saving_fraction"])),
                          float(np.nanmax(ds["effective_power_saving_fraction"]))]}, indent=2) + "\n"))
    atomic_write(out / "benefit.png", lambda p: plot_benefit_map(ds, states, annual, p, title=f"sweep {sweep.name}"))
    return annual


# --- the year: the benefit map in fuel -------------------------------------------------------------------------
#
# A sweep file with a ``year:`` section instead of ``axes:`` (docs/voyage.md, "The year"): Bales' sea states x
# headings x speed or power settings, each cell a short co-simulation of the base scenario (with the run
# without the foils on the same waves) per seed through the sweep's machinery; the cells' fuel rates weighted
# by their occurrence over the hours at sea of a year.

from typing import Literal, Optional  # noqa: E402

from pydantic import Field, ValidationError, model_validator  # noqa: E402

from .sections import ScenarioError, Section  # noqa: E402

#: the hours at sea per year the annual figures take unless ``year.hours_at_sea_per_year`` says otherwise
#: (about 250 days: a user setting, the ship's own operating profile is the user's to give)
HOURS_AT_SEA_PER_YEAR = 6000.0
#: the per-cell figures of the map (mean over the seeds), with their units
CELL_KEYS = {"fuel_rate_kg_per_h": "kg/h", "fuel_rate_without_foil_kg_per_h": "kg/h", "mean_ship_speed_kn": "kn",
             "mean_ship_speed_without_foil_kn": "kn", "mean_brake_power_kW": "kW",
             "mean_brake_power_without_foil_kW": "kW"}


class YearSection(Section):
    """The annual fuel map's grid and year (a sweep file's ``year:``)."""

    basin: Literal["NorthAtlantic", "NorthPacific"] = Field(default="NorthAtlantic",
                                                            description="Bales' (1983) scatter of the sea states")
    sea_states: Optional[list[str]] = Field(default=None, description="the sea states the map runs (Bales' names, "
                                            "e.g. '4'); default every one with an occurrence")
    headings_deg: list[float] = Field(default=[180.0], min_length=1, description="the wave headings [deg], 180 "
                                      "head seas")
    heading_weights: Optional[list[float]] = Field(default=None, description="the share of the time at each "
                                                   "heading (default equal), normalised")
    speed_kn: Optional[list[float]] = Field(default=None, description="constant speed: the speeds held [kn]")
    power_kW: Optional[list[float]] = Field(default=None, description="constant power: the brake powers [kW]")
    seeds: list[int] = Field(default=[1], min_length=1, description="sea realisations of each cell")
    hours_at_sea_per_year: float = Field(default=HOURS_AT_SEA_PER_YEAR, gt=0, le=8784,
                                         description="hours at sea per year [h]")

    @model_validator(mode="after")
    def _consistent(self):
        if self.speed_kn is not None and self.power_kW is not None:
            raise ValueError("expected speed_kn (constant speed) or power_kW (constant power), not both")
        for name in ("speed_kn", "power_kW"):
            values = getattr(self, name)
            if values is not None and (not values or min(values) <= 0):
                raise ValueError(f"{name} = {values}: expected a list of values > 0")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds = {self.seeds}: expected distinct seeds")
        if len(set(self.headings_deg)) != len(self.headings_deg):
            raise ValueError(f"headings_deg = {self.headings_deg}: expected distinct headings")
        w = self.heading_weights
        if w is not None and (len(w) != len(self.headings_deg) or min(w) < 0 or sum(w) <= 0):
            raise ValueError(f"heading_weights = {w}: expected {len(self.headings_deg)} weights >= 0, not all 0 (one "
                             "per heading)")
        return self


class YearMap:
    """The cells of the annual fuel map: (setting, heading, sea state), their occurrence, which run and why not."""

    def __init__(self, data, base, source):
        from flapfoil.models.voyage import scatter_sea_states

        from .kinds.propulsion import SETTING_KEYS

        try:
            self.section = YearSection(**(data or {})) if isinstance(data, dict) or data is None else None
        except ValidationError as err:
            e = err.errors()[0]
            key = ".".join(["year", *(str(p) for p in e["loc"])])
            given = f" = {e['input']!r}" if e["loc"] and not isinstance(e["input"], dict) else ""
            raise ScenarioError(f"{source}: key '{key}'{given}: {e['msg'].removeprefix('Value error, ')}") from None
        if self.section is None:
            raise ScenarioError(f"{source}: key 'year' = {data!r}: expected a mapping (basin, headings_deg, speed_kn "
                                "or power_kW, seeds, hours_at_sea_per_year, ...)")
        y = self.section
        self.mode = base.propulsion.mode
        if self.mode not in ("constant_speed", "constant_power"):
            raise ScenarioError(f"{source}: key 'base': propulsion.mode = {self.mode!r}; expected constant_speed or "
                                "constant_power (the annual fuel map counts the engine's fuel)")
        kind = "speed_kn" if y.speed_kn is not None else "power_kW" if y.power_kW is not None else None
        if kind is not None and SETTING_KEYS[kind][0] != self.mode:
            raise ScenarioError(f"{source}: key 'year.{kind}' = {getattr(y, kind)}: expected "
                                f"{'power_kW' if kind == 'speed_kn' else 'speed_kn'}: the base scenario's "
                                f"propulsion.mode is {self.mode}")
        self.settings = [(kind, float(v)) for v in getattr(y, kind)] if kind else [()]
        self.setting_keys = SETTING_KEYS
        states = scatter_sea_states(y.basin)
        names = [s["sea_state"] for s in states]
        unknown = [n for n in (y.sea_states or []) if n not in names]
        if unknown:
            raise ScenarioError(f"{source}: key 'year.sea_states' = {unknown[0]!r}: expected one of {names} (Bales "
                                f"1983, {y.basin}, the states with an occurrence)")
        self.states = states
        weights = np.asarray(y.heading_weights or [1.0] * len(y.headings_deg), float)
        weights = weights / weights.sum()
        from .kinds.propulsion import off_surge_heading

        self.cells = []
        for setting in self.settings:
            for heading, w in zip(y.headings_deg, weights):
                off = off_surge_heading(heading, base.sea.spreading_s)
                for s in states:
                    reason = None
                    if y.sea_states is not None and s["sea_state"] not in y.sea_states:
                        reason = "not run: not in year.sea_states"
                    elif off:
                        reason = (f"outside the added-resistance methods' heading range: {off} (the surge would run "
                                  "without R_waves)")
                    self.cells.append({"setting": setting, "heading_deg": float(heading), "sea_state": s["sea_state"],
                                       "hs_m": s["hs"], "tp_s": s["tp"], "occurrence_fraction": s["probability"] * w,
                                       "reason": reason})

    def values(self, cell, seed):
        """The base scenario's keys a cell's run sets."""
        values = {"sea.hs": cell["hs_m"], "sea.tp": cell["tp_s"], "sea.heading_deg": cell["heading_deg"]}
        if cell["setting"]:
            kind, value = cell["setting"]
            for k in self.setting_keys[kind][1]:
                values[k] = value
        values["sea.seed"] = seed
        return values

    def axes(self):
        """The sweep's zip axes: one entry per run (cell to run x seed)."""
        runs = [self.values(c, seed) for c in self.cells if c["reason"] is None for seed in self.section.seeds]
        if not runs:
            raise ScenarioError("key 'year': no cell to run (every cell is outside the heading range or not in "
                                "year.sea_states)")
        return {k: [r[k] for r in runs] for k in runs[0]}


def _cell_outcome(year, cell, summaries, held_kn):
    """(figures per seed, None) of a cell's runs, or (None, why it is left out)."""
    from .fuel_summary import SPEED_HELD

    bad = [s for s in summaries if s.get("status") != "ok"]
    if bad:
        return None, f"a run {bad[0].get('status', 'failed')}: {bad[0].get('reason', '')}".rstrip(": ")
    for s in summaries:
        missing = [k for k in CELL_KEYS if not isinstance(s.get(k), (int, float))]
        if missing:
            return None, f"no {missing[0]} in the run's summary ({s.get('fuel_note') or s.get('propulsion_note', '')})"
    if year.mode == "constant_speed":
        for s in summaries:
            made = [s["mean_ship_speed_kn"], s["mean_ship_speed_without_foil_kn"]]
            if any(abs(v / held_kn - 1.0) > SPEED_HELD for v in made):
                return None, (f"the engine cannot hold {held_kn:g} kn within {100 * SPEED_HELD:g} %: "
                              f"{made[0]:.4g} / {made[1]:.4g} kn made good with / without the foil (seed "
                              f"{s['values']['sea.seed']})")
    else:
        for s in summaries:
            if not isinstance(s.get("speed_gain_at_same_power_kn"), (int, float)):
                return None, s.get("propulsion_saving_note") or "no speed at the same power"
    return summaries, None


def annual_fuel(year, summaries, mcr_power, curve, cf, held_kn=None):
    """The annual fuel map's content from the runs' summaries (each with its ``values``): per cell its figures
    (mean over the seeds) or why it is left out; per setting the occurrence-weighted year with and without the
    foils, the saving with its interval over the seeds and its range over the added-resistance methods."""
    from flapfoil.models.fuel import fuel_rate

    from flapfoil.models.fuel import interval_over_seeds

    hours = year.section.hours_at_sea_per_year
    seeds = year.section.seeds
    by_values = {json.dumps(s["values"], sort_keys=True): s for s in summaries}
    cells, annual = [], []
    table = sum(s["probability"] for s in year.states)
    for setting in year.settings:
        held = setting[1] if setting and setting[0] == "speed_kn" else held_kn
        rows = []
        for cell in (c for c in year.cells if c["setting"] == setting):
            row = {k: v for k, v in cell.items() if k != "setting"}
            row["setting"] = list(setting) or None
            runs = None
            if cell["reason"] is None:
                found = [by_values.get(json.dumps(year.values(cell, seed), sort_keys=True)) for seed in seeds]
                if any(f is None for f in found):
                    raise ValueError(f"cell (sea state {cell['sea_state']}, heading {cell['heading_deg']:g} deg): a "
                                     "seed's run is missing from the sweep's summaries")
                runs, row["reason"] = _cell_outcome(year, cell, found, held)
                row["case_ids"] = [f.get("case_id") for f in found]
            if runs is not None:
                row.update({k: float(np.mean([r[k] for r in runs])) for k in CELL_KEYS})
                row["fuel_rate_by_seed_kg_per_h"] = [r["fuel_rate_kg_per_h"] for r in runs]
                row["fuel_rate_without_foil_by_seed_kg_per_h"] = [r["fuel_rate_without_foil_kg_per_h"] for r in runs]
                row["fuel_saving_fraction"] = 1.0 - row["fuel_rate_kg_per_h"] / row["fuel_rate_without_foil_kg_per_h"]
                row["_runs"] = runs
            rows.append(row)
        kept = [r for r in rows if r["reason"] is None]
        left = [r for r in rows if r["reason"] is not None]
        a = {"setting": list(setting) or None, "hours_at_sea_per_year": hours}
        if kept:
            p = np.array([r["occurrence_fraction"] for r in kept])

            def year_sum(values):
                return float(np.sum(p * np.asarray(values, float)) * hours)

            fuel = year_sum([r["fuel_rate_kg_per_h"] for r in kept]) / 1e3
            fuel0 = year_sum([r["fuel_rate_without_foil_kg_per_h"] for r in kept]) / 1e3
            dist = year_sum([r["mean_ship_speed_kn"] for r in kept])
            dist0 = year_sum([r["mean_ship_speed_without_foil_kn"] for r in kept])
            a.update({"fuel_t_per_year": fuel, "fuel_without_foil_t_per_year": fuel0,
                      "co2_t_per_year": cf * fuel, "co2_without_foil_t_per_year": cf * fuel0,
                      "distance_nm_per_year": dist, "distance_without_foil_nm_per_year": dist0,
                      "fuel_saving_fraction": 1.0 - fuel / fuel0,
                      "fuel_per_distance_saving_fraction": 1.0 - (fuel / dist) / (fuel0 / dist0),
                      "hours_covered_per_year": float(p.sum() * hours),
                      "occurrence_covered_fraction": float(p.sum())})
            by_seed = []
            for i in range(len(seeds)):
                f = year_sum([r["_runs"][i]["fuel_rate_kg_per_h"] for r in kept])
                f0 = year_sum([r["_runs"][i]["fuel_rate_without_foil_kg_per_h"] for r in kept])
                by_seed.append(1.0 - f / f0)
            a["fuel_saving_fraction_by_seed"] = by_seed
            ci = interval_over_seeds(by_seed)
            if ci is not None:
                a["fuel_saving_fraction_ci95_over_seeds"] = ci
            a.update(_over_methods(year, kept, year_sum, mcr_power, curve, fuel_rate, fuel, fuel0))
        a["left_out"] = [{k: r[k] for k in ("sea_state", "hs_m", "tp_s", "heading_deg", "occurrence_fraction",
                                            "reason")} for r in left]
        a["left_out_occurrence_fraction"] = float(sum(r["occurrence_fraction"] for r in left))
        a["table_occurrence_fraction"] = float(table)
        annual.append(a)
        for r in rows:
            r.pop("_runs", None)
        cells += rows
    return {"annual": annual, "cells": cells}


def _over_methods(year, kept, year_sum, mcr_power, curve, fuel_rate, fuel, fuel0):
    """The annual saving by each added-resistance method from the cells' mean balances by method (the
    frequency-domain balance at each run's mean foil thrust: no run per method)."""
    if year.mode == "constant_speed":
        keys = ("mean_balance_brake_power_by_method_kW", "mean_balance_brake_power_without_foil_by_method_kW")
    else:
        keys = ("mean_balance_ship_speed_by_method_kn", "mean_balance_ship_speed_without_foil_by_method_kn")
    methods = None
    for r in kept:
        for s in r["_runs"]:
            have = set((s.get(keys[0]) or {})) & set((s.get(keys[1]) or {}))
            methods = have if methods is None else methods & have
    if not methods:
        return {}
    by = {}
    for m in sorted(methods):
        if year.mode == "constant_speed":  # each run's balance power through the SFOC, mean over the seeds
            rate = [np.mean([float(fuel_rate(s[keys[0]][m] * 1e3, mcr_power, curve)) * 3600 for s in r["_runs"]])
                    for r in kept]
            rate0 = [np.mean([float(fuel_rate(s[keys[1]][m] * 1e3, mcr_power, curve)) * 3600 for s in r["_runs"]])
                     for r in kept]
            by[m] = 1.0 - year_sum(rate) / year_sum(rate0)
        else:  # the runs' fuel over the distance at the balance's speed by the method
            dist = year_sum([np.mean([s[keys[0]][m] for s in r["_runs"]]) for r in kept])
            dist0 = year_sum([np.mean([s[keys[1]][m] for s in r["_runs"]]) for r in kept])
            by[m] = 1.0 - (fuel / dist) / (fuel0 / dist0)
    name = "fuel_saving" if year.mode == "constant_speed" else "fuel_per_distance_saving"
    return {f"{name}_by_method_fraction": by, f"{name}_range_over_methods": [min(by.values()), max(by.values())]}


def write_fuel_map(out, summaries, sweep):
    """fuel_map.json, fuel_map.nc and fuel_map.png in the sweep's folder; nothing while a run is interrupted
    (the map resumes with the same command).  Returns the map, or None."""
    from flapfoil.files import atomic_write
    from flapfoil.models.fuel import fuel_type

    from .fuel_summary import held_setting
    from flapfoil.models.constants import KNOT
    from .kinds.propulsion import propulsion_design
    from .master import CoSimulation
    from .scenario import check_against_hull, load_scenario

    if any(s.get("status") == "interrupted" for s in summaries):
        return None
    year = sweep.year
    scenario = load_scenario(sweep.base, sweep._sets({}))
    mcr = propulsion_design(CoSimulation(scenario, check_against_hull(scenario, "year")))[1]["mcr_power_W"]
    fuel = scenario.fuel.fuel
    cf = fuel_type(fuel).cf
    held = held_setting(scenario.propulsion) / KNOT if year.mode == "constant_speed" else None
    result = annual_fuel(year, summaries, mcr, scenario.fuel.curve(), cf, held)
    y = year.section
    record = scenario.simulation.duration - scenario.sea.ramp
    result = {"map": sweep.name, "base_scenario": str(sweep.base), "mode": year.mode, "fuel": fuel,
              "cf_t_co2_per_t_fuel": cf, "sfoc_source": scenario.fuel.curve().source,
              "mcr_kW": mcr / 1e3, "basin": y.basin, "source": f"Bales (1983), {y.basin}",
              "hours_at_sea_per_year": y.hours_at_sea_per_year, "seeds": list(y.seeds),
              "headings_deg": list(y.headings_deg), "record_s": record,
              "notes": [
                  "each cell is one sea state of Bales' table (its mean Hs, most probable Tp) at one heading and "
                  f"setting, a co-simulation of {record:g} s after the {scenario.sea.ramp:g} s ramp per seed with the "
                  "run without the foils on the same waves; its hours per year are the hours at sea times its "
                  "occurrence (the state's probability times the heading's share)",
                  "a cell left out is not filled: its occurrence is reported (left_out, left_out_occurrence_fraction) "
                  "and the annual figures are of the covered hours (hours_covered_per_year)",
                  "the range over the added-resistance methods is each run's frequency-domain mean balance by every "
                  "method at its mean foil thrust (mean_balance_*_by_method keys), not a run per method",
                  f"fuel and CO2 tank-to-wake: {scenario.fuel.curve().source}, {fuel} C_f {cf}"],
              **result}
    atomic_write(out / "fuel_map.json", lambda p: p.write_text(json.dumps(result, indent=2) + "\n"))
    atomic_write(out / "fuel_map.nc", lambda p: fuel_map_dataset(result).to_netcdf(p))
    atomic_write(out / "fuel_map.png", lambda p: plot_fuel_map(result, p))
    return result


def fuel_map_dataset(result):
    """The cells on (setting, heading_deg, sea_state), each variable with its units; the left-out cells NaN
    with their reason; the annual figures as attributes (JSON)."""
    import xarray as xr

    settings = sorted({json.dumps(c["setting"]) for c in result["cells"]})
    headings = sorted({c["heading_deg"] for c in result["cells"]})
    states = list(dict.fromkeys(c["sea_state"] for c in result["cells"]))
    shape = (len(settings), len(headings), len(states))
    units = {**CELL_KEYS, "fuel_saving_fraction": "1", "occurrence_fraction": "1", "hs_m": "m", "tp_s": "s"}
    arrays = {k: np.full(shape, np.nan) for k in units}
    reason = np.full(shape, "", dtype=object)
    for c in result["cells"]:
        pos = (settings.index(json.dumps(c["setting"])), headings.index(c["heading_deg"]), states.index(c["sea_state"]))
        for k in units:
            if isinstance(c.get(k), (int, float)):
                arrays[k][pos] = c[k]
        reason[pos] = c["reason"] or ""
    dims = ("setting", "heading_deg", "sea_state")
    ds = xr.Dataset({k: (dims, v, {"units": units[k]}) for k, v in arrays.items()},
                    coords={"setting": settings, "heading_deg": ("heading_deg", headings, {"units": "deg"}),
                            "sea_state": states})
    ds["left_out_reason"] = (dims, reason.astype(str))
    ds.attrs.update(map=result["map"], mode=result["mode"], fuel=result["fuel"], source=result["source"],
                    hours_at_sea_per_year=result["hours_at_sea_per_year"], annual=json.dumps(result["annual"]),
                    note="annual: per setting, t/year and fractions (keys carry their units); " + result["notes"][0])
    return ds


def plot_fuel_map(result, path):
    """Per setting: each cell's fuel rate with and without the foil (left-out cells marked), and the saving."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(result["annual"]), 2, figsize=(11, 4 * len(result["annual"])), squeeze=False)
    for (ax, ax2), a in zip(axes, result["annual"]):
        cells = [c for c in result["cells"] if c["setting"] == a["setting"]]
        labels = [f"SS{c['sea_state']}\n{c['heading_deg']:g}°" for c in cells]
        x = np.arange(len(cells))
        rate = [c.get("fuel_rate_kg_per_h", np.nan) for c in cells]
        rate0 = [c.get("fuel_rate_without_foil_kg_per_h", np.nan) for c in cells]
        ax.bar(x - 0.2, rate0, 0.4, label="without the foil")
        ax.bar(x + 0.2, rate, 0.4, label="with the foil")
        top = np.nanmax(rate0 + [1.0])
        for i, c in enumerate(cells):
            if c["reason"] is not None:
                ax.text(i, 0.02 * top, "left out", rotation=90, ha="center", va="bottom", fontsize=8, color="C3")
        setting = "" if not a["setting"] else f", {a['setting'][0]} {a['setting'][1]:g}"
        ax.set(xticks=x, xticklabels=labels, ylabel="fuel rate [kg/h]",
               title=f"{result['map']}: fuel per cell ({result['fuel']}{setting})")
        ax.legend(fontsize=8)
        ax2.bar(x, [100 * c.get("fuel_saving_fraction", np.nan) for c in cells], 0.5, color="C2")
        if "fuel_saving_fraction" in a:
            ax2.axhline(100 * a["fuel_saving_fraction"], color="k", ls="--",
                        label=f"year {100 * a['fuel_saving_fraction']:.1f} % ({100 * a['occurrence_covered_fraction']:.0f}"
                              " % of the hours covered)")
            ax2.legend(fontsize=8)
        ax2.set(xticks=x, xticklabels=labels, ylabel="fuel saving [%]", title="saving per cell")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)


def fuel_map_lines(result, out):
    """What ``flapfoil sweep`` prints of an annual fuel map."""
    lines = [f"annual fuel map {result['map']}: {result['mode']}, {result['fuel']}, "
             f"{result['hours_at_sea_per_year']:g} h at sea per year, {result['source']}"]
    for a in result["annual"]:
        head = f"  setting {a['setting'][0]} {a['setting'][1]:g}" if a["setting"] else "  the base's setting"
        if "fuel_t_per_year" not in a:
            lines.append(f"{head}: every cell left out")
        else:
            ci = a.get("fuel_saving_fraction_ci95_over_seeds")
            rng = a.get("fuel_saving_range_over_methods") or a.get("fuel_per_distance_saving_range_over_methods")
            lines.append(f"{head}: fuel {a['fuel_t_per_year']:.4g} t/year with the foil, "
                         f"{a['fuel_without_foil_t_per_year']:.4g} without; CO2 {a['co2_t_per_year']:.4g} / "
                         f"{a['co2_without_foil_t_per_year']:.4g} t/year; saving {100 * a['fuel_saving_fraction']:.2f} %"
                         + (" (95 % over seeds {:.2f} to {:.2f} %)".format(*(100 * v for v in ci)) if ci else "")
                         + (" (over the methods {:.2f} to {:.2f} %)".format(*(100 * v for v in rng)) if rng else ""))
        lines.append(f"    left out: {100 * a['left_out_occurrence_fraction']:.1f} % of the year's occurrence "
                     f"({len(a['left_out'])} cells)")
    lines.append(f"wrote fuel_map.json, fuel_map.nc and fuel_map.png in {out}/")
    return lines
