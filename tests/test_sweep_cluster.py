"""Sweeps on a cluster that shares no disk with the client: what travels (content, not paths), the user's
files shipped once per worker by content hash, the results written by the client only, versions checked."""

import json
import os
import pickle
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import session_fmu_cache

from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import load_scenario
from flapfoil.orchestrator.sweep import Sweep, SweepError, case_task, check_worker_versions, run_sweep, versions

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "models" / "data"


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def client_files(folder):
    """A user's sweep as it lies on the client: its own base scenario, its own hull database (a copy of the
    paper ship's under another name, with the sections file beside it) and the sweep file."""
    folder.mkdir(parents=True)
    shutil.copy(DATA / "paper_ship_hydrodynamics.nc", folder / "my_ship_hydrodynamics.nc")
    shutil.copy(DATA / "paper_ship_sections.nc", folder / "my_ship_sections.nc")
    base = (ROOT / "scenarios" / "paper_ss5_10p6kn.yaml").read_text().replace("hull: paper_ship",
                                                                            "hull: my_ship_hydrodynamics.nc")
    assert "my_ship_hydrodynamics.nc" in base and "extends" not in base
    (folder / "base.yaml").write_text(base)
    (folder / "sweep.yaml").write_text("""
base: base.yaml
name: apart
axes:
  controller.feathering: [0.25, 0.75]
set:
  simulation.duration: 30
""")
    return folder / "sweep.yaml"


def test_a_task_carries_content_and_hashes_never_a_path_of_the_client(tmp_path):
    sweep = Sweep(client_files(tmp_path / "client"))
    files = {}
    tasks = [case_task(c, files) for c in sweep.cases()]
    assert str(tmp_path) not in pickle.dumps(tasks).decode("latin-1")
    (folder,) = files  # both cases name the same database: shipped once
    assert files[folder][0] == "my_ship_hydrodynamics.nc"  # the name sets the hull's data set name: kept
    assert [name for name, _ in files[folder][1:]] == ["my_ship_hydrodynamics.nc", "my_ship_sections.nc"]
    assert tasks[0]["files"][("ship", "hull")] == ("my_ship_hydrodynamics.nc", folder)
    # the same content under another name is another folder (the name is the hull's data set name)
    shutil.copy(tmp_path / "client" / "my_ship_hydrodynamics.nc", tmp_path / "client" / "other_hydrodynamics.nc")
    other = Sweep(tmp_path / "client" / "sweep.yaml", ["ship.hull=other_hydrodynamics.nc"]).cases()[0]
    other["sets"] = [s.replace("other_hydrodynamics.nc", str(tmp_path / "client" / "other_hydrodynamics.nc"))
                     for s in other["sets"]]
    assert case_task(other, files)["files"][("ship", "hull")][1] != folder and len(files) == 2
    assert tasks[0]["scenario"]["controller"]["feathering"] == 0.25 and tasks[0]["versions"] == versions()


def test_a_worker_of_another_version_is_refused_in_one_line_before_any_case():
    from dask.distributed import Client, LocalCluster

    ours = versions()
    other = {**ours, "flapfoil": ours["flapfoil"] + ".dev1"}
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster, Client(cluster) as client:
        check_worker_versions(client, ours)  # the same: fine
        with pytest.raises(SweepError) as err:
            check_worker_versions(client, other)
    text = str(err.value)
    assert "\n" not in text and f"flapfoil {ours['flapfoil']} (" in text and f"flapfoil {other['flapfoil']} (" in text


def _wait_for(path, proc, what, timeout=60):
    deadline = time.time() + timeout
    while not path.exists():
        if proc.poll() is not None or time.time() > deadline:
            raise RuntimeError(f"{what} did not start (exit {proc.poll()}); its log is beside {path}")
        time.sleep(0.2)


def _can_hide_folders():
    """A private mount namespace (root, or user namespaces) to give the worker a disk without the client's files."""
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", "mount -t tmpfs tmpfs /mnt"],
                           capture_output=True)
    return probe.returncode == 0


def test_a_sweep_on_a_worker_that_shares_no_disk_with_the_client(tmp_path):
    """A scheduler on the loopback and one worker whose view of the disk has the client's folder emptied (a
    tmpfs mounted over it in its own mount namespace; elsewhere: its own working folder, HOME and FMU cache
    and the client's files removed once the tasks are built).  Every case comes back ok with its time series,
    plots and summary in the client's --out; the base scenario and the user's hull database were never read
    from the worker's disk (they are not there)."""
    client = tmp_path / "client"
    sweep = client_files(client)
    work = tmp_path / "worker"
    for sub in ("home", "cache", "local", "cwd"):
        (work / sub).mkdir(parents=True)
    (work / "tmp").mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("FLAPFOIL_", "DASK_"))}
    env.update(HOME=str(work / "home"), FLAPFOIL_CACHE=str(work / "cache"), PYTHONUNBUFFERED="1",
               TMPDIR=str(work / "tmp"))
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                                 cwd=work / "cwd", env=env, stdout=open(tmp_path / "scheduler.log", "w"),
                                 stderr=subprocess.STDOUT)
    worker, hidden, away = None, True, tmp_path / "away"
    try:
        _wait_for(scheduler_file, scheduler, "the Dask scheduler")
        address = json.loads(scheduler_file.read_text())["address"]
        command = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                   "--nworkers", "1", "--local-directory", str(work / "local"), "--no-dashboard"]
        hidden = _can_hide_folders()
        if hidden:
            command = ["unshare", "-m", "--propagation", "private", "sh", "-c",
                       f"mount -t tmpfs tmpfs '{client}' && exec " + " ".join(f"'{a}'" for a in command)]
        worker = subprocess.Popen(command, cwd=work / "cwd", env=env, stdout=open(tmp_path / "worker.log", "w"),
                                  stderr=subprocess.STDOUT)
        from dask.distributed import Client

        with Client(address, timeout=60) as c:
            c.wait_for_workers(1, timeout=120)
        if not hidden:
            # no namespace here: the tasks and the user's files are read before the workers are asked for
            # their versions, so the client's files can go then, for the whole of the cases' run
            import flapfoil.orchestrator.sweep as sweep_module

            check = sweep_module.check_worker_versions

            def check_then_remove(*args, **kwargs):
                away.mkdir()
                for name in ("base.yaml", "sweep.yaml", "my_ship_hydrodynamics.nc", "my_ship_sections.nc"):
                    (client / name).rename(away / name)
                return check(*args, **kwargs)

            sweep_module.check_worker_versions = check_then_remove
        ds, summaries, executed = run_sweep(sweep, scheduler=address, progress=False, out_dir=client / "out")
    finally:
        if not hidden:
            import flapfoil.orchestrator.sweep as sweep_module

            sweep_module.check_worker_versions = check_worker_versions
        if away.exists():
            for f in away.iterdir():
                f.rename(client / f.name)
        for proc in (worker, scheduler):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
    assert executed == 2
    assert [s["status"] for s in summaries] == ["ok", "ok"], [s.get("reason") for s in summaries]
    for s in summaries:
        folder = client / "out" / "cases" / s["case_id"]
        assert {"timeseries.nc", "summary.json", "case.json", "timeseries.png"} <= {p.name for p in folder.iterdir()}
        on_disk = json.loads((folder / "summary.json").read_text())
        assert on_disk["mean_thrust_N"] == s["mean_thrust_N"] and on_disk["status"] == "ok"
    # the worker built its own FMUs (the user's hull among them) in its own cache, rendered the results in its
    # scratch space (TMPDIR) and kept none of them
    assert any((work / "cache" / "fmus").glob("hull-*/Hull.fmu"))
    assert not list(work.rglob("timeseries.nc")) and not list((work / "tmp").rglob("flapfoil-case-*"))
    # the numbers are the case's, as a run here gives them (another process: within rounding)
    first = summaries[0]
    here = run_scenario(load_scenario(client / "base.yaml", ["simulation.duration=30",
                                                             f"controller.feathering={first['values']['controller.feathering']}"]),
                        write=False)[0]
    assert first["mean_thrust_N"] == pytest.approx(here["mean_thrust_N"], rel=1e-9)
    assert first["scenario_digest"] == here["scenario_digest"]
    # and the record names the user's file as the client has it, not the worker's copy
    import xarray as xr

    with xr.open_dataset(client / "out" / "cases" / first["case_id"] / "timeseries.nc") as ts:
        assert str(client / "my_ship_hydrodynamics.nc") in ts.attrs["scenario"]
        assert str(work) not in ts.attrs["scenario"]
    assert np.isfinite(ds.mean_thrust_N.values).all()
