"""Recorded numbers of every shipped scenario, checked on any machine within a stated tolerance.

A baseline is not a hash of raw doubles: numpy and OpenBLAS take other code paths on other processors
(AVX2 or AVX-512 kernels, FMA or not, another summation order), so the same code gives results that differ
in the last bits from one CPU to another.  What is recorded, for each recorded column of a scenario's first
``duration_s`` seconds (and of its run without the wing): its scale max|x|, mean, RMS, minimum, maximum and
its value at ``SAMPLES`` evenly spaced times.  Two runs agree when every one of these differs by at most
``RELATIVE_TOLERANCE`` x the column's scale.

The tolerance comes from the numerics, measured (docs/orchestrator.md, "Baselines on every CPU"):
``benchmarks/perturbation.py`` perturbs each stage's input by a relative 1e-15 ... 1e-13 and finds one stage
that amplifies rounding a million-fold, the vector fitting of the radiation memory (its poles are defined to
~1e-8 only).  That fit is now read from the committed fits (models/radiation_fit.py), so no machine refits
the committed databases; every later stage amplifies by at most ~60.  The same runs with numpy off its
SIMD kernels and OpenBLAS on other kernels, with the FMUs rebuilt, differ from this machine's by at most
``MEASURED_CROSS_PATH`` of a column's scale.  ``RELATIVE_TOLERANCE`` is set above both with the margins
stated beside it, and far below what a physical change moves (a lift slope or a damping changed by 1e-6, a
sea component's phase by 1e-6 rad: tests/test_system.py shows each fails).

Each case also records its intermediate products (``intermediates``: the fit inputs' digest and whether a
committed fit holds them, the fit's poles, the discretised matrices' norms, the first samples of the
excitation), so that a failure names the first stage that differs (:func:`first_stage_that_differs`).

    python tests/scenario_baselines.py --record            # rewrite the baselines from the current code
    python tests/scenario_baselines.py --check [NAME ...]  # compare, print the largest difference per case
    python tests/scenario_baselines.py --check --kernel-switch   # the same, numpy off its SIMD kernels
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
BASELINES = ROOT / "tests" / "data" / "scenario_baselines.json"
SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.yaml") if not p.name.startswith(("sweep", "two_foils", "example_voyage")))
ALGORITHMS = {"gs": "gauss-seidel", "jacobi": "jacobi"}
SAMPLES = 21
#: the largest difference / scale measured between this machine's default path and its other kernel paths
#: (numpy's SIMD off, OpenBLAS Prescott or Haswell, FMUs rebuilt): vertical_foil_beam_sea, 2026-12-21
MEASURED_CROSS_PATH = 1.06e-13
#: the largest statistic's move / scale when one stage after the fit has its inputs perturbed by 1e-13
#: relative (benchmarks/perturbation.py, paper_ss5_10p6kn: the discretised step matrices, amplification 56)
MEASURED_DOWNSTREAM_AT_1E13 = 5.6e-12
#: |difference| / max|x| allowed on every recorded statistic of a column: ~940 x MEASURED_CROSS_PATH and 18 x
#: MEASURED_DOWNSTREAM_AT_1E13 (a stage's input off by 1e-13, a hundred-odd ulps, still passes), and 1/3000
#: of the smallest of the physical changes tests/test_system.py makes (3.4e-7 of the scale)
RELATIVE_TOLERANCE = 1e-10
#: a stage's intermediate product differs when its relative difference exceeds this (rounding is ~1e-15)
STAGE_TOLERANCE = 1e-12
RECORD_NOTE = ("Statistics of every recorded column (and the bare-hull run's) over the first 20 s of each shipped "
               "scenario, Gauss-Seidel and Jacobi: scale max|x|, mean, RMS, min, max and 21 evenly spaced samples; "
               "and each scenario's intermediate products (fit inputs, fit poles, discretised norms, excitation "
               "samples). Checked within tests/scenario_baselines.py RELATIVE_TOLERANCE of each column's scale on "
               "any machine (docs/orchestrator.md, 'Recorded numbers on any machine'). Regenerate only when a "
               "change moves the numbers on purpose: python tests/scenario_baselines.py --record.")
MEASURED = {"what": "largest |difference| / max|x| over every statistic of every case, this machine's default "
                    "path against its other kernel paths after the radiation fits were committed (numpy SIMD off, "
                    "OpenBLAS Haswell or Prescott, FMUs rebuilt in an empty cache)",
            "largest_relative_difference": MEASURED_CROSS_PATH,
            "perturbation_downstream_of_the_fit_at_1e-13": MEASURED_DOWNSTREAM_AT_1E13,
            "tolerance": RELATIVE_TOLERANCE}


def run_columns(name, algorithm, duration):
    """Every recorded column of a shipped scenario's run over ``duration`` s, and of its bare-hull run."""
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

    # every macro step recorded (output_interval = step): the baselines see each step the units take
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", [f"simulation.duration={duration}",
                                                          f"simulation.algorithm={ALGORITHMS[algorithm]}"])
    scenario = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(
        update={"output_interval": scenario.simulation.step})})
    sim = CoSimulation(scenario, check_against_hull(scenario))
    record = sim.run()
    if record.failed:
        raise RuntimeError(f"{name} ({algorithm}): {record.failed}")
    columns = dict(record.columns)
    if scenario.wing.enabled:
        bare = sim.run(with_wing=False, duration=record.time[-1])
        columns.update({"bare." + k: v for k, v in bare.columns.items()})
    columns["time"] = record.time
    return columns


def intermediates(name):
    """What a shipped scenario's run is made from, stage by stage: {stage: numbers} (module docstring)."""
    from flapfoil.models.radiation_fit import committed_fits, fit_hull, fit_lateral
    from flapfoil.models.hull_time_domain import CumminsModel, TimeDomainHull
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.sea import sea_components
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    db = check_against_hull(scenario)
    sim = CoSimulation(scenario, db)
    speed = db.stored_speed(sim.speed) or sim.speed
    fit = fit_hull(db, speed)
    out = {"fit_inputs": {"committed": bool(fit.report.get("committed_fit")),
                          "digest": fit.report.get("inputs_digest", "")},
           "fit_poles": sorted(abs(p) for e in fit.entries.values() for p in e.poles)}
    if scenario.ship.lateral:
        from flapfoil.models.lateral_hydrodynamics import load_lateral_database
        from flapfoil.orchestrator.fmu_cache import lateral_database_path

        lateral = fit_lateral(load_lateral_database(lateral_database_path(db.hull_name)), speed)
        out["fit_inputs"]["lateral_committed"] = bool(lateral.report.get("committed_fit"))
        out["fit_poles"] += sorted(abs(p) for e in lateral.entries.values() for p in e.poles)
    model = CumminsModel(fit.to_dict())
    out["discretised_norms"] = [float(np.linalg.norm(m)) for m in model.discretise(scenario.simulation.step)]
    hull = TimeDomainHull(model, sea_components(scenario, sim.length))
    h = scenario.simulation.step
    out["excitation_samples"] = [float(v) for k in range(SAMPLES) for v in hull.excitation_force(k * h)]
    return out


def first_stage_that_differs(computed, recorded):
    """(stage, relative difference) of the first stage whose product differs beyond STAGE_TOLERANCE, or None;
    the fit inputs differ when a committed fit was used on one side and not on the other."""
    if computed["fit_inputs"] != recorded["fit_inputs"]:
        return "fit_inputs", f"recorded {recorded['fit_inputs']}, computed {computed['fit_inputs']}"
    for stage in ("fit_poles", "discretised_norms", "excitation_samples"):
        a, b = np.asarray(recorded[stage], dtype=float), np.asarray(computed[stage], dtype=float)
        if a.shape != b.shape:
            return stage, f"{a.size} recorded values, {b.size} computed"
        # each number against itself: the norms and samples span orders of magnitude
        scale = np.maximum(np.abs(a), np.abs(b))
        rel = float(np.max(np.abs(a - b) / np.where(scale > 0, scale, 1.0), initial=0.0))
        if rel > STAGE_TOLERANCE:
            return stage, rel
    return None


def statistics(columns):
    """{column: {scale, mean, rms, min, max, samples}}; floats written at full precision (repr)."""
    out = {}
    for k in sorted(columns):
        x = np.asarray(columns[k], dtype=float)
        at = np.linspace(0, len(x) - 1, SAMPLES).round().astype(int)
        out[k] = {"scale": float(np.max(np.abs(x))), "mean": float(np.mean(x)),
                  "rms": float(np.sqrt(np.mean(x * x))), "min": float(np.min(x)), "max": float(np.max(x)),
                  "samples": [float(v) for v in x[at]]}
    return out


def differences(computed, recorded):
    """(largest |difference| / scale over every statistic, list of the columns beyond the tolerance)."""
    worst, beyond = 0.0, []
    missing = sorted(set(recorded) ^ set(computed))
    if missing:
        beyond.append(f"columns recorded or computed on one side only: {missing}")
    for k in sorted(set(recorded) & set(computed)):
        r, c = recorded[k], computed[k]
        scale = max(r["scale"], c["scale"])
        a = np.array([r[s] for s in ("mean", "rms", "min", "max")] + r["samples"])
        b = np.array([c[s] for s in ("mean", "rms", "min", "max")] + c["samples"])
        if a.shape != b.shape:
            beyond.append(f"{k}: {len(r['samples'])} recorded samples, {len(c['samples'])} computed")
            continue
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            beyond.append(f"{k}: not finite (recorded {np.count_nonzero(~np.isfinite(a))}, computed "
                          f"{np.count_nonzero(~np.isfinite(b))} of {a.size} statistics)")
            continue
        d = float(np.max(np.abs(a - b)))
        rel = d / scale if scale > 0 else (0.0 if d == 0 else np.inf)
        worst = max(worst, rel)
        if rel > RELATIVE_TOLERANCE:
            i = int(np.argmax(np.abs(a - b)))
            beyond.append(f"{k}: statistic {i} recorded {a[i]!r}, computed {b[i]!r} "
                          f"(difference {d:.3g} = {rel:.3g} x max|x| {scale:.6g}; tolerance {RELATIVE_TOLERANCE:g})")
    return worst, beyond


def machine():
    """What the numbers were computed on: the CPU, numpy's SIMD kernels and OpenBLAS's, the libraries."""
    import scipy
    from numpy._core._multiarray_umath import __cpu_features__

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    blas = []
    try:
        from threadpoolctl import threadpool_info

        blas = [f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')}" for i in threadpool_info()
                if i.get("user_api") == "blas"]
    except ImportError:
        pass
    return {"cpu": cpu, "arch": platform.machine(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__,
            "numpy_simd_found": [f for f in _dispatched() if __cpu_features__.get(f)],
            "numpy_simd_disabled": os.environ.get("NPY_DISABLE_CPU_FEATURES", ""), "blas": blas}


def _dispatched():
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return list(__cpu_dispatch__)


def kernel_switch_environment(env=None):
    """The environment with numpy's dispatched SIMD kernels off (``NPY_DISABLE_CPU_FEATURES``): numpy then
    runs its baseline code, the path a CPU without this one's extensions takes (on an AVX-512 machine: off
    AVX-512 and AVX2; on an AVX2 machine: off AVX2/FMA; on aarch64: off its dispatched extensions).
    OPENBLAS_CORETYPE is left as the machine has it: on some processors it is set for correctness."""
    from numpy._core._multiarray_umath import __cpu_features__

    env = dict(os.environ if env is None else env)
    env["NPY_DISABLE_CPU_FEATURES"] = " ".join(f for f in _dispatched() if __cpu_features__.get(f))
    return env


def write(recorded):
    """The baselines file: one line per column, so that a diff of two recordings reads column by column."""
    cases = recorded["cases"]
    head = json.dumps({k: v for k, v in recorded.items() if k not in ("cases", "intermediates")}, indent=1)[:-2]
    stages = recorded.get("intermediates", {})
    lines = [head + ',\n "intermediates": {\n' + ",\n".join(
        f'  {json.dumps(k)}: {json.dumps(stages[k], separators=(",", ":"))}' for k in sorted(stages)) + "\n },"]
    lines.append(' "cases": {')
    for i, case in enumerate(sorted(cases)):
        cols = [f'  {json.dumps(k)}: {json.dumps(v, separators=(",", ":"))}' for k, v in cases[case].items()]
        lines.append(f' {json.dumps(case)}: {{\n' + ",\n".join(cols) + "\n }" + ("," if i < len(cases) - 1 else ""))
    BASELINES.write_text("\n".join(lines) + "\n}}\n")


def check(names, recorded):
    """{case: (worst relative difference, [beyond tolerance])} for the named shipped scenarios."""
    out = {}
    for name in names:
        for alg in ALGORITHMS:
            case = f"{name}_{alg}"
            out[case] = differences(statistics(run_columns(name, alg, recorded["duration_s"])),
                                    recorded["cases"][case])
    return out


def main(argv):
    recorded = json.loads(BASELINES.read_text())
    if "--record" in argv:
        recorded["note"] = RECORD_NOTE
        recorded["measured"] = MEASURED
        recorded["recorded_on"] = machine()
        recorded["intermediates"] = {n: intermediates(n) for n in SHIPPED}
        recorded["cases"] = {f"{n}_{a}": statistics(run_columns(n, a, recorded["duration_s"]))
                             for n in SHIPPED for a in ALGORITHMS}
        write(recorded)
        return 0
    if "--check" in argv:
        names = [a for a in argv if not a.startswith("--")] or SHIPPED
        if "--kernel-switch" in argv and not os.environ.get("NPY_DISABLE_CPU_FEATURES"):
            return subprocess.call([sys.executable, __file__, *[a for a in argv if a != "--kernel-switch"]],
                                   env=kernel_switch_environment())
        print(json.dumps(machine()))
        failed = 0
        for case, (worst, beyond) in check(names, recorded).items():
            stage = ""
            if beyond:
                first = first_stage_that_differs(intermediates(case.rsplit("_", 1)[0]),
                                                 recorded["intermediates"][case.rsplit("_", 1)[0]])
                stage = f" (first stage that differs: {first[0]}, {first[1]})" if first else \
                    " (every recorded stage agrees: the difference starts in the run itself)"
            print(f"{case}: largest difference {worst:.3g} x max|x|" + ("" if not beyond else " BEYOND" + stage +
                                                                         ": " + "; ".join(beyond)))
            failed += bool(beyond)
        return 1 if failed else 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "tests"))
    sys.exit(main(sys.argv[1:]))
