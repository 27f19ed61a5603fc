"""Sweeps: many cases of one base scenario, run in parallel on Dask, collected into one dataset.

A sweep file::

    base: paper_ss5_10p6kn.yaml          # relative to the sweep file
    name: sweep_paper_w_speed
    mode: cartesian                      # or zip (axes of equal length, varied together)
    axes:
      controller.feathering: [0.0, 0.5, 1.0]
      ship.speed_kn: [8.61, 10.6, 12.9]
      sea.seed: {start: 1, stop: 3, num: 3}   # a range: numpy.linspace (integers stay integers)
    set:                                 # overrides for every case
      simulation.duration: 3600
    output: results/sweeps/sweep_paper_w_speed

Each case is the base scenario with its axis values set, run by
:func:`run.run_scenario` into ``cases/<case id>/``; the case id is a hash of
its overrides, so an interrupted sweep resumes: a case whose folder holds a
summary of the same scenario digest is not run again.  A case that fails
(bad input or a failing unit) is recorded with its error; the others go on.
The sweep's ``sweep.nc`` has the swept keys as dimensions (cartesian) or a
``case`` dimension (zip), one value per case for every summary figure.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
from pathlib import Path

import numpy as np
import yaml

from .results import BALANCE_KEYS
from .scenario import ScenarioError, load_scenario

SUMMARY_FIELDS = ("mean_thrust_N", "mean_thrust_kp", "thrust_std_N", "thrust_max_N", "heave_significant_m",
                  "pitch_significant_rad", "alpha_rms_rad", "stall_time_fraction",
                  "alpha_beyond_naca0012_stall_fraction", "mean_actuator_power_W",
                  "heave_significant_without_wing_m", "pitch_significant_without_wing_rad", "wall_time_s",
                  "realtime_factor")
SUMMARY_FIELDS += BALANCE_KEYS  # the resistance balance and seakeeping criteria (results.py)


class SweepError(ScenarioError):
    pass


def _values(key, spec, source):
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{source}: axis '{key}': expected at least one value")
        return spec
    if isinstance(spec, dict) and set(spec) == {"start", "stop", "num"}:
        try:
            vals = np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["num"]))
        except (TypeError, ValueError):
            raise SweepError(f"{source}: axis '{key}' = {spec!r}: expected numbers start, stop and an integer num") from None
        if all(float(spec[k]).is_integer() for k in ("start", "stop")) and np.allclose(vals, np.round(vals)):
            return [int(v) for v in np.round(vals)]
        return [float(v) for v in vals]
    raise SweepError(f"{source}: axis '{key}' = {spec!r}: expected a list of values or {{start, stop, num}}")


class Sweep:
    """A parsed sweep file: the base scenario path, the axes and the cases."""

    def __init__(self, path):
        self.path = Path(path)
        source = str(self.path)
        if not self.path.is_file():
            raise SweepError(f"{source}: sweep file not found")
        try:
            data = yaml.safe_load(self.path.read_text()) or {}
        except yaml.YAMLError as err:
            raise SweepError(f"{source}: not valid YAML ({err})") from None
        allowed = {"base", "name", "mode", "axes", "set", "output"}
        unknown = set(data) - allowed
        if unknown:
            raise SweepError(f"{source}: unknown keys {sorted(unknown)}; expected some of {sorted(allowed)}")
        if "base" not in data or "axes" not in data:
            raise SweepError(f"{source}: expected keys 'base' (a scenario file) and 'axes'")
        self.base = (self.path.parent / data["base"]).resolve()
        self.name = str(data.get("name", self.path.stem))
        self.mode = data.get("mode", "cartesian")
        if self.mode not in ("cartesian", "zip"):
            raise SweepError(f"{source}: key 'mode' = {self.mode!r}: expected cartesian or zip")
        if not isinstance(data["axes"], dict) or not data["axes"]:
            raise SweepError(f"{source}: key 'axes': expected a mapping of scenario keys to values")
        self.axes = {str(k): _values(k, v, source) for k, v in data["axes"].items()}
        if self.mode == "zip" and len({len(v) for v in self.axes.values()}) != 1:
            raise SweepError(f"{source}: mode zip needs axes of equal length, got "
                             f"{ {k: len(v) for k, v in self.axes.items()} }")
        self.common = {str(k): v for k, v in (data.get("set") or {}).items()}
        self.output = Path(data.get("output") or Path("results") / "sweeps" / self.name)
        # the base must load, with the common overrides
        load_scenario(self.base, self._sets({}))

    def _sets(self, values):
        return [f"{k}={json.dumps(v)}" for k, v in {**self.common, **values}.items()]

    def cases(self):
        keys = list(self.axes)
        combos = zip(*self.axes.values()) if self.mode == "zip" else itertools.product(*self.axes.values())
        out = []
        for combo in combos:
            values = dict(zip(keys, combo))
            digest = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:10]
            out.append({"id": digest, "values": values, "sets": self._sets(values), "base": str(self.base)})
        return out


def run_case(case, cases_dir):
    """Run one case (in a Dask worker or here); returns its summary, never raises."""
    from .run import run_scenario

    out = Path(cases_dir) / case["id"]
    t0 = time.perf_counter()
    try:
        scenario = load_scenario(case["base"], case["sets"])
        scenario.name = f"{Path(case['base']).stem}[{case['id']}]"
        summary = run_scenario(scenario, out, progress=False, source=f"case {case['id']}")[0]
    except Exception as err:  # recorded, not raised: one failed case must not stop the sweep
        summary = {"status": "failed", "reason": f"{type(err).__name__}: {err}",
                   "wall_time_s": time.perf_counter() - t0}
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps({**summary, "case": case}, indent=2) + "\n")
    summary["case_id"] = case["id"]
    summary["values"] = case["values"]
    return summary


def _done(case, cases_dir):
    path = Path(cases_dir) / case["id"] / "summary.json"
    if not path.is_file():
        return None
    try:
        summary = json.loads(path.read_text())
    except json.JSONDecodeError:
        return None
    if summary.get("status") == "failed":
        summary.update(case_id=case["id"], values=case["values"])
        return summary
    try:
        digest = load_scenario(case["base"], case["sets"]).digest()
    except ScenarioError:
        return None
    if summary.get("scenario_digest") != digest:
        return None
    summary.update(case_id=case["id"], values=case["values"])
    return summary


def run_sweep(path, workers=None, scheduler=None, progress=True, out_dir=None):
    """Run the sweep file ``path``; returns (dataset, list of summaries, number of cases executed)."""
    sweep = Sweep(path)
    out = Path(out_dir) if out_dir else sweep.output
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    cases = sweep.cases()
    summaries = {}
    todo = []
    for c in cases:
        done = _done(c, cases_dir)
        if done is not None:
            summaries[c["id"]] = done
        else:
            todo.append(c)
    if todo:
        _prebuild_fmus(todo)
        summaries.update(_execute(todo, cases_dir, workers, scheduler, progress))
    ordered = [summaries[c["id"]] for c in cases]
    dataset = collect(sweep, ordered)
    write_sweep(out, dataset, ordered, sweep)
    return dataset, ordered, len(todo)


def _prebuild_fmus(cases):
    # build once here, so the workers find them in the cache rather than building in parallel
    from .fmu_cache import ensure_fmu

    hulls = set()
    for case in cases:
        try:
            hulls.add(load_scenario(case["base"], case["sets"]).ship.hull)
        except ScenarioError:
            pass  # that case fails on its own, with its message
    for hull in sorted(hulls):
        try:
            ensure_fmu("hull", (hull,))
        except Exception:
            pass  # likewise: a hull whose database does not load is that case's error
    for unit in ("controller", "wing"):
        ensure_fmu(unit)


def _execute(todo, cases_dir, workers, scheduler, progress):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("sweeps run on Dask: pip install 'flapfoil[dask]' (dask[distributed])") from None

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        import os

        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    results = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="sweep", unit="case")
    try:
        futures = {client.submit(run_case, c, str(cases_dir), key=f"case-{c['id']}", pure=False): c for c in todo}
        for fut in as_completed(futures):
            c = futures[fut]
            try:
                results[c["id"]] = fut.result()
            except Exception as err:  # the worker itself died
                results[c["id"]] = {"status": "failed", "reason": f"worker: {type(err).__name__}: {err}",
                                    "case_id": c["id"], "values": c["values"]}
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return results


def _coord_name(key):
    return key.replace(".", "__")


def collect(sweep: Sweep, summaries):
    """One xarray Dataset: swept keys as dimensions (cartesian) or a ``case`` dimension (zip)."""
    import xarray as xr

    keys = list(sweep.axes)
    fields = [f for f in SUMMARY_FIELDS if any(isinstance(s.get(f), (int, float)) for s in summaries)]
    if sweep.mode == "cartesian":
        shape = tuple(len(sweep.axes[k]) for k in keys)
        arrays = {f: np.full(shape, np.nan) for f in fields}
        status = np.full(shape, "", dtype=object)
        reason = np.full(shape, "", dtype=object)
        index = {k: {json.dumps(v): i for i, v in enumerate(sweep.axes[k])} for k in keys}
        for s in summaries:
            pos = tuple(index[k][json.dumps(s["values"][k])] for k in keys)
            for f in fields:
                v = s.get(f)
                arrays[f][pos] = v if isinstance(v, (int, float)) and v is not None else np.nan
            status[pos] = s.get("status", "failed")
            reason[pos] = s.get("reason", "")
        dims = [_coord_name(k) for k in keys]
        coords = {_coord_name(k): sweep.axes[k] for k in keys}
    else:
        n = len(summaries)
        arrays = {f: np.array([s.get(f) if isinstance(s.get(f), (int, float)) else np.nan for s in summaries], float)
                  for f in fields}
        status = np.array([s.get("status", "failed") for s in summaries], dtype=object)
        reason = np.array([s.get("reason", "") for s in summaries], dtype=object)
        dims = ["case"]
        coords = {"case": np.arange(n), **{_coord_name(k): ("case", sweep.axes[k]) for k in keys}}
    ds = xr.Dataset({f: (dims, arrays[f]) for f in fields}, coords=coords)
    ds["status"] = (dims, status.astype(str))
    ds["reason"] = (dims, reason.astype(str))
    ds.attrs.update(sweep=sweep.name, base_scenario=str(sweep.base), mode=sweep.mode,
                    axes=json.dumps(sweep.axes), note="coordinate names replace '.' by '__'")
    return ds


def write_sweep(out, ds, summaries, sweep):
    from .results import _atomic_write

    out = Path(out)
    _atomic_write(out / "sweep.nc", lambda p: ds.to_netcdf(p))
    keys = list(sweep.axes)
    fields = [f for f in SUMMARY_FIELDS if f in ds]
    lines = [",".join(["case_id"] + keys + ["status"] + fields)]
    for s in summaries:
        row = [s["case_id"]] + [json.dumps(s["values"][k]) for k in keys] + [s.get("status", "failed")]
        row += ["" if not isinstance(s.get(f), (int, float)) else f"{s[f]:.6g}" for f in fields]
        lines.append(",".join(row))
    _atomic_write(out / "sweep.csv", lambda p: p.write_text("\n".join(lines) + "\n"))
    if any(s.get("status") == "ok" for s in summaries) and "mean_thrust_N" in ds:
        from .plots import plot_sweep

        _atomic_write(out / "sweep.png", lambda p: plot_sweep(ds, sweep, p))
    from .benefit import applies, write_benefit

    if applies(ds):
        write_benefit(out, ds, sweep)
