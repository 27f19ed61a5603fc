"""Step-size study of the co-simulation: the default macro step against a step four times smaller,
and Gauss-Seidel against Jacobi coupling.

    python benchmarks/step_size_study.py [--scenario scenarios/paper_ss5_10p6kn.yaml] [--duration 10800]

Prints significant heave, significant pitch, mean thrust and RMS angle of attack for each run and
their relative differences from the run at h/4 (the reference).
"""

import argparse
import time

from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import load_scenario

KEYS = ("heave_significant_m", "pitch_significant_rad", "mean_thrust_N", "alpha_rms_rad")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="scenarios/paper_ss5_10p6kn.yaml")
    p.add_argument("--duration", type=float, default=10800.0)
    args = p.parse_args(argv)
    base = load_scenario(args.scenario, [f"simulation.duration={args.duration}", "simulation.compare_without_wing=false"])
    h = base.simulation.step
    runs = {}
    for label, step, algo in (("h/4 gauss-seidel", h / 4, "gauss-seidel"), ("h gauss-seidel", h, "gauss-seidel"),
                              ("h jacobi", h, "jacobi"), ("h/4 jacobi", h / 4, "jacobi")):
        s = base.model_copy(deep=True)
        s.simulation.step = step
        s.simulation.output_interval = max(base.simulation.output_interval, step)
        s.simulation.algorithm = algo
        t0 = time.perf_counter()
        runs[label] = run_scenario(s, write=False)[0]
        print(f"{label:<18} step {step:.4f} s  wall {time.perf_counter() - t0:6.1f} s", flush=True)
    ref = runs["h/4 gauss-seidel"]
    print(f"\n{base.name}, {args.duration:.0f} s simulated, default step h = {h} s; differences from h/4 Gauss-Seidel")
    print(f"{'run':<18}" + "".join(f"{k:>26}" for k in KEYS))
    for label, r in runs.items():
        print(f"{label:<18}" + "".join(f"{r[k]:>16.6g} ({100 * (r[k] / ref[k] - 1):+6.2f}%)" for k in KEYS))


if __name__ == "__main__":
    main()
