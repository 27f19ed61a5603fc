"""Results of a run: the record as a data set (the NetCDF time series), the statistics and summary.json, the
plots; written atomically (flapfoil/files.py).

They take the run's own objects: the record and the :class:`~.master.CoSimulation` that made it (its scenario,
system and database); the balance of resistance and power is :mod:`.balance`'s, a unit's own statistics its
kind's (``UnitKind.statistics``).  Statistics skip the wave ramp (t < sea.ramp).  Significant values are
4 x standard deviation, as for the frequency-domain reference.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from flapfoil import __version__
from flapfoil.files import atomic_write
from flapfoil.models.constants import KILOPOND

from . import kinds
from .balance import resistance_and_seakeeping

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


def record_to_dataset(record, sim, stride=1, bare=None):
    """xarray Dataset of a run (every ``stride``-th record): each variable with the unit and description its
    unit's model description gives (:attr:`~.master.RunRecord.attributes`); ``bare``: the run without the
    foils, whose ship's motions are added as ``<motion>_without_wing``."""
    scenario = sim.scenario
    sl = slice(None, None, stride)
    data = {}
    for name, (values, source) in by_variable(record.columns).items():
        var = name[: -len(source) - 1] if name.endswith("_" + source) else name
        unit, long_name = record.attributes.get(f"{source.split('+')[0]}.{var}", ("", var))
        data[name] = ("time", values[sl], {"units": unit, "long_name": long_name, "unit": source})
    if bare is not None:
        ship = [n for n, u in sim.system.units.items() if kinds.role_of(u).ship]
        for var in ("heave", "pitch", "heave_velocity", "pitch_velocity", "roll", "roll_velocity"):
            key = f"{ship[0]}.{var}" if len(ship) == 1 else None
            if key in bare.columns:
                unit, long_name = bare.attributes.get(key, ("", var))
                data[var + "_without_wing"] = ("time", bare.columns[key][sl][: record.time[sl].size],
                                               {"units": unit, "long_name": long_name + " (same sea, no foil)",
                                                "unit": ship[0]})
    ds = xr.Dataset(data, coords={"time": ("time", record.time[sl], {"units": "s", "long_name": "simulated time"})})
    ds.attrs.update({"scenario": scenario.to_yaml(), "scenario_name": scenario.name,
                     "scenario_digest": scenario.digest(), "flapfoil_version": __version__,
                     "coupling_algorithm": scenario.simulation.algorithm, "macro_step_s": scenario.simulation.step,
                     "status": record.status})
    if record.failed:
        ds.attrs["failure"] = record.failed
    return ds


def summarise(record, sim, wing_arm=None, bare=None):
    """summary.json content: what ran, statistics over t >= ramp, wall time, real-time factor.

    ``sim``: the run's :class:`~.master.CoSimulation` (its scenario, system and database: the balance takes
    them as they ran); ``record``, ``bare``: its records with and without the foils."""
    scenario, system = sim.scenario, sim.system
    t = record.time
    keep = t >= scenario.sea.ramp
    # the statistics are the recorded values' (every simulation.output_interval; docs/paper_case.md: what
    # that changes against every macro step)
    dt = record.interval or (float(np.median(np.diff(t))) if t.size > 1 else scenario.simulation.step)
    c = {k: v[keep] for k, (v, _) in by_variable(record.columns).items()}
    c["time"] = t[keep]
    # the time the units were stepped to: beyond the last record when the duration is not a whole number of
    # output intervals (the statistics are the records')
    simulated = (record.steps_done * record.step if record.step else float(t[-1])) if t.size else 0.0
    foils = [n for n, u in system.units.items() if kinds.role_of(u).foil]
    wings = [n for n in foils if f"{n}.thrust" in record.columns]  # the foils whose thrust was recorded
    s = {"scenario": scenario.name, "scenario_digest": scenario.digest(), "status": record.status,
         "system": describe_system(scenario, system), "sea": describe_sea(scenario),
         "foil_units": foils,
         "simulated_time_s": simulated, "wall_time_s": record.wall_time,
         "realtime_factor": float(simulated / record.wall_time) if record.wall_time > 0 and t.size else None,
         "statistics_from_s": scenario.sea.ramp, "macro_step_s": scenario.simulation.step,
         "coupling_algorithm": scenario.simulation.algorithm}
    if record.failed:
        s["reason"] = record.failed
    s.update(record.pacing)  # simulation.realtime: the overruns and the lateness of the paced run
    if keep.sum() > 1:
        if "heave" in c and "pitch" in c:  # a foreign hull may name its motions otherwise
            s["heave_significant_m"] = 4 * float(np.std(c["heave"]))
            s["pitch_significant_rad"] = 4 * float(np.std(c["pitch"]))
            s["pitch_significant_deg"] = math.degrees(s["pitch_significant_rad"])
            s["mean_pitch_rad"] = float(np.mean(c["pitch"]))
        if "roll" in c:  # the lateral modes (ship.lateral)
            s.update(_lateral_statistics(c))
        if len(wings) == 1:
            s.update(_foil_statistics(c))
            s.update(trust_statistics(c, scenario, system, dt))
        elif wings:  # the system's total thrust and power; each wing's statistics under "wings"
            th = c["thrust"]
            s.update({"mean_thrust_N": float(np.mean(th)), "mean_thrust_kp": float(np.mean(th) / KILOPOND),
                      "thrust_std_N": float(np.std(th)), "thrust_max_N": float(np.max(th)),
                      "mean_actuator_power_W": float(np.mean(c["actuator_power"]))})
            s["wings"] = {}
            for w in wings:
                own = {k.split(".", 1)[1]: v[keep] for k, v in record.columns.items() if k.startswith(w + ".")}
                own["time"] = c["time"]
                s["wings"][w] = {**_foil_statistics(own),
                                 **kinds.kind_of(system.units[w]).statistics(w, system.units[w], scenario, own)}
            _, half, cv, windows = batch_means(th, dt, scenario.simulation.statistics_window)
            s.update({"mean_thrust_ci95_N": half, "thrust_window_cv": cv, "statistics_windows": windows,
                      "thrust_negative_fraction": float(np.mean(th < 0))})
        b = None
        if bare is not None:
            b = {k.split(".", 1)[1]: v[: t.size][keep] for k, v in bare.columns.items()}
        if b is not None and "heave" in b and "pitch" in b:
            s["heave_significant_without_foil_m"] = 4 * float(np.std(b["heave"]))
            s["pitch_significant_without_foil_rad"] = 4 * float(np.std(b["pitch"]))
            s["pitch_significant_without_foil_deg"] = math.degrees(s["pitch_significant_without_foil_rad"])
            if "roll" in b:
                s.update({k.replace("_significant", "_significant_without_foil"): v
                          for k, v in _lateral_statistics(b).items()})
            if wing_arm is not None:
                s["wing_vertical_significant_without_foil_m"] = 4 * float(np.std(b["heave"] - wing_arm * b["pitch"]))
        for name, unit in system.units.items():  # what a kind computes of the whole run (the propulsion's)
            s.update(kinds.kind_of(unit).run_statistics(name, unit, sim, c, b))
        if not record.failed:
            try:
                s.update(resistance_and_seakeeping(sim, s, c, b, record_step=dt))
            except Exception as err:  # a failing post-processing step must not lose the run's results
                s["balance_note"] = f"not computed: {type(err).__name__}: {err}"
    return with_old_names(s)


#: (new, old): a key of the run without the foils (any foil, not only a wing) says ``_without_foil``; until
#: flapfoil 0.2 the summary also carries it under its old name, ``_without_wing`` (docs/orchestrator.md)
OLD_NAME = ("_without_foil", "_without_wing")


def old_name(key):
    """The name ``key`` had before 0.2 (itself when it was not renamed)."""
    return key.replace(*OLD_NAME)


def with_old_names(summary):
    """``summary`` with every renamed key also under its old name, after the new ones (one release)."""
    out = dict(summary)
    for key, value in summary.items():
        if OLD_NAME[0] in key:
            out[old_name(key)] = value
    by_method = summary.get("added_resistance_by_method_N")
    if isinstance(by_method, dict):
        out["added_resistance_by_method_N"] = {m: {**v, "without_wing": v["without_foil"]} if "without_foil" in v
                                               else v for m, v in by_method.items()}
    return out


def _lateral_statistics(c):
    """Significant roll, sway and yaw (4 std) of a five-mode run."""
    roll, yaw = 4 * float(np.std(c["roll"])), 4 * float(np.std(c["yaw"]))
    return {"roll_significant_rad": roll, "roll_significant_deg": math.degrees(roll),
            "sway_significant_m": 4 * float(np.std(c["sway"])),
            "yaw_significant_rad": yaw, "yaw_significant_deg": math.degrees(yaw)}


def describe_system(scenario, system):
    """What ran, in a line: the units, each foil's position and lift, each controller's law."""
    parts = [kinds.kind_of(u).describe(name, u, scenario) for name, u in system.units.items()]
    return ", ".join(parts)


def describe_sea(scenario):
    """The sea, in a line."""
    sea = scenario.sea
    if sea.kind == "calm":
        return "calm water"
    heading = f"from {sea.heading_deg:g} deg" + (f", spread s = {sea.spreading_s:g}" if sea.spreading_s else "")
    if sea.kind == "regular":
        return f"regular wave H {sea.height:g} m, lambda/L {sea.wavelength_over_length:g}, {heading}"
    spectrum = "JONSWAP" if sea.spectrum == "jonswap" else sea.spectrum
    return f"{spectrum} Hs {sea.hs:g} m, Tp {sea.tp:g} s, {heading}"


def _foil_statistics(c):
    th = c["thrust"]
    return {"mean_thrust_N": float(np.mean(th)), "mean_thrust_kp": float(np.mean(th) / KILOPOND),
            "thrust_std_N": float(np.std(th)), "thrust_max_N": float(np.max(th)),
            "alpha_rms_rad": float(np.sqrt(np.mean(c["angle_of_attack"] ** 2))),
            "stall_time_fraction": float(np.mean(c["stalled"] > 0.5)),
            "mean_actuator_power_W": float(np.mean(c["actuator_power"])),
            **({"wing_vertical_significant_m": 4 * float(np.std(c["wing_vertical_displacement"]))}
               if "wing_vertical_displacement" in c else {}),
            **({"roll_moment_rms_N_m": float(np.sqrt(np.mean(c["roll_moment"] ** 2)))} if "roll_moment" in c else {})}


def batch_means(x, dt, window):
    """(mean, half-width of its 95 % interval, coefficient of variation of the window means, windows).

    Batch means: the record is cut into non-overlapping windows of ``window`` seconds (the incomplete
    last one dropped); when a window is much longer than the autocorrelation time the window means are
    nearly independent and normal, and Student's t with (windows - 1) degrees of freedom gives the
    interval.  Fewer than two windows: (mean, None, None, windows).
    """
    from scipy.stats import t as student_t

    x = np.asarray(x, dtype=float)
    per = int(round(window / dt))
    n = x.size // per if per > 0 else 0
    if n < 2:
        return float(np.mean(x)), None, None, n
    means = x[: n * per].reshape(n, per).mean(axis=1)
    spread = float(np.std(means, ddof=1))
    centre = float(np.mean(means))
    half = float(student_t.ppf(0.975, n - 1)) * spread / math.sqrt(n)
    return centre, half, (spread / abs(centre) if centre != 0 else None), n


def integrated_autocorrelation_time(x, dt, c=5.0):
    """tau_int = integral of the autocorrelation over 0..inf [s], so that var(mean over T) = 2 tau_int var(x)/T.

    Sokal's automatic window: the sum of rho_k stops at the first M >= c tau(M) (in steps), which keeps
    the noise of the autocorrelation's tail out of the estimate.
    """
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    rho = acf / acf[0]
    tau = 0.5 + np.cumsum(rho[1:])  # in steps, tau(M) = 1/2 + sum_{k=1}^{M} rho_k
    m = np.arange(1, n)
    ok = np.flatnonzero(m >= c * tau)
    return float(tau[ok[0]] * dt) if ok.size else float(tau[-1] * dt)


def trust_statistics(c, scenario, system, interval=None):
    """How far the mean thrust can be trusted, and what each unit's kind adds (a controller's time at its
    limits, a wing's submergence and its time beyond stall: UnitKind.statistics), for a system with one foil.

    c: the recorded columns after the ramp, ``interval`` seconds apart (None: every macro step).
    """
    thrust = c["thrust"]
    if interval is None:  # the columns' own spacing where they carry their times, else every macro step
        t = c.get("time")
        interval = float(np.median(np.diff(t))) if t is not None and len(t) > 1 else scenario.simulation.step
    dt = interval
    _, half, cv, windows = batch_means(thrust, dt, scenario.simulation.statistics_window)
    out = {"mean_thrust_ci95_N": half, "thrust_window_cv": cv, "statistics_windows": windows,
           "thrust_negative_fraction": float(np.mean(thrust < 0))}
    for name, unit in system.units.items():
        out.update(kinds.kind_of(unit).statistics(name, unit, scenario, c))
    return out


def result_files(dataset, summary, plots=True, wing_arm=None):
    """[(name, write(path))] of a run's results; summary.json last: a folder with a summary holds all of them."""
    encoding = {v: {"zlib": True, "complevel": 4} for v in dataset.data_vars}
    files = [("timeseries.nc", lambda p: dataset.to_netcdf(p, encoding=encoding))]
    if plots and dataset.sizes["time"] > 10:
        from .plots import plot_response_spectra, plot_thrust_histogram, plot_time_series

        for name, fn in (("timeseries.png", plot_time_series), ("spectra.png", plot_response_spectra),
                         ("thrust_histogram.png", plot_thrust_histogram)):
            if name == "thrust_histogram.png" and "thrust" not in dataset:
                continue
            files.append((name, lambda p, fn=fn: fn(dataset, summary, p, wing_arm=wing_arm)))
    files.append(("summary.json", lambda p: p.write_text(json.dumps(summary, indent=2) + "\n")))
    return files


def write_results(out_dir, dataset, summary, plots=True, wing_arm=None, folder=None):
    """Write the results into ``out_dir``: through ``folder`` (an entered :class:`~.lifecycle.OutputFolder`) as a
    whole, else file by file. Returns the paths written."""
    files = result_files(dataset, summary, plots, wing_arm)
    if folder is not None:
        return folder.publish(files)
    out = Path(out_dir)
    for name, write in files:
        atomic_write(out / name, write)
    return [out / name for name, _ in files]
