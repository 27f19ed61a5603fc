"""One core per run: BLAS and OpenMP pools held to one thread while a co-simulation steps (flapfoil/threads.py)."""

import subprocess
import sys
from pathlib import Path

import pytest
from fmu_helpers import session_fmu_cache
from threadpoolctl import threadpool_info

from flapfoil.orchestrator.master import CoSimulation
from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_ss5_10p6kn.yaml"


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def _threads_seen(monkeypatch, env=None):
    seen = []
    original = CoSimulation.run

    def run(self, *args, **kwargs):
        seen.append({i["filepath"]: (i["user_api"], i["num_threads"]) for i in threadpool_info()})
        return original(self, *args, **kwargs)

    monkeypatch.setattr(CoSimulation, "run", run)
    for k, v in (env or {}).items():
        monkeypatch.setenv(k, v)
    run_scenario(load_scenario(PAPER, ["simulation.duration=25"]), write=False)
    return seen


def test_a_run_steps_on_one_blas_thread_and_gives_the_pools_back(monkeypatch):
    before = {i["filepath"]: i["num_threads"] for i in threadpool_info()}
    seen = _threads_seen(monkeypatch)
    # with the wing, and the bare hull: every BLAS and OpenMP library loaded (numpy's and SciPy's OpenBLAS)
    assert len(seen) == 2 and all(n == 1 for s in seen for _, n in s.values())
    after = {i["filepath"]: i["num_threads"] for i in threadpool_info()}
    assert {k: after[k] for k in before} == before  # the pools loaded before the run are given back


def test_flapfoil_threads_gives_a_run_more_and_a_bad_value_is_one_line(monkeypatch, tmp_path):
    seen = _threads_seen(monkeypatch, {"FLAPFOIL_THREADS": "2"})
    assert len(seen) == 2 and all(n == 2 for s in seen for api, n in s.values() if api == "blas")
    out = subprocess.run([sys.executable, "-m", "flapfoil.orchestrator.cli", "run", str(PAPER), "--out",
                          str(tmp_path / "out"), "--quiet", "--set", "simulation.duration=25"],
                         env={**__import__("os").environ, "FLAPFOIL_THREADS": "0"}, capture_output=True, text=True)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "FLAPFOIL_THREADS = '0': expected a whole number of threads >= 1" in out.stderr
