"""A voyage as legs: the sea state, the ship's course and the setting of each stretch of a route.

A route comes from a CSV (one row a leg) or from a hindcast NetCDF sampled along the ship's track, in both cases
with the variables named as ERA5 names them, so that a downloaded hindcast reads without renaming:

    swh   significant height of combined wind waves and swell [m]            -> Hs
    pp1d  peak wave period [s]                                               -> Tp
    mwp   mean wave period [s], ECMWF's T_{m-1,0} (the energy period)        -> Tp through the spectrum
    mp1   mean wave period based on the first moment, T_{m01} [s]            -> Tp through the spectrum
    mp2   mean wave period based on the second moment, T_{m02} [s]           -> Tp through the spectrum
    mwd   mean wave direction [deg], the direction the waves come FROM, clockwise from north
    time (or valid_time, the new CDS's name), latitude, longitude            the coordinates

A mean period becomes the spectrum's peak period by the ratio T_m/T_p of the run's own spectrum
(:func:`spectral_period_ratio`, from :class:`waves.WaveSpectrum`'s moments), not by a fixed factor: for
Pierson-Moskowitz T_{m01} = 0.772 T_p, T_{m02} = 0.710 T_p, T_{m-1,0} = 0.857 T_p (analytic, the tests check).

The ship's course chi [deg] is clockwise from north, the direction it sails TO (given per leg, or the initial
great-circle bearing between successive track positions).  flapfoil's wave heading beta (docs/design.md,
waves.py) is the direction the waves travel TO, measured from the ship's bow (+x) toward port (+y):
180 head seas, 0 following, 90 beam seas from starboard.  The waves travel toward mwd + 180 (compass), which
is (mwd + 180 - chi) clockwise from the bow, i.e. toward starboard; port is counter-clockwise, so

    beta = (chi - mwd + 180) mod 360:  waves from dead ahead (mwd = chi) -> 180; from astern -> 0;
                                      from starboard (mwd = chi + 90) -> 90 (travelling toward port).

A leg lasts from its time to the next leg's time (the last one as long as the one before, the hindcast's
step), or its ``duration_h``; with a ``distance_nm`` (given, or the great-circle distance to the next track
position) its time at sea follows from the speed the run gives, so that the voyage has an arrival delay.

Legs with the same sea state and setting (to a stated resolution) are one case: :func:`group_legs`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

ERA5_PERIODS = {"pp1d": None, "mwp": -1, "mp1": 1, "mp2": 2}  # the spectral moment each mean period is built on
EARTH_RADIUS_M = 6371008.8  # IUGG mean Earth radius
NAUTICAL_MILE_M = 1852.0
KNOT_M_PER_S = NAUTICAL_MILE_M / 3600.0
#: physical limits a leg's sea state is checked against (the orchestrator adds the methods' own range)
HS_RANGE_M = (0.0, 20.0)
TP_RANGE_S = (2.0, 30.0)
SETTINGS = ("speed_kn", "power_kW")


@dataclass(frozen=True)
class Leg:
    """One stretch of a route: its sea state, the ship's course and setting, how long or how far."""

    index: int
    duration_s: float
    hs: float  # significant wave height [m]
    tp: float  # peak period [s]
    heading_deg: float  # flapfoil's wave heading beta (180 head seas)
    course_deg: float | None = None
    wave_from_deg: float | None = None  # ERA5 mwd
    setting: tuple = ()  # ("speed_kn", 10.6) or ("power_kW", 3000.0)
    time: np.datetime64 | None = None
    latitude: float | None = None
    longitude: float | None = None
    distance_m: float | None = None
    period_source: str = "pp1d"

    @property
    def label(self):
        return f"leg {self.index}" + (f" ({np.datetime_as_string(self.time, unit='m')})" if self.time is not None
                                      else "")


def relative_wave_heading(wave_from_deg, course_deg):
    """flapfoil's wave heading beta [deg] (180 head seas, 90 waves from starboard) from ERA5's mean wave
    direction (where the waves come from, clockwise from north) and the ship's course (clockwise from north)."""
    return np.mod(np.asarray(course_deg, dtype=float) - np.asarray(wave_from_deg, dtype=float) + 180.0, 360.0)


def spectral_period_ratio(period_name, spectrum="jonswap", gamma=3.3):
    """T_m / T_p of the named ERA5 period for the given spectrum (1 for pp1d)."""
    from .waves import WaveSpectrum

    if period_name not in ERA5_PERIODS:
        raise ValueError(f"period = {period_name!r}: expected one of {', '.join(ERA5_PERIODS)} (ERA5's names)")
    n = ERA5_PERIODS[period_name]
    if n is None:
        return 1.0
    spec = WaveSpectrum(spectrum, 1.0, 1.0, gamma)
    wp = spec.peak_frequency
    w = np.linspace(0.05 * wp, 40.0 * wp, 400001)
    s = spec.density(w)
    m0 = np.trapezoid(s, w)
    mn = np.trapezoid(s * w**n, w)
    # T_{m0n} = 2 pi (m0 / m_n)^(1/n) for n > 0; T_{m-1,0} = 2 pi m_{-1} / m0
    t = 2.0 * math.pi * (m0 / mn) ** (1.0 / n) if n > 0 else 2.0 * math.pi * mn / m0
    return t  # Tp = 1 s


def great_circle(lat1, lon1, lat2, lon2):
    """(distance [m], initial bearing [deg clockwise from north]) from point 1 to point 2 (haversine, a sphere
    of the mean Earth radius)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dl = math.radians(lon2 - lon1)
    a = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    d = 2.0 * EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(a)))
    b = math.degrees(math.atan2(math.sin(dl) * math.cos(p2),
                                math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl)))
    return d, b % 360.0


def wave_steepness_limit(tp):
    """The largest steepness S_p = 2 pi Hs / (g Tp^2) of a real sea: 1/15 for Tp <= 8 s, 1/25 for Tp >= 15 s,
    linear between (DNV-RP-C205, Environmental conditions and environmental loads, 3.5.5.4)."""
    return np.interp(tp, [8.0, 15.0], [1.0 / 15.0, 1.0 / 25.0])


def _fail(label, column, value, expected):
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    raise ValueError(f"{label}: {column} = {value!r}: expected {expected}")


def check_leg(leg: Leg, hs_range=HS_RANGE_M, tp_range=TP_RANGE_S, column_names=None):
    """Refuse a leg whose sea state, course or duration is out of range, naming the leg, the column, the value
    and the range.  ``hs_range``/``tp_range``: the methods' range the orchestrator runs within."""
    names = {"hs": "swh", "tp": "pp1d" if leg.period_source == "pp1d" else f"Tp (from {leg.period_source})",
             "duration": "duration_h", "course": "course_deg"}
    names.update(column_names or {})
    from .constants import GRAVITY as G

    if not (math.isfinite(leg.hs) and hs_range[0] < leg.hs <= hs_range[1]):
        _fail(leg.label, names["hs"], leg.hs, f"a significant wave height in ({hs_range[0]:g}, {hs_range[1]:g}] m")
    if not (math.isfinite(leg.tp) and tp_range[0] <= leg.tp <= tp_range[1]):
        _fail(leg.label, names["tp"], leg.tp, f"a peak period in [{tp_range[0]:g}, {tp_range[1]:g}] s"
              + ("" if leg.period_source == "pp1d" else f" ({leg.period_source} / T_m/T_p of the spectrum)"))
    steep = 2.0 * math.pi * leg.hs / (G * leg.tp**2)
    if steep > wave_steepness_limit(leg.tp) * (1 + 1e-9):
        _fail(leg.label, names["hs"], leg.hs, f"a sea no steeper than 2 pi Hs/(g Tp^2) = "
              f"{float(wave_steepness_limit(leg.tp)):.4f} at Tp = {leg.tp:g} s (DNV-RP-C205), got {steep:.4f}")
    if not (math.isfinite(leg.duration_s) and leg.duration_s > 0):
        _fail(leg.label, names["duration"], leg.duration_s / 3600.0, "a leg duration > 0 h")
    if leg.course_deg is not None and not (math.isfinite(leg.course_deg) and 0.0 <= leg.course_deg <= 360.0):
        _fail(leg.label, names["course"], leg.course_deg, "a course in [0, 360] deg clockwise from north")
    if leg.setting:
        kind, value = leg.setting
        if kind not in SETTINGS:
            _fail(leg.label, "setting", kind, f"one of {', '.join(SETTINGS)}")
        if not (math.isfinite(value) and value > 0):
            _fail(leg.label, kind, value, f"a {'speed [kn]' if kind == 'speed_kn' else 'brake power [kW]'} > 0")
    return leg


def _number(label, column, text, expected):
    try:
        v = float(text)
    except (TypeError, ValueError):
        _fail(label, column, text, expected)
    if not math.isfinite(v):
        _fail(label, column, text, expected)
    return v


def _period_column(columns, where):
    for name in ERA5_PERIODS:
        if name in columns:
            return name
    raise ValueError(f"{where}: column pp1d missing: expected a wave period named as ERA5 names it, one of "
                     f"{', '.join(ERA5_PERIODS)}")


def read_route_csv(path, setting=None, spectrum="jonswap", gamma=3.3, hs_range=HS_RANGE_M, tp_range=TP_RANGE_S):
    """Legs from a CSV, one row a leg ('#' lines are comments).

    Columns: ``swh`` [m]; a period ``pp1d`` (or ``mwp``, ``mp1``, ``mp2``) [s]; ``mwd`` [deg, from] with
    ``course_deg``, or ``heading_deg`` (flapfoil's beta) directly; ``duration_h`` or ``time`` (ISO 8601, legs
    in order); optional ``latitude``, ``longitude`` (course and distance from them when not given),
    ``distance_nm``, and the setting ``speed_kn`` or ``power_kW`` (or ``setting`` for all legs)."""
    path = Path(path)
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"route {str(path)!r}: no rows; expected a header and one row per leg")
    rows = list(csv.DictReader(lines))
    cols = set(rows[0].keys()) if rows else set(next(csv.reader(lines[:1])))
    where = f"route {str(path)!r}"
    if not rows:
        raise ValueError(f"{where}: no legs below the header; expected one row per leg")
    period = _period_column(cols, where)
    need = ["swh"] + (["heading_deg"] if "heading_deg" in cols else ["mwd"])
    if "heading_deg" not in cols and "course_deg" not in cols and not {"latitude", "longitude"} <= cols:
        need.append("course_deg")
    if "duration_h" not in cols and "time" not in cols:
        need.append("duration_h")
    for c in need:
        if c not in cols:
            raise ValueError(f"{where}: column {c} missing: expected columns swh, {period}, mwd with course_deg "
                             "(or heading_deg), duration_h or time")
    ratio = spectral_period_ratio(period, spectrum, gamma)
    times = None
    if "time" in cols:
        try:
            times = np.array([np.datetime64(r["time"].strip().rstrip("Z")) for r in rows], dtype="datetime64[s]")
        except ValueError:
            bad = next(r["time"] for r in rows if not _is_time(r["time"]))
            raise ValueError(f"{where}: time = {bad!r}: expected an ISO 8601 time") from None
    lat = lon = None
    if {"latitude", "longitude"} <= cols:
        lat = [_number(f"leg {i}", "latitude", r["latitude"], "a latitude in [-90, 90] deg") for i, r in enumerate(rows)]
        lon = [_number(f"leg {i}", "longitude", r["longitude"], "a longitude in deg") for i, r in enumerate(rows)]
    durations = _durations(times, [r.get("duration_h") for r in rows], where)
    legs = []
    for i, r in enumerate(rows):
        label = f"leg {i}" + (f" ({r['time'].strip()})" if times is not None else "")
        hs = _number(label, "swh", r["swh"], "a significant wave height [m]")
        tp = _number(label, period, r[period], "a wave period [s]") / ratio
        course = None
        if "course_deg" in cols and (r.get("course_deg") or "").strip():
            course = _number(label, "course_deg", r["course_deg"], "a course [deg]")
        distance = None
        if "distance_nm" in cols and (r.get("distance_nm") or "").strip():
            distance = _number(label, "distance_nm", r["distance_nm"], "a distance [nm]")
            if distance <= 0:
                _fail(label, "distance_nm", distance, "a leg distance > 0 nm")
            distance *= NAUTICAL_MILE_M
        if lat is not None and i + 1 < len(rows):
            d, b = great_circle(lat[i], lon[i], lat[i + 1], lon[i + 1])
            course = b if course is None else course
            distance = d if distance is None else distance
        elif lat is not None and course is None and legs:
            course = legs[-1].course_deg  # the last position: the course it arrived on
        if "heading_deg" in cols:
            heading = _number(label, "heading_deg", r["heading_deg"], "a wave heading [deg], 180 head seas")
            wave_from = None
        else:
            wave_from = _number(label, "mwd", r["mwd"], "a mean wave direction [deg], where the waves come from")
            if not 0.0 <= wave_from <= 360.0:
                _fail(label, "mwd", wave_from, "a mean wave direction in [0, 360] deg clockwise from north")
            if course is None:
                _fail(label, "course_deg", r.get("course_deg", ""), "the ship's course [deg] (or latitude and "
                      "longitude of the next leg)")
            heading = float(relative_wave_heading(wave_from, course))
        leg_setting = setting
        for kind in SETTINGS:
            if kind in cols and (r.get(kind) or "").strip():
                leg_setting = (kind, _number(label, kind, r[kind], f"a {kind}"))
        leg = Leg(i, durations[i], hs, tp, heading, course, wave_from, tuple(leg_setting or ()),
                  None if times is None else times[i], None if lat is None else lat[i],
                  None if lon is None else lon[i], distance, period)
        legs.append(check_leg(replace(leg, index=i), hs_range, tp_range))
    return legs


def _is_time(text):
    try:
        np.datetime64(text.strip().rstrip("Z"))
        return True
    except ValueError:
        return False


def _durations(times, duration_h, where):
    if times is not None:
        if times.size == 1:
            if duration_h[0] in (None, ""):
                raise ValueError(f"{where}: one leg with a time: expected its duration_h too")
        else:
            step = np.diff(times).astype("timedelta64[s]").astype(float)
            if np.any(step <= 0):
                i = int(np.argmax(step <= 0)) + 1
                raise ValueError(f"{where}: leg {i}: time = {str(np.datetime_as_string(times[i]))!r}: expected times in "
                                 "increasing order")
            return [float(s) for s in step] + [float(step[-1])]
    out = []
    for i, d in enumerate(duration_h):
        out.append(_number(f"leg {i}", "duration_h", d, "a leg duration [h]") * 3600.0)
    return out


def _era5_time(ds):
    for name in ("time", "valid_time"):
        if name in ds.coords:
            return name
    raise ValueError("hindcast: coordinate time missing: expected time (or valid_time) as ERA5 names it")


def read_hindcast(dataset, track, setting=None, spectrum="jonswap", gamma=3.3, hs_range=HS_RANGE_M,
                  tp_range=TP_RANGE_S):
    """Legs along the ship's ``track`` in an ERA5-style hindcast (an xarray Dataset or a NetCDF path).

    ``track``: rows (dicts or a CSV path) with ``time``, ``latitude``, ``longitude`` and optionally
    ``course_deg``, ``speed_kn``/``power_kW``: one leg per track point, lasting to the next one; the sea state
    interpolated (linear in time and space; the direction through its unit vector, as directions wrap) at the
    point, the course and distance by the great circle to the next point unless given."""
    import xarray as xr

    ds = xr.open_dataset(dataset) if isinstance(dataset, (str, Path)) else dataset
    where = f"hindcast {str(dataset)!r}" if isinstance(dataset, (str, Path)) else "hindcast"
    tname = _era5_time(ds)
    for c in ("latitude", "longitude"):
        if c not in ds.coords:
            raise ValueError(f"{where}: coordinate {c} missing: expected ERA5's time/latitude/longitude")
    for v in ("swh", "mwd"):
        if v not in ds:
            raise ValueError(f"{where}: variable {v} missing: expected swh, mwd and a period "
                             f"({', '.join(ERA5_PERIODS)}) named as ERA5 names them")
    period = next((p for p in ERA5_PERIODS if p in ds), None)
    if period is None:
        raise ValueError(f"{where}: variable pp1d missing: expected a wave period, one of {', '.join(ERA5_PERIODS)}")
    ratio = spectral_period_ratio(period, spectrum, gamma)
    if isinstance(track, (str, Path)):
        lines = [ln for ln in Path(track).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        track = list(csv.DictReader(lines))
    if not track:
        raise ValueError(f"{where}: empty track: expected one row per leg with time, latitude, longitude")
    for c in ("time", "latitude", "longitude"):
        if c not in track[0]:
            raise ValueError(f"track: column {c} missing: expected time, latitude, longitude (course_deg optional)")
    times = np.array([np.datetime64(str(r["time"]).strip().rstrip("Z")) for r in track], dtype="datetime64[s]")
    lat = np.array([_number(f"leg {i}", "latitude", r["latitude"], "a latitude [deg]") for i, r in enumerate(track)])
    lon = np.array([_number(f"leg {i}", "longitude", r["longitude"], "a longitude [deg]")
                    for i, r in enumerate(track)])
    lon_grid = ds["longitude"].values
    lon_q = np.mod(lon, 360.0) if lon_grid.min() >= 0 else (lon + 180.0) % 360.0 - 180.0
    t0, t1 = ds[tname].values.min(), ds[tname].values.max()
    for i, t in enumerate(times):
        if not t0 <= t <= t1:
            _fail(f"leg {i}", "time", str(t), f"a time within the hindcast, {np.datetime_as_string(t0, unit='m')} to "
                  f"{np.datetime_as_string(t1, unit='m')}")
    pts = {tname: xr.DataArray(times.astype(ds[tname].dtype), dims="leg"),
           "latitude": xr.DataArray(lat, dims="leg"), "longitude": xr.DataArray(lon_q, dims="leg")}
    rad = np.deg2rad(ds["mwd"])
    sea = xr.Dataset({"swh": ds["swh"], "period": ds[period], "s": np.sin(rad), "c": np.cos(rad)}).interp(pts)
    durations = _durations(times, [r.get("duration_h") for r in track], where)
    legs = []
    for i, r in enumerate(track):
        label = f"leg {i} ({np.datetime_as_string(times[i], unit='m')})"
        hs, per = float(sea["swh"][i]), float(sea["period"][i])
        if not (math.isfinite(hs) and math.isfinite(per)):
            _fail(label, "latitude/longitude", (float(lat[i]), float(lon[i])), "a position inside the hindcast's "
                  "grid, on water (swh and the period are missing there)")
        wave_from = float(np.rad2deg(np.arctan2(float(sea["s"][i]), float(sea["c"][i]))) % 360.0)
        course, distance = None, None
        if str(r.get("course_deg", "") or "").strip():
            course = _number(label, "course_deg", r["course_deg"], "a course [deg]")
        if i + 1 < len(track):
            distance, bearing = great_circle(lat[i], lon[i], lat[i + 1], lon[i + 1])
            course = bearing if course is None else course
        elif course is None:
            course = legs[-1].course_deg if legs else 0.0
        leg_setting = setting
        for kind in SETTINGS:
            if str(r.get(kind, "") or "").strip():
                leg_setting = (kind, _number(label, kind, r[kind], f"a {kind}"))
        leg = Leg(i, durations[i], hs, per / ratio, float(relative_wave_heading(wave_from, course)), course,
                  wave_from, tuple(leg_setting or ()), times[i], float(lat[i]), float(lon[i]), distance, period)
        legs.append(check_leg(leg, hs_range, tp_range))
    return legs


def case_key(leg: Leg, resolution=(0.1, 0.1, 1.0)):
    """The case a leg runs as: (Hs, Tp, heading) rounded to ``resolution`` (m, s, deg) and its setting."""
    dh, dt, db = resolution
    return (round(round(leg.hs / dh) * dh, 6), round(round(leg.tp / dt) * dt, 6),
            round((round(leg.heading_deg / db) * db) % 360.0, 6), tuple(leg.setting))


def group_legs(legs, resolution=(0.1, 0.1, 1.0)):
    """{case key: [leg indices]} in the order the cases first appear: each case runs once.

    The default resolution (0.1 m, 0.1 s, 1 deg) is below what a hindcast resolves (ERA5's Hs is good to about
    10 %); a coarser one trades the route's detail for fewer runs, the orchestrator's choice."""
    for name, r in zip(("resolution.hs_m", "resolution.tp_s", "resolution.heading_deg"), resolution):
        if not (isinstance(r, (int, float)) and r > 0):
            raise ValueError(f"{name} = {r!r}: expected a rounding step > 0")
    groups = {}
    for leg in legs:
        groups.setdefault(case_key(leg, resolution), []).append(leg.index)
    return groups


# --- the voyage's totals from each case's result ----------------------------------------------------------

def leg_outcome(leg: Leg, fuel_rate_kg_per_h, speed_kn, cf):
    """(duration [h], fuel [t], CO2 [t]) of a leg: over its distance at the run's speed when it has one, else
    over its duration."""
    if not (math.isfinite(fuel_rate_kg_per_h) and fuel_rate_kg_per_h >= 0):
        _fail(leg.label, "fuel_rate_kg_per_h", fuel_rate_kg_per_h, "a fuel rate >= 0 kg/h from the leg's run")
    if leg.distance_m is not None:
        if not (math.isfinite(speed_kn) and speed_kn > 0):
            _fail(leg.label, "speed_kn", speed_kn, "a ship speed > 0 kn from the leg's run (the engine cannot make "
                  "way at this setting in this sea)")
        hours = leg.distance_m / (speed_kn * KNOT_M_PER_S) / 3600.0
    else:
        hours = leg.duration_s / 3600.0
    fuel_t = fuel_rate_kg_per_h * hours / 1e3
    return hours, fuel_t, fuel_t * cf


def voyage_totals(legs, results, fuel="HFO", resolution=(0.1, 0.1, 1.0)):
    """Per leg and in total: ``fuel_t``, ``fuel_without_foil_t``, ``co2_t``, ``co2_without_foil_t``,
    ``duration_h``, ``duration_without_foil_h`` (and ``arrival_delay_h`` = with foil minus without, > 0 late).

    ``results``: {case key: {"fuel_rate_kg_per_h", "fuel_rate_without_foil_kg_per_h", "mean_ship_speed_kn",
    "mean_ship_speed_without_foil_kn"}} of each case's run (the summary keys)."""
    from .fuel import fuel_type

    cf = fuel_type(fuel).cf
    per_leg = []
    total = dict.fromkeys(("fuel_t", "fuel_without_foil_t", "co2_t", "co2_without_foil_t", "duration_h",
                           "duration_without_foil_h"), 0.0)
    for leg in legs:
        key = case_key(leg, resolution)
        if key not in results:
            raise ValueError(f"{leg.label}: case {key!r} has no result: expected every case of group_legs run")
        r = results[key]
        row = {"leg": leg.index, "hs_m": leg.hs, "tp_s": leg.tp, "heading_deg": leg.heading_deg}
        for suffix in ("", "_without_foil"):
            h, f, c = leg_outcome(leg, r[f"fuel_rate{suffix}_kg_per_h"],
                                  r.get(f"mean_ship_speed{suffix}_kn", float("nan")), cf)
            row.update({f"duration{suffix}_h": h, f"fuel{suffix}_t": f, f"co2{suffix}_t": c})
        per_leg.append(row)
        for k in total:
            total[k] += row[k]
    total["arrival_delay_h"] = total["duration_h"] - total["duration_without_foil_h"]
    total["fuel_saving_fraction"] = (1.0 - total["fuel_t"] / total["fuel_without_foil_t"]
                                     if total["fuel_without_foil_t"] > 0 else float("nan"))
    return {"legs": per_leg, "total": total, "fuel": fuel, "cf_t_co2_per_t_fuel": cf}


# --- a synthetic example route from a published scatter diagram -------------------------------------------

BALES_FILE = "sea_state_bales1983.csv"


def scatter_sea_states(basin="NorthAtlantic", data_dir=None):
    """Rows {sea_state, hs [m] (mean), tp [s] (most probable), probability [-]} of Bales (1983)'s table that have
    them: the packaged models/data/published/sea_state_bales1983.csv, or the one in ``data_dir``.  The one
    reader of the table (the benefit map's ``orchestrator.benefit.bales_sea_states`` calls it)."""
    from .validation import published_lines

    rows = []
    for r in csv.DictReader(published_lines(BALES_FILE, data_dir)):
        if r["basin"] != basin or not r["Tp_most_probable_s"] or not r["Hs_mean_m"]:
            continue
        try:
            p = float(r["probability_pct"]) / 100.0
        except ValueError:  # "<0.05": below the table's resolution
            continue
        rows.append({"sea_state": r["sea_state"], "hs": float(r["Hs_mean_m"]), "tp": float(r["Tp_most_probable_s"]),
                     "probability": p})
    if not rows:
        raise ValueError(f"basin = {basin!r}: expected NorthAtlantic or NorthPacific (Bales 1983)")
    return rows


def synthetic_route(n_legs=40, leg_hours=6.0, course_deg=270.0, wave_from_relative_deg=0.0, speed_kn=10.6,
                    basin="NorthAtlantic", seed=1, max_hs=None, start=None):
    """A synthetic route (not a real voyage): ``n_legs`` legs of ``leg_hours`` at a fixed course, each leg a sea
    state of Bales' table, as many legs of each as its occurrence gives (largest remainder), in an order shuffled
    by ``seed``; waves from ``wave_from_relative_deg`` off the bow (0: head seas).  ``max_hs``: only the sea
    states of mean Hs up to it, their occurrences renormalised (the moderate part of the year);
    ``start`` (latitude, longitude): positions along the course's rhumb line, leg after leg.  Rows for
    :func:`write_route_csv`."""
    states = [s for s in scatter_sea_states(basin) if max_hs is None or s["hs"] <= max_hs]
    if not states:
        raise ValueError(f"max_hs = {max_hs!r} m: expected at least the calmest sea state of Bales' table")
    p = np.array([s["probability"] for s in states])
    share = p / p.sum() * n_legs
    counts = np.floor(share).astype(int)
    for i in np.argsort(-(share - counts))[: n_legs - counts.sum()]:
        counts[i] += 1
    order = np.repeat(np.arange(len(states)), counts)
    np.random.default_rng(seed).shuffle(order)
    mwd = (course_deg + wave_from_relative_deg) % 360.0
    distance_nm = speed_kn * leg_hours
    rows = [{"leg": k, "sea_state": states[i]["sea_state"], "duration_h": leg_hours, "swh": states[i]["hs"],
             "pp1d": states[i]["tp"],
             "mwd": mwd, "course_deg": course_deg, "distance_nm": distance_nm, "speed_kn": speed_kn}
            for k, i in enumerate(order)]
    if start is not None:  # along the rhumb line: dlat = d cos(chi), dlon = d sin(chi) / cos(lat)
        lat, lon = start
        step = distance_nm * NAUTICAL_MILE_M / EARTH_RADIUS_M
        for row in rows:
            row["latitude"], row["longitude"] = round(lat, 6), round(lon, 6)
            lat += math.degrees(step * math.cos(math.radians(course_deg)))
            lon += math.degrees(step * math.sin(math.radians(course_deg)) / math.cos(math.radians(lat)))
    return rows


def write_route_csv(rows, path, note):
    """A route CSV with ``note`` (its provenance) in the '#' header lines."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        for line in note.splitlines():
            fh.write(f"# {line}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def main(argv=None):
    """python -m flapfoil.models.voyage OUT.csv [--legs N]: write the synthetic example route."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("out")
    ap.add_argument("--legs", type=int, default=40)
    ap.add_argument("--leg-hours", type=float, default=6.0)
    ap.add_argument("--speed-kn", type=float, default=10.6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-hs", type=float, default=None, help="only the sea states of mean Hs up to this [m]")
    ap.add_argument("--start", default=None, metavar="LAT,LON", help="positions from this start along the course")
    a = ap.parse_args(argv)
    start = tuple(float(v) for v in a.start.split(",")) if a.start else None
    rows = synthetic_route(a.legs, a.leg_hours, speed_kn=a.speed_kn, seed=a.seed, max_hs=a.max_hs, start=start)
    extra = (f" --max-hs {a.max_hs:g}" if a.max_hs is not None else "") + (f" --start {a.start}" if a.start else "")
    write_route_csv(rows, a.out, "SYNTHETIC route, not a real voyage: legs drawn in proportion to the occurrences of "
                    "Bales (1983)'s North Atlantic sea states\n(models/data/published/sea_state_bales1983.csv: Hs mean, "
                    f"Tp most probable), head seas, course 270 deg; python -m flapfoil.models.voyage {a.out} "
                    f"--legs {a.legs} --leg-hours {a.leg_hours:g} --speed-kn {a.speed_kn:g} --seed {a.seed}{extra}"
                    + ("\npositions along the course's rhumb line for the map only: course_deg and distance_nm are "
                       "given" if start else ""))
    legs = read_route_csv(a.out)
    groups = group_legs(legs)
    hours = sum(leg.duration_s for leg in legs) / 3600
    print(f"{a.out}: {len(legs)} legs, {len(groups)} cases, {hours:g} h")
    from .fuel import SfocCurve, paper_ship_calm_water

    _, acc = paper_ship_calm_water(a.speed_kn, SfocCurve.imo4("HSD", "MDO"), "MDO")
    print(f"  the paper's ship at the calm-water rate ({acc.fuel_rate_kg_per_h:.1f} kg/h, HSD on MDO, Fourth IMO GHG "
          f"Study): {acc.fuel_rate_kg_per_h * hours / 1e3:.2f} t fuel, {acc.co2_kg / 1e3 * hours:.2f} t CO2 (a lower "
          "bound: no added resistance, no foil)")


if __name__ == "__main__":
    main()
