"""Stress of the run lifecycle: many short `flapfoil run`s, each in its own process, counted by exit status.

    python benchmarks/stress_lifecycle.py --runs 300 --mode normal
    python benchmarks/stress_lifecycle.py --runs 300 --mode failing

A crash at interpreter exit (heap corruption: glibc's "corrupted double-linked list", exit 134; a
segfault, exit 139) shows only in a fresh process, and only now and then, so every run is a new
``python -X faulthandler -m flapfoil.orchestrator.cli run ...`` and nothing is reused but the FMU cache.

* ``normal``: 60-s runs cycling through a calm sea, small waves and the paper's sea, with the wing
  and the bare-hull comparison, results and plots written (exit 0 expected);
* ``failing``: 30-s runs with a pythonfmu controller FMU that fails fatally at t = 10 s, by raising
  or by returning NaN in turn (exit 1 expected: a failed run, with its partial results).

Any other exit status is a failure of the stress test: its stderr (faulthandler's dump for a crash)
is kept in ``OUT/crashes/``.  ``--env KEY=VALUE`` adds to the runs' environment (e.g.
``MALLOC_CHECK_=3`` or ``PYTHONMALLOC=debug`` to make heap damage show sooner).
"""

from __future__ import annotations

import argparse
import collections
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"

NORMAL_SEAS = (("calm", ["sea.kind=calm"]), ("small_waves", ["sea.hs=0.5"]), ("paper_sea", []))


def failing_fmus(folder: Path):
    """Two pythonfmu controllers (the test suite's): one raises at t = 10 s (fmi2DoStep returns fatal), one
    outputs NaN from then on."""
    sys.path.insert(0, str(REPO / "tests"))
    from fmu_helpers import controller_fmu

    out = []
    for name, action in (("RaisingController", 'raise RuntimeError("actuator jammed")'),
                         ("NaNController", 'self.theta = float("nan")')):
        (folder / name).mkdir(parents=True, exist_ok=True)
        out.append((name, Path(controller_fmu(folder / name, name.lower(), 10.0, action))))
    return out


def cases(mode, work: Path, duration):
    """Endless cycle of (label, scenario file, --set arguments, expected exit status)."""
    if mode == "normal":
        variants = [(label, SCENARIOS / "paper_ss5_10p6kn.yaml", sets, 0) for label, sets in NORMAL_SEAS]
        common = [f"simulation.duration={duration}"]
    else:
        variants = []
        for name, fmu in failing_fmus(work):
            path = work / f"{name}.yaml"
            path.write_text(f"extends: {SCENARIOS / 'paper_ss5_10p6kn.yaml'}\n"
                            f"controller:\n  fmu:\n    path: {fmu}\n    variables:\n      theta: theta\n")
            variants.append((name, path, [], 1))
        common = [f"simulation.duration={min(duration, 30.0)}"]
    k = 0
    while True:
        label, path, sets, expected = variants[k % len(variants)]
        yield label, path, [a for s in common + sets for a in ("--set", s)], expected
        k += 1


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=300)
    p.add_argument("--mode", choices=["normal", "failing"], default="normal")
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run")
    p.add_argument("--out", default=None, help="folder for the runs and the crash logs (default: a temporary one)")
    p.add_argument("--env", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--python", default=sys.executable)
    args = p.parse_args(argv)
    work = Path(args.out or tempfile.mkdtemp(prefix="flapfoil_stress_"))
    (work / "crashes").mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.update(kv.split("=", 1) for kv in args.env)
    counts = collections.Counter()
    bad = []
    t0 = time.perf_counter()
    gen = cases(args.mode, work, args.duration)
    print(f"stress {args.mode}: {args.runs} runs of {args.duration:g} s, each its own process; logs in {work}",
          flush=True)
    for i in range(args.runs):
        label, path, sets, expected = next(gen)
        out = work / "run"
        shutil.rmtree(out, ignore_errors=True)
        cmd = [args.python, "-X", "faulthandler", "-m", "flapfoil.orchestrator.cli", "run", str(path),
               "--out", str(out), "--quiet"] + sets
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, errors="replace")
        rc = proc.returncode
        counts[rc] += 1
        if rc != expected:
            log = work / "crashes" / f"run{i:04d}_{label}_rc{rc}.txt"
            log.write_text(" ".join(cmd) + "\n--- stdout\n" + proc.stdout + "\n--- stderr\n" + proc.stderr)
            bad.append((i, label, rc, log))
            print(f"  run {i}: {label}: exit {rc} (expected {expected}), log {log}", flush=True)
        if (i + 1) % 25 == 0:
            print(f"  {i + 1} runs, {len(bad)} unexpected, {time.perf_counter() - t0:.0f} s", flush=True)
    shutil.rmtree(work / "run", ignore_errors=True)
    wall = time.perf_counter() - t0
    tally = ", ".join(f"exit {rc}: {n}" for rc, n in sorted(counts.items()))
    print(f"stress {args.mode}: {args.runs} runs in {wall:.0f} s ({wall / args.runs:.1f} s a run): {tally}; "
          f"{len(bad)} unexpected")
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
