"""Ctrl-C during a sweep, many times: each run must mark the unfinished cases interrupted (on disk too) and
keep the finished ones ok (tests/test_sweep.py::test_ctrl_c_during_a_sweep...).

The race it guards: a case's summary.json is written before its case.json and before the client collects
its result; a Ctrl-C in that window used to mark a finished case interrupted, and a case cut off while the
workers shut down used to keep a "failed: ConnectionPool is closed" summary on disk.

    .venv/bin/python benchmarks/stress_sweep_interrupt.py [RUNS]
"""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST = "tests/test_sweep.py::test_ctrl_c_during_a_sweep_marks_the_unfinished_cases_interrupted_and_resume_runs_them"

if __name__ == "__main__":
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    failed = 0
    for i in range(runs):
        done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", TEST], cwd=ROOT,
                              capture_output=True, text=True)
        failed += done.returncode != 0
        print(f"run {i + 1}/{runs}: {'ok' if done.returncode == 0 else 'FAILED'}", flush=True)
    print(f"{runs - failed}/{runs} passed")
    sys.exit(1 if failed else 0)
