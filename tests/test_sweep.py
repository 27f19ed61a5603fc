"""Sweeps on a local Dask cluster: the combined dataset, failures, resume, determinism in a worker."""

import json

import numpy as np
import pytest
import xarray as xr

from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import load_scenario
from flapfoil.orchestrator.sweep import run_sweep

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(tmp_path_factory.getbasetemp() / "flapfoil_cache"))


def test_four_case_sweep_on_two_workers_with_a_failing_case_and_resume(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"""
base: {SCENARIOS / 'paper_ss5_10p6kn.yaml'}
name: four
axes:
  controller.feathering: [0.25, 0.75]
  ship.speed_kn: [10.6, 11.3]     # 11.3 kn is not a database speed: those cases fail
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
    failed = ds.sel(ship__speed_kn=11.3)
    assert list(ok.status.values) == ["ok", "ok"] and list(failed.status.values) == ["failed", "failed"]
    assert all("not a speed of the hull's database" in r for r in failed.reason.values)
    assert np.all(np.isfinite(ok.mean_thrust_N.values)) and np.all(np.isnan(failed.mean_thrust_N.values))
    # less feathering, more thrust (thrust ~ 1 - w)
    assert ok.mean_thrust_N.sel(controller__feathering=0.25) > ok.mean_thrust_N.sel(controller__feathering=0.75)
    back = xr.open_dataset(tmp_path / "out" / "sweep.nc")
    assert back.mean_thrust_N.shape == (2, 2)
    back.close()
    assert len((tmp_path / "out" / "sweep.csv").read_text().splitlines()) == 5
    # resume: nothing to do
    _, again, executed = run_sweep(sweep, workers=2, progress=False)
    assert executed == 0
    assert [s["case_id"] for s in again] == [s["case_id"] for s in summaries]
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
