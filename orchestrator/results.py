"""Results of a run: the NetCDF time series, summary.json and the plots; written atomically.

Statistics skip the wave ramp (t < sea.ramp).  Significant values are
4 x standard deviation, as for the frequency-domain reference.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from flapfoil import __version__
from flapfoil.models.constants import KILOPOND

UNITS = {
    "heave": ("m", "heave of the rotation centre, +z up"), "pitch": ("rad", "pitch, bow down +"),
    "heave_velocity": ("m/s", "heave rate"), "pitch_velocity": ("rad/s", "pitch rate"),
    "roll": ("rad", "roll, starboard down +"), "roll_velocity": ("rad/s", "roll rate"),
    "sway": ("m", "sway of the rotation centre, +y port"), "yaw": ("rad", "yaw, bow to port +"),
    "roll_moment": ("N m", "roll moment of the foil about the rotation centre"),
    "sway_force": ("N", "transverse force of the foil on the hull"),
    "heave_acceleration": ("m/s2", "heave acceleration"), "pitch_acceleration": ("rad/s2", "pitch acceleration"),
    "wave_elevation": ("m", "incident wave elevation at midship"), "theta": ("rad", "wing self-pitch, nose up +"),
    "heave_force": ("N", "vertical force of the wing on the hull"),
    "pitch_moment": ("N m", "pitch moment of the wing about the rotation centre"),
    "thrust": ("N", "wing thrust, +x"), "lift": ("N", "wing lift"), "drag": ("N", "wing drag"),
    "angle_of_attack": ("rad", "wing angle of attack"), "inflow_angle": ("rad", "relative inflow angle phi"),
    "pivot_torque": ("N m", "hydrodynamic moment about the pivot, nose up +"),
    "actuator_power": ("W", "power spent by the pitch actuator"),
    "wing_vertical_velocity": ("m/s", "vertical velocity of the wing"),
    "wing_vertical_displacement": ("m", "vertical motion at the wing"),
    "incident_vertical_velocity": ("m/s", "incident orbital velocity at the wing"),
    "stalled": ("1", "1 while the wing is stalled"),
}


#: quantities that add up over several units (the system's total under the plain name)
ADDITIVE = ("heave_force", "pitch_moment", "thrust", "lift", "drag", "pivot_torque", "actuator_power")


def by_variable(columns):
    """{name: (values, unit)} of a record's ``unit.variable`` columns.  A variable only one unit records
    keeps its name; one several units record (two wings) is also kept per unit as ``variable_unit``,
    and its plain name is the sum over the units for the additive quantities (forces, moments, power),
    the first unit's values for the others."""
    groups = {}
    for key, values in columns.items():
        unit, var = key.split(".", 1)
        groups.setdefault(var, []).append((unit, values))
    out = {}
    for var, items in groups.items():
        if len(items) > 1 and var in ADDITIVE:
            total = items[0][1]
            for _, values in items[1:]:
                total = total + values
            out[var] = (total, "+".join(u for u, _ in items))
        else:
            out[var] = (items[0][1], items[0][0])
        if len(items) > 1:
            out.update({f"{var}_{unit}": (values, unit) for unit, values in items})
    return out


def record_to_dataset(record, scenario, stride=1, bare=None):
    """xarray Dataset of a run (every ``stride``-th step), units and long names on every variable."""
    sl = slice(None, None, stride)
    data = {}
    for name, (values, source) in by_variable(record.columns).items():
        var = name[: -len(source) - 1] if name.endswith("_" + source) else name
        unit, long_name = UNITS.get(var, ("", var))
        data[name] = ("time", values[sl], {"units": unit, "long_name": long_name, "unit": source})
    if bare is not None:
        for var in ("heave", "pitch", "heave_velocity", "pitch_velocity", "roll", "roll_velocity"):
            key = "hull." + var
            if key in bare.columns:
                unit, long_name = UNITS[var]
                data[var + "_without_wing"] = ("time", bare.columns[key][sl][: record.time[sl].size],
                                               {"units": unit, "long_name": long_name + " (same sea, no wing)"})
    ds = xr.Dataset(data, coords={"time": ("time", record.time[sl], {"units": "s", "long_name": "simulated time"})})
    ds.attrs.update({"scenario": scenario.to_yaml(), "scenario_name": scenario.name,
                     "scenario_digest": scenario.digest(), "flapfoil_version": __version__,
                     "coupling_algorithm": scenario.simulation.algorithm, "macro_step_s": scenario.simulation.step,
                     "status": record.status})
    if record.failed:
        ds.attrs["failure"] = record.failed
    return ds


def summarise(record, scenario, wing_arm=None, bare=None):
    """summary.json content: statistics over t >= ramp, wall time, real-time factor."""
    t = record.time
    keep = t >= scenario.sea.ramp
    c = {k: v[keep] for k, (v, _) in by_variable(record.columns).items()}
    wings = [k.split(".", 1)[0] for k in record.columns if k.endswith(".thrust")]
    s = {"scenario": scenario.name, "scenario_digest": scenario.digest(), "status": record.status,
         "simulated_time_s": float(t[-1]) if t.size else 0.0, "wall_time_s": record.wall_time,
         "realtime_factor": float(t[-1] / record.wall_time) if record.wall_time > 0 and t.size else None,
         "statistics_from_s": scenario.sea.ramp, "macro_step_s": scenario.simulation.step,
         "coupling_algorithm": scenario.simulation.algorithm}
    if record.failed:
        s["reason"] = record.failed
    if keep.sum() > 1:
        s["heave_significant_m"] = 4 * float(np.std(c["heave"]))
        s["pitch_significant_rad"] = 4 * float(np.std(c["pitch"]))
        s["pitch_significant_deg"] = math.degrees(s["pitch_significant_rad"])
        s["mean_pitch_rad"] = float(np.mean(c["pitch"]))
        if "roll" in c:  # the lateral modes (ship.lateral)
            s["roll_significant_rad"] = 4 * float(np.std(c["roll"]))
            s["roll_significant_deg"] = math.degrees(s["roll_significant_rad"])
            s["sway_significant_m"] = 4 * float(np.std(c["sway"]))
            s["yaw_significant_rad"] = 4 * float(np.std(c["yaw"]))
        if len(wings) == 1:
            s.update(_wing_statistics(c, scenario))
        elif wings:  # the system's total thrust and power; each wing's statistics under "wings"
            th = c["thrust"]
            s.update({"mean_thrust_N": float(np.mean(th)), "mean_thrust_kp": float(np.mean(th) / KILOPOND),
                      "thrust_std_N": float(np.std(th)), "thrust_max_N": float(np.max(th)),
                      "mean_actuator_power_W": float(np.mean(c["actuator_power"]))})
            s["wings"] = {w: _wing_statistics({k.split(".", 1)[1]: v[keep] for k, v in record.columns.items()
                                               if k.startswith(w + ".")}, scenario) for w in wings}
        if bare is not None:
            b = {k.split(".", 1)[1]: v[: t.size][keep] for k, v in bare.columns.items()}
            s["heave_significant_without_wing_m"] = 4 * float(np.std(b["heave"]))
            s["pitch_significant_without_wing_rad"] = 4 * float(np.std(b["pitch"]))
            if "roll" in b:
                s["roll_significant_without_wing_rad"] = 4 * float(np.std(b["roll"]))
            if wing_arm is not None:
                s["wing_vertical_significant_without_wing_m"] = 4 * float(np.std(b["heave"] - wing_arm * b["pitch"]))
    return s


def _wing_statistics(c, scenario):
    th = c["thrust"]
    return {"mean_thrust_N": float(np.mean(th)), "mean_thrust_kp": float(np.mean(th) / KILOPOND),
            "thrust_std_N": float(np.std(th)), "thrust_max_N": float(np.max(th)),
            "alpha_rms_rad": float(np.sqrt(np.mean(c["angle_of_attack"] ** 2))),
            "stall_time_fraction": float(np.mean(c["stalled"] > 0.5)),
            "alpha_beyond_naca0012_stall_fraction": float(np.mean(
                np.abs(c["angle_of_attack"]) > _naca0012_stall_angle(scenario))),
            "mean_actuator_power_W": float(np.mean(c["actuator_power"])),
            **({"wing_vertical_significant_m": 4 * float(np.std(c["wing_vertical_displacement"]))}
               if "wing_vertical_displacement" in c else {}),
            **({"roll_moment_rms_N_m": float(np.sqrt(np.mean(c["roll_moment"] ** 2)))} if "roll_moment" in c else {})}


def _naca0012_stall_angle(scenario):
    """Geometric stall angle of the scenario's wing on the NACA 0012 curve (reported even for linear lift)."""
    from flapfoil.models.lift_curves import LiftCurve
    from flapfoil.models.wing import WingGeometry

    w = scenario.wing
    ar = WingGeometry(w.span, w.root_chord, w.tip_chord, w.sweep_deg, w.pivot_fraction).aspect_ratio
    return LiftCurve("naca0012_static", ar).stall_angle


def _umask():
    """The process's umask: from /proc (reading it with os.umask would change it for a moment, for every thread)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _atomic_write(path: Path, write):
    """Write through a temporary file in the same folder, then rename: a reader sees the old or the new file.

    The temporary file is made 0600 by mkstemp; the result gets the mode any new file gets (0666 less
    the umask), as if written directly.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_results(out_dir, dataset, summary, plots=True, wing_arm=None):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    encoding = {v: {"zlib": True, "complevel": 4} for v in dataset.data_vars}
    _atomic_write(out / "timeseries.nc", lambda p: dataset.to_netcdf(p, encoding=encoding))
    _atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2) + "\n"))
    written = [out / "timeseries.nc", out / "summary.json"]
    if plots and dataset.sizes["time"] > 10:
        from .plots import plot_response_spectra, plot_thrust_histogram, plot_time_series

        for name, fn in (("timeseries.png", plot_time_series), ("spectra.png", plot_response_spectra),
                         ("thrust_histogram.png", plot_thrust_histogram)):
            if name == "thrust_histogram.png" and "thrust" not in dataset:
                continue
            _atomic_write(out / name, lambda p, fn=fn: fn(dataset, summary, p, wing_arm=wing_arm))
            written.append(out / name)
    return written
