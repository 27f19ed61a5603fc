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
its axis values, so an interrupted sweep resumes: a case whose folder holds a
complete summary with the same case digest (the scenario's digest and the
content hash of the hull database it uses) is not run again; a failed case
is run again unless ``retry_failed`` is off.  A case that fails (bad input or
a failing unit) is recorded with its error; the others go on.  Ctrl-C stops
the sweep: the cases not finished are ``interrupted`` (not failed) and run on
resume.  The sweep's ``sweep.nc`` has the swept keys as dimensions
(cartesian) or a ``case`` dimension (zip), one value per case for every
summary figure.  The format is documented in docs/orchestrator.md.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
from pathlib import Path

import numpy as np

from .results import BALANCE_KEYS
from .scenario import ScenarioError, load_scenario, load_yaml

SUMMARY_FIELDS = ("mean_thrust_N", "mean_thrust_kp", "thrust_std_N", "thrust_max_N", "heave_significant_m",
                  "pitch_significant_rad", "alpha_rms_rad", "stall_time_fraction",
                  "alpha_beyond_naca0012_stall_fraction", "mean_actuator_power_W",
                  "heave_significant_without_wing_m", "pitch_significant_without_wing_rad", "wall_time_s",
                  "realtime_factor")
SUMMARY_FIELDS += BALANCE_KEYS  # the resistance balance and seakeeping criteria (results.py)


#: the keys of a sweep file (docs/orchestrator.md, "Sweeps")
SWEEP_KEYS = ("base", "name", "mode", "axes", "set", "output")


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

    def __init__(self, path, overrides=()):
        """overrides: ``--set KEY=VALUE`` items applied to the base after the file's ``set:``."""
        self.path = Path(path)
        source = str(self.path)
        if not self.path.is_file():
            raise SweepError(f"{source}: sweep file not found")
        try:
            data = load_yaml(self.path.read_text(), source) or {}
        except ScenarioError as err:
            raise SweepError(str(err)) from None
        if not isinstance(data, dict):
            raise SweepError(f"{source}: expected a mapping (base, axes, ...), got {type(data).__name__}")
        unknown = set(data) - set(SWEEP_KEYS)
        if unknown:
            raise SweepError(f"{source}: unknown keys {sorted(unknown)}; expected some of {sorted(SWEEP_KEYS)}")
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
        for item in overrides:
            from .scenario import _parse_set

            key, value = _parse_set(item)
            if key in self.axes:
                raise SweepError(f"--set {item}: {key!r} is an axis of the sweep {source}; expected a key that is "
                                 "not swept")
            self.common[key] = value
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


def case_digest(case):
    """What a case's numbers depend on: its scenario's digest and the content of the hull database it
    uses (a database rebuilt under the same file name makes the case run again)."""
    from .fmu_cache import _data_hash

    scenario = load_scenario(case["base"], case["sets"])
    return f"{scenario.digest()}-{_data_hash('hull', (scenario.ship.hull,))}"


def run_case(case, cases_dir):
    """Run one case (in a Dask worker or here); returns its summary, never raises."""
    from .results import _atomic_write
    from .run import run_scenario

    out = Path(cases_dir) / case["id"]
    t0 = time.perf_counter()
    try:
        scenario = load_scenario(case["base"], case["sets"])
        scenario.name = f"{Path(case['base']).stem}[{case['id']}]"
        digest = case_digest(case)
        # the case folder is the sweep's own: a case run again replaces what is there
        summary = run_scenario(scenario, out, progress=False, source=f"case {case['id']}", overwrite=True)[0]
        _atomic_write(out / "case.json", lambda p: p.write_text(json.dumps({**case, "case_digest": digest},
                                                                           indent=2) + "\n"))
    except Exception as err:  # recorded, not raised: one failed case must not stop the sweep
        summary = {"status": "failed", "reason": f"{type(err).__name__}: {err}",
                   "wall_time_s": time.perf_counter() - t0}
        out.mkdir(parents=True, exist_ok=True)
        _atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps({**summary, "case": case}, indent=2)
                                                                  + "\n"))
    summary["case_id"] = case["id"]
    summary["values"] = case["values"]
    return summary


def _done(case, cases_dir, retry_failed=True):
    """The case's summary if it need not run again, else None."""
    folder = Path(cases_dir) / case["id"]
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if summary.get("status") == "failed" and not retry_failed:
        summary.update(case_id=case["id"], values=case["values"])
        return summary
    if summary.get("status") != "ok":  # failed (retried), interrupted
        return None
    try:
        recorded = json.loads((folder / "case.json").read_text()).get("case_digest")
        if recorded != case_digest(case):
            return None
    except (OSError, ValueError):
        return None
    summary.update(case_id=case["id"], values=case["values"])
    return summary


class SweepInterrupted(Exception):
    """Ctrl-C during a sweep: carries what was collected."""

    def __init__(self, dataset, summaries, executed):
        super().__init__("interrupted by the user")
        self.dataset, self.summaries, self.executed = dataset, summaries, executed


def run_sweep(path, workers=None, scheduler=None, progress=True, out_dir=None, overrides=(), retry_failed=True):
    """Run the sweep file ``path``; returns (dataset, list of summaries, number of cases executed).

    overrides: ``--set`` items for the base; retry_failed: run the cases that failed before again.
    On Ctrl-C, sweep.nc/csv/png are written with the unfinished cases ``interrupted`` and
    :class:`SweepInterrupted` is raised.
    """
    sweep = Sweep(path, overrides)
    out = Path(out_dir) if out_dir else sweep.output
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    cases = sweep.cases()
    summaries = {}
    todo = []
    for c in cases:
        done = _done(c, cases_dir, retry_failed)
        if done is not None:
            summaries[c["id"]] = done
        else:
            todo.append(c)
    interrupted = False
    if todo:
        _prebuild_fmus(todo)
        results, interrupted = _execute(todo, cases_dir, workers, scheduler, progress)
        summaries.update(results)
    ordered = [summaries[c["id"]] for c in cases]
    dataset = collect(sweep, ordered)
    write_sweep(out, dataset, ordered, sweep)
    if interrupted:
        raise SweepInterrupted(dataset, ordered, len(todo))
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

        import signal

        n = workers or os.cpu_count() or 1
        # the workers ignore Ctrl-C (an ignored signal stays ignored in the processes they start): the
        # sweep stops them itself, so a case cut off is "interrupted", not failed with "ConnectionPool is closed"
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        finally:
            signal.signal(signal.SIGINT, previous)
        client = Client(cluster)
    results = {}
    interrupted = False
    bar = _case_progress(len(todo), progress)
    try:
        futures = {client.submit(run_case, c, str(cases_dir), key=f"case-{c['id']}", pure=False): c for c in todo}
        try:
            for fut in as_completed(futures):
                c = futures[fut]
                try:
                    results[c["id"]] = fut.result()
                except Exception as err:  # the worker itself died
                    results[c["id"]] = {"status": "failed", "reason": f"worker: {type(err).__name__}: {err}",
                                        "case_id": c["id"], "values": c["values"]}
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:
            interrupted = True
            client.cancel(list(futures))
            for c in todo:
                if c["id"] not in results:  # a case finished on disk but not yet collected is done, not cut off
                    done = _done(c, cases_dir)
                    if done is not None:
                        results[c["id"]] = done
                results.setdefault(c["id"], {"status": "interrupted", "case_id": c["id"], "values": c["values"],
                                             "reason": "interrupted by the user before the case finished"})
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    if interrupted:
        _mark_interrupted(results, cases_dir)
    return results, interrupted


def _mark_interrupted(results, cases_dir):
    """A case cut off by Ctrl-C may still have written a summary while the workers were shutting down (a
    failure such as "ConnectionPool is closed"): on disk too it is interrupted, and runs again on resume."""
    from .results import _atomic_write

    for case_id, summary in results.items():
        if summary.get("status") != "interrupted":
            continue
        folder = Path(cases_dir) / case_id
        try:
            on_disk = json.loads((folder / "summary.json").read_text()).get("status")
        except (OSError, ValueError):
            continue
        if on_disk != "ok":
            _atomic_write(folder / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2) + "\n"))


def _case_progress(total, enabled):
    from flapfoil.progress import progress_bar

    return progress_bar(total, "sweep", "cases") if enabled else None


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
