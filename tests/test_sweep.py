"""Sweeps on a local Dask cluster: the combined dataset, failures, resume, determinism in a worker."""

import json

import numpy as np
import pytest

from fmu_helpers import session_fmu_cache
import xarray as xr

from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import load_scenario
from flapfoil.orchestrator.sweep import run_sweep

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def test_four_case_sweep_on_two_workers_with_a_failing_case_and_resume(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"""
base: {SCENARIOS / 'paper_ss5_10p6kn.yaml'}
name: four
axes:
  controller.feathering: [0.25, 0.75]
  ship.speed_kn: [10.6, 16]       # 16 kn is above the database's speeds: those cases fail
set:
  simulation.duration: 40
  simulation.compare_without_wing: false
  output.plots: false
output: {tmp_path / 'out'}
""")
    ds, summaries, executed = run_sweep(sweep, workers=2, progress=False)
    assert executed == 4
    assert dict(ds.sizes) == {"controller__feathering": 2, "ship__speed_kn": 2}
    assert list(ds.controller__feathering.values) == [0.25, 0.75]
    ok = ds.sel(ship__speed_kn=10.6)
    failed = ds.sel(ship__speed_kn=16)
    assert list(ok.status.values) == ["ok", "ok"] and list(failed.status.values) == ["failed", "failed"]
    assert all("outside the speeds of the hydrodynamic database" in r for r in failed.reason.values)
    assert np.all(np.isfinite(ok.mean_thrust_N.values)) and np.all(np.isnan(failed.mean_thrust_N.values))
    # less feathering, more thrust (thrust ~ 1 - w)
    assert ok.mean_thrust_N.sel(controller__feathering=0.25) > ok.mean_thrust_N.sel(controller__feathering=0.75)
    back = xr.open_dataset(tmp_path / "out" / "sweep.nc")
    assert back.mean_thrust_N.shape == (2, 2)
    back.close()
    assert len((tmp_path / "out" / "sweep.csv").read_text().splitlines()) == 5
    # resume: the complete cases are not run again, the failed ones are (unless retry_failed is off)
    _, again, executed = run_sweep(sweep, workers=2, progress=False)
    assert executed == 2
    assert [s["case_id"] for s in again] == [s["case_id"] for s in summaries]
    assert [s["status"] for s in again] == [s["status"] for s in summaries]
    _, kept, executed = run_sweep(sweep, workers=2, progress=False, retry_failed=False)
    assert executed == 0 and [s["status"] for s in kept] == [s["status"] for s in summaries]
    # a case in a worker gives bit for bit the numbers of the same scenario run alone
    case = next(s for s in summaries if s["status"] == "ok")
    worker = xr.open_dataset(tmp_path / "out" / "cases" / case["case_id"] / "timeseries.nc")
    alone_scenario = load_scenario(SCENARIOS / "paper_ss5_10p6kn.yaml",
                                   [f"{k}={json.dumps(v)}" for k, v in {
                                       "simulation.duration": 40, "simulation.compare_without_wing": False,
                                       **case["values"]}.items()])
    alone = run_scenario(alone_scenario, write=False)[1]
    for v in ("heave", "pitch", "thrust", "theta"):
        np.testing.assert_array_equal(worker[v].values, alone[v].values)
    worker.close()


def sweep_file(tmp_path, axes, extra="", name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(f"base: {SCENARIOS / 'paper_ss5_10p6kn.yaml'}\nname: t\naxes:\n{axes}"
                    f"set:\n  simulation.duration: 120\n  simulation.compare_without_wing: false\n"
                    f"  output.plots: false\noutput: {tmp_path / 'out'}\n{extra}")
    return path


def test_sweep_png_marks_the_points_that_miss_cases(tmp_path):
    """Issue 17, line 12: a mean over the seeds that happened to succeed is not drawn as a whole point."""
    from flapfoil.orchestrator.plots import plot_sweep, sweep_lines
    from flapfoil.orchestrator.sweep import Sweep, collect

    sweep = Sweep(sweep_file(tmp_path, "  controller.feathering: [0.25, 0.75]\n  ship.speed_kn: [10.6]\n"
                                       "  sea.seed: [1, 2]\n"))
    thrust = {(0.25, 1): 9000.0, (0.25, 2): 9400.0, (0.75, 1): 4000.0}  # (0.75, seed 2) failed
    summaries = []
    for case in sweep.cases():
        key = (case["values"]["controller.feathering"], case["values"]["sea.seed"])
        ok = key in thrust
        summaries.append({"case_id": case["id"], "values": case["values"], "status": "ok" if ok else "failed",
                          **({"mean_thrust_N": thrust[key]} if ok else {"reason": "unit 'wing' ..."})})
    ds = collect(sweep, summaries)
    [(label, x, mean, missing, total)] = sweep_lines(ds, sweep, "mean_thrust_N")
    assert label == "ship.speed_kn = 10.6"
    assert list(x) == [0.25, 0.75] and list(missing) == [0, 1] and list(total) == [2, 2]
    assert list(mean) == [9200.0, 4000.0]
    plot_sweep(ds, sweep, tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 1000


def test_resume_keys_on_the_hull_database_content_and_reruns_failed_cases(tmp_path):
    """Issue 17, line 11: a database rebuilt under the same name makes its cases run again; failed ones rerun."""
    import shutil

    from flapfoil.models.hydrodynamic_database import default_database_path
    from flapfoil.orchestrator.sweep import Sweep, _done, case_digest

    db = tmp_path / "my_hull.nc"
    shutil.copy(default_database_path("paper_ship"), db)
    sweep = Sweep(sweep_file(tmp_path, "  controller.feathering: [0.25]\n",
                             name="s.yaml").parent / "s.yaml", [f"ship.hull={db}"])
    case = sweep.cases()[0]
    folder = tmp_path / "cases" / case["id"]
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"status": "ok", "mean_thrust_N": 1.0}))
    (folder / "case.json").write_text(json.dumps({**case, "case_digest": case_digest(case)}))
    assert _done(case, tmp_path / "cases")["mean_thrust_N"] == 1.0
    with open(db, "ab") as fh:  # "rebuilt": other content, same name
        fh.write(b"\0")
    assert _done(case, tmp_path / "cases") is None
    (folder / "summary.json").write_text(json.dumps({"status": "failed", "reason": "x"}))
    assert _done(case, tmp_path / "cases") is None
    assert _done(case, tmp_path / "cases", retry_failed=False)["status"] == "failed"


def test_sweep_set_overrides_the_base_and_the_format_is_documented(tmp_path):
    """Issue 17, line 13."""
    from flapfoil.orchestrator.sweep import SWEEP_KEYS, Sweep, SweepError

    path = sweep_file(tmp_path, "  controller.feathering: [0.25, 0.75]\n")
    sweep = Sweep(path, ["sea.hs=3", "simulation.duration=60"])
    for case in sweep.cases():
        s = load_scenario(case["base"], case["sets"])
        assert (s.sea.hs, s.simulation.duration, s.controller.feathering) == (3, 60, case["values"][
            "controller.feathering"])
    with pytest.raises(SweepError, match="'controller.feathering' is an axis of the sweep"):
        Sweep(path, ["controller.feathering=0.5"])
    doc = (SCENARIOS.parent / "docs" / "orchestrator.md").read_text()
    block = doc[doc.index("## Sweeps"):]
    assert all(f"\n{key}:" in block for key in SWEEP_KEYS)
    assert "--set" in block and "--no-retry-failed" in block


def test_ctrl_c_during_a_sweep_marks_the_unfinished_cases_interrupted_and_resume_runs_them(tmp_path):
    """Issue 17, line 11: interrupted is not failed, and no "ConnectionPool is closed" case is kept as done."""
    import os
    import signal
    import subprocess
    import sys
    import time

    path = sweep_file(tmp_path, "  controller.feathering: [0.0, 0.25, 0.5, 0.75]\n")
    from fmu_helpers import default_sigint

    proc = subprocess.Popen([sys.executable, "-m", "flapfoil.orchestrator.cli", "sweep", str(path), "--workers", "1",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ), preexec_fn=default_sigint)
    deadline = time.time() + 240
    # case.json is the last file a finished case writes (summary.json comes before it)
    while not list((tmp_path / "out" / "cases").glob("*/case.json")) and time.time() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, out + err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    # the last line says where the results are, interrupted or not
    assert out.strip().splitlines()[-1] == f"wrote sweep.nc, sweep.csv and sweep.png in {tmp_path / 'out'}/", out
    rows = (tmp_path / "out" / "sweep.csv").read_text().splitlines()[1:]
    statuses = [r.split(",")[2] for r in rows]
    assert "interrupted" in statuses and "ok" in statuses and "failed" not in statuses, rows
    for summary in (tmp_path / "out" / "cases").glob("*/summary.json"):
        assert "ConnectionPool" not in summary.read_text()
    _, summaries, executed = run_sweep(path, workers=1, progress=False)
    assert executed == statuses.count("interrupted")
    assert [s["status"] for s in summaries] == ["ok"] * 4
