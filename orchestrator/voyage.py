"""A voyage: a route's legs run as cases of a base scenario on Dask, fuel, CO2 and time with and without the
foils per leg and in total (``flapfoil voyage VOYAGE.yaml``; docs/voyage.md, "The voyage command").

A voyage file::

    name: example_voyage
    scenario: paper_ss5_constant_speed.yaml   # the base: ship, foils, propulsion mode and setting, fuel
    route: example_voyage_route.csv           # a route CSV (models/voyage.read_route_csv), or
    # hindcast: era5.nc                       # an ERA5-style NetCDF (swh, pp1d or mwp, mwd) ...
    # track: track.csv                        # ... sampled along the ship's track (time, latitude, longitude)
    record_s: 600                             # simulated record of each case after the ramp [s]
    seeds: [1, 2]                             # sea realisations of each case
    resolution: {hs_m: 0.1, tp_s: 0.1, heading_deg: 1}
    set: {simulation.step: 0.05}              # overrides for every case
    output: results/voyages/example_voyage

The legs are grouped into cases (models/voyage.group_legs: the same rounded sea state and setting); each case and
seed runs once through the sweep's machinery (orchestrator/sweep.run_cases: resumable, cached by the case's
digest, no shared disk), with the run without the foils on the same waves.  A leg of hours is represented by
its case's shorter record, taken as statistically steady: the leg's fuel is the record's mean rate over the leg's
time, its time the leg's distance at the record's mean speed (or its duration when it has no distance).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import numpy as np
from pydantic import Field, ValidationError, model_validator

from flapfoil.files import atomic_write
from flapfoil.models.fuel import interval_over_seeds

from .kinds.propulsion import SETTING_KEYS
from .sections import ScenarioError, Section

#: the leg's column behind each key a case sets (for the one-line error naming it)
COLUMN_OF = {"sea.hs": "swh", "sea.tp": "pp1d", "sea.heading_deg": "mwd/course_deg",
             "propulsion.ship_speed_kn": "speed_kn", "ship.speed_kn": "speed_kn",
             "propulsion.brake_power_kW": "power_kW"}
#: the summary keys each leg takes from its case's runs (mean over the seeds)
CASE_KEYS = ("fuel_rate_kg_per_h", "fuel_rate_without_foil_kg_per_h", "mean_ship_speed_kn",
             "mean_ship_speed_without_foil_kn", "mean_brake_power_kW", "mean_brake_power_without_foil_kW",
             "co2_t_per_day", "co2_without_foil_t_per_day")
TOTAL_KEYS = ("fuel_t", "fuel_without_foil_t", "co2_t", "co2_without_foil_t", "duration_h", "duration_without_foil_h")


def settle_time(scenario):
    """propulsion.settle_s of ``scenario``, or the default it stands for (kinds/propulsion.statistics_start)."""
    from .kinds.propulsion import statistics_start
    from .master import CoSimulation
    from .scenario import check_against_hull

    return statistics_start(CoSimulation(scenario, check_against_hull(scenario))) - scenario.sea.ramp


class VoyageError(ScenarioError):
    pass


class Resolution(Section):
    hs_m: float = Field(default=0.1, gt=0, description="legs whose Hs round to the same multiple are one case [m]")
    tp_s: float = Field(default=0.1, gt=0, description="the same for Tp [s]")
    heading_deg: float = Field(default=1.0, gt=0, description="the same for the wave heading [deg]")


class VoyageFile(Section):
    """The voyage file's keys (relative paths are the voyage file's folder's)."""

    name: Optional[str] = None
    description: str = ""
    scenario: str = Field(description="the base scenario: ship, foils, propulsion mode and setting, fuel")
    route: Optional[str] = Field(default=None, description="a route CSV, one row a leg")
    hindcast: Optional[str] = Field(default=None, description="an ERA5-style NetCDF (swh, pp1d/mwp/mp1/mp2, mwd)")
    track: Optional[str] = Field(default=None, description="with hindcast: the ship's track CSV (time, latitude, "
                                 "longitude, optional course_deg, speed_kn / power_kW)")
    record_s: float = Field(gt=0, le=1e6, description="simulated record of each case after the ramp [s]")
    seeds: list[int] = Field(default=[1], min_length=1, description="sea realisations of each case")
    resolution: Resolution = Field(default_factory=Resolution)
    set: dict = Field(default_factory=dict, description="overrides of the base scenario for every case")
    output: Optional[str] = None

    @model_validator(mode="after")
    def _one_route(self):
        if (self.route is None) == (self.hindcast is None):
            raise ValueError("expected either route (a CSV) or hindcast with track")
        if self.hindcast is not None and self.track is None:
            raise ValueError("hindcast: expected track too (the ship's time, latitude, longitude)")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds = {self.seeds}: expected distinct seeds")
        return self


class Voyage:
    """A parsed voyage file: its legs (checked), the base scenario, the cases to run."""

    def __init__(self, path, out_dir=None):
        from .scenario import load_scenario, load_yaml

        self.path = Path(path)
        source = str(self.path)
        if not self.path.is_file():
            raise VoyageError(f"{source}: voyage file not found")
        data = load_yaml(self.path.read_text(), source) or {}
        if not isinstance(data, dict):
            raise VoyageError(f"{source}: expected a mapping (scenario, route, record_s, ...), got "
                              f"{type(data).__name__}")
        try:
            self.file = VoyageFile(**data)
        except ValidationError as err:
            e = err.errors()[0]
            key = ".".join(str(p) for p in e["loc"]) or "(top level)"
            given = f" = {e['input']!r}" if e["loc"] and not isinstance(e["input"], dict) else ""
            raise VoyageError(f"{source}: key '{key}'{given}: {e['msg'].removeprefix('Value error, ')}") from None
        here = self.path.parent
        self.name = self.file.name or self.path.stem
        self.base = (here / self.file.scenario).resolve()
        self.output = Path(out_dir) if out_dir else Path(self.file.output or Path("results") / "voyages" / self.name)
        self.common = {**self.file.set}
        base = load_scenario(self.base, self._sets({}))
        self.ramp = base.sea.ramp
        self.mode = base.propulsion.mode
        if self.mode not in ("constant_speed", "constant_power"):
            raise VoyageError(f"{source}: key 'scenario': {self.file.scenario} has propulsion.mode = {self.mode!r}; "
                              "expected constant_speed or constant_power (a voyage counts the engine's fuel)")
        # every case: the ramp, the surge's settling from its calm-water start (the base setting's, the same
        # for every case: propulsion.settle_s), then the record the statistics take
        self.settle = settle_time(base)
        self.common["propulsion.settle_s"] = self.settle
        self.common["simulation.duration"] = self.ramp + self.settle + self.file.record_s
        if base.sea.kind != "irregular":
            raise VoyageError(f"{source}: key 'scenario': {self.file.scenario} has sea.kind = {base.sea.kind!r}; "
                              "expected irregular (each leg's sea state is set on it)")
        self.fuel = base.fuel
        self.legs, self.route_label = self._legs(here, base)
        self.resolution = (self.file.resolution.hs_m, self.file.resolution.tp_s, self.file.resolution.heading_deg)

    def _sets(self, values):
        return [f"{k}={json.dumps(v)}" for k, v in {**self.common, **values}.items()]

    def _legs(self, here, base):
        from flapfoil.models.voyage import read_hindcast, read_route_csv

        kw = {"spectrum": base.sea.spectrum, "gamma": base.sea.gamma}
        if self.file.route is not None:
            route = here / self.file.route
            if not route.is_file():
                raise VoyageError(f"{self.path}: key 'route' = {self.file.route!r}: file not found")
            return read_route_csv(route, **kw), f"route {self.file.route!r}"
        hindcast, track = here / self.file.hindcast, here / self.file.track
        for key, p in (("hindcast", hindcast), ("track", track)):
            if not p.is_file():
                raise VoyageError(f"{self.path}: key '{key}' = {str(getattr(self.file, key))!r}: file not found")
        return read_hindcast(hindcast, track, **kw), f"hindcast {self.file.hindcast!r}"

    def case_values(self, key):
        """The base scenario's keys a case sets: its sea state and the setting of its legs."""
        hs, tp, heading, setting = key
        values = {"sea.hs": hs, "sea.tp": tp, "sea.heading_deg": heading}
        if setting:
            kind, value = setting
            for k in SETTING_KEYS[kind][1]:
                values[k] = value
        return values

    def groups(self):
        from flapfoil.models.voyage import group_legs

        return group_legs(self.legs, self.resolution)

    def cases(self):
        """[(case key, [sweep cases, one per seed])] in the order the cases first appear on the route."""
        from .sweep import make_case

        out = []
        for key in self.groups():
            values = self.case_values(key)
            out.append((key, [make_case(self.base, {**values, "sea.seed": seed},
                                        self._sets({**values, "sea.seed": seed})) for seed in self.file.seeds]))
        return out

    def check(self):
        """Refuse, before any case runs, a leg whose case cannot run (its setting against the mode, its sea
        state against the hull's database, its setting beyond the engine's reach), in one line naming the
        leg, the column, the value and what was expected."""
        from .kinds.propulsion import propulsion_design
        from .master import CoSimulation
        from .scenario import check_against_hull, load_scenario

        groups = self.groups()
        for key, runs in self.cases():
            leg = self.legs[groups[key][0]]
            where = f"{self.route_label}: {leg.label}"
            if key[3]:
                kind, value = key[3]
                if SETTING_KEYS[kind][0] != self.mode:
                    raise VoyageError(f"{where}: {kind} = {value:g}: expected "
                                      f"{'power_kW' if kind == 'speed_kn' else 'speed_kn'}: the base scenario's "
                                      f"propulsion.mode is {self.mode}")
            case = runs[0]
            try:
                scenario = load_scenario(case["base"], case["sets"])
                sim = CoSimulation(scenario, check_against_hull(scenario, "case"), source="case")
                propulsion_design(sim)
            except (ScenarioError, ValueError) as err:
                text = str(err)
                key_name = next((k for k in COLUMN_OF if f"'{k}'" in text), None)
                if key_name is None:
                    raise VoyageError(f"{where}: {text}") from None
                value = case["values"].get(key_name)
                text = text.split(f"key '{key_name}'", 1)[-1].lstrip(":= ").split(":", 1)[-1].strip()
                raise VoyageError(f"{where}: {COLUMN_OF[key_name]} = {value!r} ({key_name}): {text}") from None


def run_voyage(path, workers=None, scheduler=None, progress=True, out_dir=None, retry_failed=True):
    """Run the voyage file ``path``: returns (voyage dict written to voyage.json, cases executed, interrupted,
    the output folder).
    Nothing is written but the cases' folders until every case is done; then voyage.json, a NetCDF per leg
    and the plots."""
    from .sweep import run_cases

    voyage = Voyage(path, out_dir)
    voyage.check()
    cases = voyage.cases()
    flat = [c for _, runs in cases for c in runs]
    out = voyage.output
    summaries, executed, interrupted = run_cases(flat, out / "cases", workers, scheduler, progress, retry_failed,
                                                 label="voyage")
    if interrupted:
        return None, executed, True, out
    by_id = {c["id"]: s for c, s in zip(flat, summaries)}
    groups = voyage.groups()
    failed = [(key, by_id[c["id"]]) for key, runs in cases for c in runs if by_id[c["id"]].get("status") != "ok"]
    if failed:
        key, s = failed[0]
        leg = voyage.legs[groups[key][0]]
        raise VoyageError(f"{voyage.route_label}: {leg.label}: its case (Hs {key[0]:g} m, Tp {key[1]:g} s, heading "
                          f"{key[2]:g} deg) {s.get('status', 'failed')}: {s.get('reason', '')} "
                          f"({len(failed)} case run{'s' if len(failed) > 1 else ''} not ok; the others are kept)")
    result = voyage_result(voyage, cases, by_id)
    write_voyage(out, voyage, cases, result)
    return result, executed, False, out


def _missing(runs, by_id):
    """The first of CASE_KEYS's fuel and speed keys a case's runs lack, with the run's note."""
    for c in runs:
        s = by_id[c["id"]]
        for k in CASE_KEYS[:4]:
            if not isinstance(s.get(k), (int, float)):
                return k, s.get("fuel_note") or s.get("propulsion_note") or ""
    return None


def voyage_result(voyage, cases, by_id):
    """The voyage.json content: per case, per leg and in total, with and without the foils."""
    from flapfoil.models.fuel import fuel_type
    from flapfoil.models.voyage import voyage_totals

    groups = voyage.groups()
    means, case_rows, per_seed = {}, [], {seed: {} for seed in voyage.file.seeds}
    for key, runs in cases:
        missing = _missing(runs, by_id)
        if missing:
            leg = voyage.legs[groups[key][0]]
            raise VoyageError(f"{voyage.route_label}: {leg.label}: its case's summary has no {missing[0]}: expected a "
                              f"system with propulsion ({missing[1]})")
        summaries = [by_id[c["id"]] for c in runs]
        means[key] = {k: float(np.mean([s[k] for s in summaries])) for k in CASE_KEYS if all(
            isinstance(s.get(k), (int, float)) for s in summaries)}
        for seed, s in zip(voyage.file.seeds, summaries):
            per_seed[seed][key] = s
        row = {"case": [key[0], key[1], key[2]], "setting": list(key[3]) or None, "legs": groups[key],
               "case_ids": [c["id"] for c in runs], "seeds": list(voyage.file.seeds), **means[key]}
        savings = [s["fuel_saving_at_same_speed_fraction"] for s in summaries
                   if isinstance(s.get("fuel_saving_at_same_speed_fraction"), (int, float))]
        if len(savings) == len(summaries):
            row["fuel_saving_at_same_speed_fraction"] = float(np.mean(savings))
        notes = sorted({s.get("fuel_note", "") for s in summaries} | {s.get("propulsion_saving_note", "")
                                                                       for s in summaries} - {""})
        row["notes"] = notes
        case_rows.append(row)
    fuel = voyage.fuel.fuel
    totals = voyage_totals(voyage.legs, means, fuel, voyage.resolution)
    key_of = {i: key for key, idx in groups.items() for i in idx}
    case_index = {key: n for n, key in enumerate(groups)}
    for leg, row in zip(voyage.legs, totals["legs"]):
        m = means[key_of[leg.index]]
        row.update({"case": case_index[key_of[leg.index]],
                    "speed_made_good_kn": m["mean_ship_speed_kn"],
                    "speed_made_good_without_foil_kn": m["mean_ship_speed_without_foil_kn"],
                    "fuel_rate_kg_per_h": m["fuel_rate_kg_per_h"],
                    "fuel_rate_without_foil_kg_per_h": m["fuel_rate_without_foil_kg_per_h"],
                    "arrival_delay_h": row["duration_h"] - row["duration_without_foil_h"],
                    "fuel_saving_fraction": 1.0 - row["fuel_t"] / row["fuel_without_foil_t"]
                    if row["fuel_without_foil_t"] > 0 else None})
        for name in ("time", "latitude", "longitude", "course_deg", "wave_from_deg", "distance_m"):
            v = getattr(leg, name)
            if v is not None:
                row[name] = str(np.datetime_as_string(v, unit="s")) if name == "time" else float(v)
        if leg.distance_m is not None:
            row["distance_nm"] = leg.distance_m / 1852.0
        row["setting"] = list(leg.setting) or None
    total = totals["total"]
    if len(voyage.file.seeds) > 1:  # the spread of the voyage's saving over the sea realisations
        fractions = [voyage_totals(voyage.legs, per_seed[s], fuel, voyage.resolution)["total"]["fuel_saving_fraction"]
                     for s in voyage.file.seeds]
        total["fuel_saving_fraction_by_seed"] = fractions
        total["fuel_saving_fraction_ci95_over_seeds"] = interval_over_seeds(fractions)
    notes = [f"each leg is represented by its case's record of {voyage.file.record_s:g} s after a {voyage.ramp:g} s "
             f"ramp and {voyage.settle:.0f} s of the ship's speed settling (propulsion.settle_s), taken as statistically steady: the leg's fuel is the record's mean fuel rate over the leg's time, "
             "its time the leg's distance at the record's mean speed (its duration when it has no distance)",
             f"{len(groups)} cases x {len(voyage.file.seeds)} seeds for {len(voyage.legs)} legs (models/voyage."
             f"group_legs at Hs {voyage.resolution[0]:g} m, Tp {voyage.resolution[1]:g} s, heading "
             f"{voyage.resolution[2]:g} deg)",
             "fuel and CO2 tank-to-wake: " + voyage.fuel.curve().source + f", {fuel} C_f {fuel_type(fuel).cf}"]
    if voyage.file.description:
        notes.insert(0, voyage.file.description)
    return {"voyage": voyage.name, "notes": notes, "base_scenario": voyage.file.scenario,
            "route": voyage.file.route or voyage.file.hindcast, "track": voyage.file.track, "mode": voyage.mode,
            "record_s": voyage.file.record_s, "seeds": list(voyage.file.seeds), "fuel": fuel,
            "cf_t_co2_per_t_fuel": totals["cf_t_co2_per_t_fuel"], "sfoc_source": voyage.fuel.curve().source,
            "total": total, "legs": totals["legs"], "cases": case_rows}


def write_voyage(out, voyage, cases, result):
    """voyage.json, legs/leg_NNN.nc (each leg's case's record, first seed, with the leg's attributes) and
    voyage.png, each written whole (flapfoil.files.atomic_write); voyage.json last."""
    out = Path(out)
    groups = voyage.groups()
    first = {i: runs[0]["id"] for key, runs in cases for i in groups[key]}
    for row in result["legs"]:
        source = out / "cases" / first[row["leg"]] / "timeseries.nc"
        attrs = {k: (json.dumps(v) if not isinstance(v, (int, float, str)) else v) for k, v in row.items()
                 if v is not None}

        def leg_file(p, source=source, attrs=attrs):
            import netCDF4

            p.write_bytes(source.read_bytes())
            with netCDF4.Dataset(p, "a") as nc:
                for k, v in attrs.items():
                    nc.setncattr(f"leg_{k}", v)
                nc.setncattr("leg_note", result["notes"][0 if not voyage.file.description else 1])

        (out / "legs").mkdir(parents=True, exist_ok=True)
        atomic_write(out / "legs" / f"leg_{row['leg']:03d}.nc", leg_file)
    atomic_write(out / "voyage.png", lambda p: plot_voyage(result, p))
    atomic_write(out / "voyage.json", lambda p: p.write_text(json.dumps(result, indent=2) + "\n"))


def plot_voyage(result, path):
    """Fuel per leg with and without the foils, the saving along the route, and the legs on a latitude/longitude
    map coloured by the saving when they carry positions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    legs = result["legs"]
    mapped = all("latitude" in r and "longitude" in r for r in legs)
    fig, axes = plt.subplots(1, 3 if mapped else 2, figsize=(15 if mapped else 10, 4.2))
    x = np.arange(len(legs))
    axes[0].bar(x - 0.2, [r["fuel_without_foil_t"] for r in legs], 0.4, label="without the foil")
    axes[0].bar(x + 0.2, [r["fuel_t"] for r in legs], 0.4, label="with the foil")
    axes[0].set(xlabel="leg", ylabel="fuel [t]", title=f"{result['voyage']}: fuel per leg ({result['fuel']})")
    axes[0].legend()
    saving = [100 * (r["fuel_saving_fraction"] if r["fuel_saving_fraction"] is not None else np.nan) for r in legs]
    axes[1].step(x, saving, where="mid", color="C2")
    axes[1].plot(x, saving, "o", color="C2")
    t = result["total"]
    axes[1].axhline(100 * t["fuel_saving_fraction"], color="k", ls="--",
                    label=f"voyage {100 * t['fuel_saving_fraction']:.1f} %")
    axes[1].set(xlabel="leg", ylabel="fuel saving [%]", title="saving along the route")
    axes[1].legend()
    if mapped:
        lon = [r["longitude"] for r in legs]
        lat = [r["latitude"] for r in legs]
        axes[2].plot(lon, lat, "-", color="0.6")
        sc = axes[2].scatter(lon, lat, c=saving, cmap="viridis")
        fig.colorbar(sc, ax=axes[2], label="fuel saving [%]")
        axes[2].set(xlabel="longitude [deg]", ylabel="latitude [deg]", title="the legs")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)


def voyage_lines(result, executed, out):
    """What ``flapfoil voyage`` prints: the totals with and without the foils."""
    t = result["total"]
    lines = [f"voyage {result['voyage']}: {len(result['legs'])} legs, {len(result['cases'])} cases "
             f"({executed} run now), {result['mode']}, fuel {result['fuel']}"]
    for name, unit in (("fuel", "t"), ("co2", "t"), ("duration", "h")):
        lines.append(f"  {name + '_' + unit:<12} {t[f'{name}_{unit}']:10.4g} with the foil, "
                     f"{t[f'{name}_without_foil_{unit}']:10.4g} without")
    lines.append(f"  fuel saving  {100 * t['fuel_saving_fraction']:.2f} %" + (
        " (95 % over seeds {:.2f} to {:.2f} %)".format(*(100 * v for v in t["fuel_saving_fraction_ci95_over_seeds"]))
        if "fuel_saving_fraction_ci95_over_seeds" in t else ""))
    lines.append(f"  arrival delay {t['arrival_delay_h']:+.3g} h (with the foil minus without)")
    lines.append(f"wrote voyage.json, voyage.png and legs/ in {out}/")
    return lines
