"""The propulsion's cost and its step: the figures of docs/propulsion.md.

    python benchmarks/propulsion.py wall [--repeat 2]       # 3-hour runs, interleaved with the paper's case
    python benchmarks/propulsion.py step [--duration 3600]  # propulsion.step 0.05 ... 1 s at constant power
    python benchmarks/propulsion.py nominal                 # the hull's nominal speed at constant power

``wall``: each scenario's whole `flapfoil run` (its run without the foils, the balance, the files) in a fresh
process, the paper's case and the two propulsion scenarios in turn, each also without its propulsion
(propulsion.mode=null: the same hull speed and sea as today's run), ``--repeat`` rounds; wall and CPU time
(user + system of the child), and each run's ratios within its round (the machine's load changes between
rounds, the ratio within a round less).
``step``: the constant-power scenario at several propulsion steps (the units' own communication step); the
mean speeds and brake powers with and without the foil, and their change against the 0.05 s run.
``nominal``: the constant-power scenario with the hull's linear seakeeping (ship.speed_kn) at the stored
speeds about the runs' mean speeds: how much the figures depend on that assumption.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
KEYS = ("mean_ship_speed_kn", "mean_ship_speed_without_foil_kn", "mean_brake_power_kW",
        "mean_brake_power_without_foil_kW", "speed_gain_at_same_power_kn", "brake_power_saving_at_same_speed_fraction")


def run(scenario, sets=(), out=None):
    """(summary, wall [s], CPU [s]) of `flapfoil run` in a child process."""
    out = out or tempfile.mkdtemp(prefix="flapfoil-bench-")
    cmd = [sys.executable, "-m", "flapfoil.orchestrator.cli", "run", str(SCENARIOS / f"{scenario}.yaml"), "--out",
           out, "--overwrite", "--quiet", "--set", "output.plots=false"]
    for s in sets:
        cmd += ["--set", s]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return json.loads((Path(out) / "summary.json").read_text()), wall, cpu


def wall(repeat):
    print("| round | scenario | wall [s] | CPU [s] | wall / paper case | wall / the same without propulsion |"
          "\n|---|---|---|---|---|---|")
    for r in range(1, repeat + 1):
        _, w0, c0 = run("paper_ss5_10p6kn")
        print(f"| {r} | paper_ss5_10p6kn | {w0:.1f} | {c0:.1f} | 1 | |", flush=True)
        for name in ("paper_ss5_constant_power", "paper_ss5_constant_speed"):
            _, wn, cn = run(name, ["propulsion.mode=null"])  # today's run of the same case: no propulsion
            print(f"| {r} | {name}, propulsion.mode=null | {wn:.1f} | {cn:.1f} | {wn / w0:.2f} | 1 |", flush=True)
            _, w, c = run(name)
            print(f"| {r} | {name} | {w:.1f} | {c:.1f} | {w / w0:.2f} | {w / wn:.2f} |", flush=True)


def _row(label, summary, reference=None):
    cells = []
    for k in KEYS:
        v = summary.get(k)
        if v is None:
            cells.append("–")
        elif reference is not None and reference.get(k) is not None:
            cells.append(f"{v:.4g} ({v - reference[k]:+.2g})")
        else:
            cells.append(f"{v:.4g}")
    return f"| {label} | " + " | ".join(cells) + " |"


def step(duration):
    print(f"constant power, {duration:g} s; in brackets the change against propulsion.step 0.05 s\n")
    print("| propulsion.step [s] | " + " | ".join(KEYS) + " |\n|---|" + "---|" * len(KEYS))
    reference = None
    for h in (0.05, 0.25, 0.5, 1.0):
        summary, w, _ = run("paper_ss5_constant_power", [f"simulation.duration={duration}", f"propulsion.step={h}"])
        print(_row(f"{h:g} ({w:.0f} s wall)", summary, reference), flush=True)
        reference = reference or summary


def nominal(duration):
    print(f"constant power, {duration:g} s: the hull's nominal speed ship.speed_kn (a stored speed)\n")
    print("| ship.speed_kn | " + " | ".join(KEYS) + " |\n|---|" + "---|" * len(KEYS))
    for kn in (10.6, 8.6102, 6.4576):
        summary, _, _ = run("paper_ss5_constant_power", [f"simulation.duration={duration}", f"ship.speed_kn={kn}"])
        print(_row(f"{kn:g}", summary), flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("wall", "step", "nominal"))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--duration", type=float, default=3600.0)
    a = ap.parse_args(argv)
    if a.what == "wall":
        wall(a.repeat)
    elif a.what == "step":
        step(a.duration)
    else:
        nominal(a.duration)


if __name__ == "__main__":
    main()
