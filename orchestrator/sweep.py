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

Each case is the base scenario with its axis values set.  The client resolves
it and sends a worker its content (:func:`case_task`: the scenario, its digest,
the content hashes of the user's files it names -- hull database, FMUs -- which
travel once per worker in a :class:`UserFiles` plugin, and the client's
versions); the worker runs it (:func:`execute_case`) in scratch space of its
own and sends the results back as bytes, and the client writes them into
``cases/<case id>/`` (:func:`store_case`).  No worker reads or writes a path of
the client's disk, so the workers may be machines that share no disk with it
(docs/orchestrator.md, "Running on a cluster"); a worker of another flapfoil or
other FMU sources is refused before any case runs.  The case id is a hash of
its axis values, so an interrupted sweep resumes: a case whose folder holds a
complete summary with the same case digest (the scenario's digest and the
content hash of the hull database it uses) is not run again; a failed case
is run again unless ``retry_failed`` is off; a case whose worker is lost is
run again by Dask on another.  A case that fails (bad input or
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
import os
import time
from pathlib import Path

import numpy as np

from flapfoil.files import atomic_folder, atomic_write

from .balance import BALANCE_KEYS
from .results import old_name
from .scenario import (ScenarioError, _set_in, file_members, load_scenario, load_yaml, members_digest,
                       scenario_files, scenario_from_dict, with_files)

SUMMARY_FIELDS = ("mean_thrust_N", "mean_thrust_kp", "thrust_std_N", "thrust_max_N", "heave_significant_m",
                  "pitch_significant_rad", "alpha_rms_rad", "stall_time_fraction",
                  "alpha_beyond_naca0012_stall_fraction", "mean_actuator_power_W",
                  "heave_significant_without_foil_m", "pitch_significant_without_foil_rad", "wall_time_s",
                  "realtime_factor")
SUMMARY_FIELDS += BALANCE_KEYS  # the resistance balance and seakeeping criteria (results.py)
#: the ends of a case's effective_power_saving_range (the saving with each added-resistance method)
SAVING_BAND = ("effective_power_saving_min_over_methods", "effective_power_saving_max_over_methods")
SUMMARY_FIELDS += SAVING_BAND
SUMMARY_FIELDS += tuple(old_name(k) for k in SUMMARY_FIELDS if old_name(k) != k)  # the old names, one release


#: the keys of a sweep file (docs/orchestrator.md, "Sweeps")
SWEEP_KEYS = ("base", "name", "mode", "axes", "set", "output", "year")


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


def _ship_speeds(base, source):
    """An axis ``ship.speed_kn: ship``: the speeds the base scenario's ship file prepared (docs/own_ship.md)."""
    from flapfoil.models.ship import speeds_of

    from .scenario import load_ship_file

    scenario = load_scenario(base)
    if scenario.ship.file is None:
        raise SweepError(f"{source}: axis 'ship.speed_kn' = 'ship': the base scenario {base} names no ship file "
                         "(ship.file); expected a list of speeds or {start, stop, num}")
    return speeds_of(load_ship_file(scenario.ship.file))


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
        if "base" not in data or ("axes" in data) == ("year" in data):
            raise SweepError(f"{source}: expected keys 'base' (a scenario file) and either 'axes' or 'year' (the "
                             "annual fuel map's grid)")
        self.base = (self.path.parent / data["base"]).resolve()
        self.name = str(data.get("name", self.path.stem))
        self.mode = data.get("mode", "cartesian")
        if self.mode not in ("cartesian", "zip"):
            raise SweepError(f"{source}: key 'mode' = {self.mode!r}: expected cartesian or zip")
        self.year = None
        if "year" in data:  # the annual fuel map (orchestrator/benefit.py): its cells as a zip sweep's cases
            from .benefit import YearMap

            if data.get("mode") is not None:
                raise SweepError(f"{source}: key 'mode' = {self.mode!r}: a sweep with 'year' sets its own cases; "
                                 "expected no mode")
            try:
                self.year = YearMap(data["year"], load_scenario(self.base), source)
            except ScenarioError as err:
                raise SweepError(str(err)) from None
            self.mode, self.axes = "zip", self.year.axes()
        elif not isinstance(data["axes"], dict) or not data["axes"]:
            raise SweepError(f"{source}: key 'axes': expected a mapping of scenario keys to values")
        else:
            self.axes = {str(k): _ship_speeds(self.base, source) if (k, v) == ("ship.speed_kn", "ship")
                         else _values(k, v, source) for k, v in data["axes"].items()}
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
        return [make_case(self.base, dict(zip(keys, combo)), self._sets(dict(zip(keys, combo)))) for combo in combos]


def make_case(base, values, sets):
    """A case of the base scenario ``base`` with the ``--set`` items ``sets``: its id is a hash of its
    ``values`` (what varies between cases), so that a run of the same cases resumes."""
    digest = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:10]
    return {"id": digest, "values": values, "sets": list(sets), "base": str(base)}


def case_digest(case):
    """What a case's numbers depend on: its scenario's digest and the content of the hull database it
    uses (a database rebuilt under the same file name makes the case run again)."""
    from .fmu_cache import _data_hash

    scenario = load_scenario(case["base"], case["sets"])
    return f"{scenario.digest()}-{_data_hash('hull', (scenario.ship.hull,))}"


def versions():
    """What a worker must share with the client: flapfoil's version and the content hash of each FMU's sources
    (the code that runs inside the units).  Dask's own check covers the libraries, not the project."""
    from flapfoil import __version__
    from flapfoil.fmus.build import UNITS, source_hash

    return {"flapfoil": __version__, "fmus": {name: source_hash(spec) for name, spec in sorted(UNITS.items())}}


def describe_versions(v):
    return f"flapfoil {v['flapfoil']} (FMU sources {', '.join(f'{k} {h}' for k, h in v['fmus'].items())})"


class VersionMismatch(SweepError):
    pass


def _check_versions(theirs, where, ours=None):
    ours = ours or versions()
    if theirs != ours:
        raise VersionMismatch(f"{where} runs {describe_versions(theirs)}, this client {describe_versions(ours)}: "
                              "install the same flapfoil on every worker")


def case_task(case, user_files, records=None):
    """What travels to a worker for one case: the resolved scenario (content, not a path), the case digest,
    the content hashes of the user's files it names (shipped once per worker by :class:`UserFiles`) and the
    client's versions.  Nothing in it is a path on the client's disk that the worker would have to read."""
    scenario = load_scenario(case["base"], case["sets"])
    data = scenario.model_dump(mode="json")
    data["name"] = f"{Path(case['base']).stem}[{case['id']}]"
    files = {}
    for keys, path in scenario_files(data).items():
        members = file_members(keys, path)
        folder = members_digest(members)  # the folder's name on a worker: the same name, content, company
        user_files.setdefault(folder, [Path(path).name] + [m for m in members])
        files[keys] = (Path(path).name, folder)
    if records is not None:  # what the case's record says it ran: the scenario as the client has it
        records[case["id"]] = scenario_from_dict(data, str(case["base"])).to_yaml()
    for keys in files:  # the client's paths stay home
        _set_in(data, keys, files[keys][0])
    return {"id": case["id"], "values": case["values"], "scenario": data, "files": files,
            "case_digest": case_digest(case), "versions": versions()}


#: the most a case sends back (its files, held in the worker's and the client's memory until written): a 3-hour
#: case at the default 0.5-s output interval is about 5 MB (timeseries.nc 4.4 MB, plots 0.5 MB)
MAX_CASE_RESULT_BYTES = 512 << 20

#: the folder, under a Dask worker's local directory, that holds the user's files it was sent
USER_FILES = "flapfoil-user-files"


try:  # Dask is the sweep's optional dependency; without it _execute says how to install it
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:
    _WorkerPlugin = object


class UserFiles(_WorkerPlugin):
    """A Dask worker plugin carrying the user's files of a sweep (hull databases with their sections files,
    FMUs, system files) by content hash: each worker, also one that joins later, writes them once into its own
    local directory and checks their hash; a task finds them there by hash.  Registered with
    ``Client.register_plugin``."""

    def __init__(self, files):
        #: {folder (members_digest): [(name, bytes), ...]}: the file the scenario names first, then its company
        self.files = files
        self.name = "flapfoil-user-files-" + hashlib.sha256("".join(sorted(files)).encode()).hexdigest()[:12]

    @classmethod
    def from_paths(cls, user_files):
        return cls({folder: [(name, Path(p).read_bytes()) for name, p in entry[1:]]
                    for folder, entry in user_files.items()})

    def setup(self, worker):
        root = Path(worker.local_directory) / USER_FILES
        for digest, members in self.files.items():
            folder = root / digest
            if folder.is_dir():
                continue

            def fill(tmp, digest=digest, members=members):
                h = hashlib.sha256()
                for name, data in members:
                    (tmp / name).parent.mkdir(parents=True, exist_ok=True)
                    (tmp / name).write_bytes(data)
                    h.update(name.encode())
                    h.update(hashlib.sha256(data).hexdigest().encode())
                if h.hexdigest() != digest:
                    raise SweepError(f"{members[0][0]}: arrived with sha256 {h.hexdigest()}, sent {digest}")

            atomic_folder(folder, fill)  # another thread of this worker may get there first: its copy stays

    def teardown(self, worker):
        pass


def _local_files(task):
    """{key path: this worker's copy} of the task's user files (written by :class:`UserFiles`)."""
    if not task["files"]:
        return {}
    from dask.distributed import get_worker

    root = Path(get_worker().local_directory) / USER_FILES
    paths = {}
    for keys, (name, digest) in task["files"].items():
        path = root / digest / name
        if not path.exists():
            raise SweepError(f"{name} (sha256 {digest[:12]}): not on this worker; the sweep ships it with "
                             "its UserFiles plugin")
        paths[keys] = path
    return paths


def execute_case(task):
    """Run one case in a Dask worker (the user's files it names come from the worker's :class:`UserFiles`;
    a case that names none runs anywhere): returns (summary, {file name: bytes}); never raises for the case's
    own failure.  The results are rendered in a scratch folder of this machine and go
    back whole, so the client's ``--out`` is the only place they are written."""
    t0 = time.perf_counter()
    try:
        _check_versions(task["versions"], f"worker {_worker_address()}")
        from .run import render_results, run_scenario

        scenario = scenario_from_dict(with_files(task["scenario"], _local_files(task)), f"case {task['id']}")
        summary, dataset, _, arm = run_scenario(scenario, progress=False, source=f"case {task['id']}", write=False,
                                                with_wing_arm=True)
        files = render_results(dataset, summary, plots=scenario.output.plots, wing_arm=arm)
        size = sum(map(len, files.values()))
        if size > MAX_CASE_RESULT_BYTES:
            raise SweepError(f"its results are {size / 2**20:.0f} MB, more than the {MAX_CASE_RESULT_BYTES >> 20} MB "
                             "a worker returns; expected a longer simulation.output_interval or a shorter duration")
    except Exception as err:  # recorded, not raised: one failed case must not stop the sweep
        summary = {"status": "failed", "reason": f"{type(err).__name__}: {err}",
                   "wall_time_s": time.perf_counter() - t0}
        files = {}
    return summary, files


def _worker_address():
    try:
        from dask.distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "(this process)"


def store_case(task, cases_dir, summary, files, record=None):
    """Write a case's results into the client's case folder (each file atomically, summary.json and then
    case.json last: a folder with both is a finished case); returns the summary with the case's keys.
    record: the scenario as the client has it (YAML), written into timeseries.nc in place of the worker's
    (which names the worker's copies of the user's files)."""

    def series(path, data):
        path.write_bytes(data)
        if record is not None:
            import netCDF4

            with netCDF4.Dataset(path, "a") as nc:
                nc.setncattr("scenario", record)

    out = Path(cases_dir) / task["id"]
    out.mkdir(parents=True, exist_ok=True)
    if summary.get("status") == "failed" or "summary.json" not in files:
        atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(
            {**summary, "case": {k: task[k] for k in ("id", "values")}}, indent=2) + "\n"))
    else:
        for name, data in files.items():
            if name == "timeseries.nc":
                atomic_write(out / name, lambda p, data=data: series(p, data))
            elif name != "summary.json":
                atomic_write(out / name, lambda p, data=data: p.write_bytes(data))
        atomic_write(out / "summary.json", lambda p: p.write_bytes(files["summary.json"]))
        atomic_write(out / "case.json", lambda p: p.write_text(json.dumps(
            {"id": task["id"], "values": task["values"], "case_digest": task["case_digest"],
             "scenario": task["scenario"]}, indent=2) + "\n"))
    summary = dict(summary)
    summary["case_id"] = task["id"]
    summary["values"] = task["values"]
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
    ordered, executed, interrupted = run_cases(sweep.cases(), out / "cases", workers, scheduler, progress,
                                               retry_failed)
    dataset = collect(sweep, ordered)
    write_sweep(out, dataset, ordered, sweep)
    if interrupted:
        raise SweepInterrupted(dataset, ordered, executed)
    return dataset, ordered, executed


def run_cases(cases, cases_dir, workers=None, scheduler=None, progress=True, retry_failed=True, label="sweep"):
    """Run the cases (:func:`make_case`) not yet done in ``cases_dir`` on Dask; returns (their summaries in
    the cases' order, the number executed, whether Ctrl-C stopped it).  What a sweep and a voyage share."""
    cases_dir = Path(cases_dir)
    cases_dir.mkdir(parents=True, exist_ok=True)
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
        if not scheduler:  # the local workers share this machine's FMU cache; a cluster's build their own
            _prebuild_fmus(todo)
        results, interrupted = _execute(todo, cases_dir, workers, scheduler, progress, label)
        summaries.update(results)
    return [summaries[c["id"]] for c in cases], len(todo), interrupted


def _prebuild_fmus(cases):
    """Build every FMU the cases' systems need once here, so that the workers find them in the cache rather
    than building them in parallel: each unit's FMU as its kind gets it for the run."""
    from . import kinds
    from .master import CoSimulation
    from .scenario import check_against_hull

    done = set()
    for case in cases:
        try:
            scenario = load_scenario(case["base"], case["sets"])
            sim = CoSimulation(scenario, check_against_hull(scenario))
            units = list(sim.system.units.values())
        except (ScenarioError, ValueError):
            continue  # that case fails on its own, with its message
        for unit in units:
            kind = kinds.kind_of(unit)
            key = (kind.name, scenario.ship.hull, scenario.ship.speed)
            if kind.fmu_spec is None or key in done:
                continue
            done.add(key)
            try:
                kind.fmu(unit, sim, f"unit {unit.name!r}")
            except Exception:
                pass  # likewise: a unit whose FMU does not build is that case's error, reported with it


def _execute(todo, cases_dir, workers, scheduler, progress, label="sweep"):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("sweeps run on Dask: pip install 'flapfoil[dask]' (dask[distributed])") from None

    results = {}
    tasks, user_files, records = {}, {}, {}
    for c in todo:  # read here, on the client: the workers get content, never a path of this machine
        try:
            tasks[c["id"]] = case_task(c, user_files, records)
        except Exception as err:
            task = {"id": c["id"], "values": c["values"], "case_digest": None}
            results[c["id"]] = store_case(task, cases_dir, {"status": "failed",
                                                            "reason": f"{type(err).__name__}: {err}"}, {})
    plugin = UserFiles.from_paths(user_files) if user_files else None  # read here too, once
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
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
    interrupted = False
    bar = _case_progress(len(todo), progress, label)
    try:
        check_worker_versions(client)
        if plugin is not None:
            client.register_plugin(plugin)
        futures = {client.submit(execute_case, t, key=f"case-{t['id']}", pure=False): t for t in tasks.values()}
        try:
            for fut in as_completed(futures):
                t = futures[fut]
                try:
                    summary, files = fut.result()
                except Exception as err:  # the worker itself died
                    summary, files = {"status": "failed", "reason": f"worker: {type(err).__name__}: {err}"}, {}
                results[t["id"]] = store_case(t, cases_dir, summary, files, records.get(t["id"]))
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:
            interrupted = True
            for fut, t in futures.items():  # finished but not yet collected: keep it
                if t["id"] not in results and fut.status == "finished":
                    try:
                        results[t["id"]] = store_case(t, cases_dir, *fut.result(timeout=5), records.get(t["id"]))
                    except Exception:
                        pass
            client.cancel(list(futures))
            for c in todo:
                results.setdefault(c["id"], {"status": "interrupted", "case_id": c["id"], "values": c["values"],
                                             "reason": "interrupted by the user before the case finished"})
    finally:
        if bar is not None:
            bar.close()
        if plugin is not None and scheduler:  # a cluster outlives the sweep: its files go with it
            try:
                client.unregister_worker_plugin(plugin.name)
            except Exception:
                pass
        client.close()
        if cluster is not None:
            cluster.close()
    if interrupted:
        _mark_interrupted(results, cases_dir)
    return results, interrupted


def check_worker_versions(client, ours=None):
    """Refuse, in one line and before any case runs, a worker whose flapfoil or FMU sources differ from
    the client's (a worker that joins later is checked by each of its tasks)."""
    ours = ours or versions()
    for address, theirs in sorted(client.run(versions, on_error="return").items()):
        if isinstance(theirs, BaseException):  # no flapfoil there, or one without this check
            raise VersionMismatch(f"worker {address} cannot report its flapfoil ({type(theirs).__name__}: {theirs}); "
                                  f"this client runs {describe_versions(ours)}: install the same flapfoil on every "
                                  "worker")
        _check_versions(theirs, f"worker {address}", ours)


def _mark_interrupted(results, cases_dir):
    """A case cut off by Ctrl-C may still have written a summary while the workers were shutting down (a
    failure such as "ConnectionPool is closed"): on disk too it is interrupted, and runs again on resume."""

    for case_id, summary in results.items():
        if summary.get("status") != "interrupted":
            continue
        folder = Path(cases_dir) / case_id
        try:
            on_disk = json.loads((folder / "summary.json").read_text()).get("status")
        except (OSError, ValueError):
            continue
        if on_disk != "ok":
            atomic_write(folder / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2) + "\n"))


def _case_progress(total, enabled, label="sweep"):
    from flapfoil.progress import progress_bar

    return progress_bar(total, label, "cases") if enabled else None


def _coord_name(key):
    return key.replace(".", "__")


def collect(sweep: Sweep, summaries):
    """One xarray Dataset: swept keys as dimensions (cartesian) or a ``case`` dimension (zip)."""
    import xarray as xr

    keys = list(sweep.axes)
    for s in summaries:  # the saving's range over the methods as two numbers a map can draw
        band = s.get("effective_power_saving_range")
        if isinstance(band, list) and len(band) == 2:
            s.update(zip(SAVING_BAND, band))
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

    out = Path(out)
    atomic_write(out / "sweep.nc", lambda p: ds.to_netcdf(p))
    keys = list(sweep.axes)
    for s in summaries:  # the saving's range over the methods as two numbers a map can draw
        band = s.get("effective_power_saving_range")
        if isinstance(band, list) and len(band) == 2:
            s.update(zip(SAVING_BAND, band))
    fields = [f for f in SUMMARY_FIELDS if f in ds]
    lines = [",".join(["case_id"] + keys + ["status"] + fields)]
    for s in summaries:
        row = [s["case_id"]] + [json.dumps(s["values"][k]) for k in keys] + [s.get("status", "failed")]
        row += ["" if not isinstance(s.get(f), (int, float)) else f"{s[f]:.6g}" for f in fields]
        lines.append(",".join(row))
    atomic_write(out / "sweep.csv", lambda p: p.write_text("\n".join(lines) + "\n"))
    if any(s.get("status") == "ok" for s in summaries) and "mean_thrust_N" in ds:
        from .plots import plot_sweep

        atomic_write(out / "sweep.png", lambda p: plot_sweep(ds, sweep, p))
    from .benefit import applies, write_benefit

    if applies(ds):
        write_benefit(out, ds, sweep)
    if getattr(sweep, "year", None) is not None:
        from .benefit import write_fuel_map

        write_fuel_map(out, summaries, sweep)
