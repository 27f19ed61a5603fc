"""``flapfoil controller test CONTROLLER``: the battery's cases for the controller under test and each law it is
compared with, run on Dask by the sweep's machinery (resumable: a case already stored is not run again), the
controller's frequency response and interface, the criteria and the report.

Exit status: 0 every case passes, 1 a criterion fails, 2 a bad controller or battery file.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

from ..scenario import ScenarioError, scenario_from_dict
from .battery import BatteryError, apply_variant, case_id, case_scenario, load_battery, sea_cases
from .controllers import ControllerError, controller_from_arg
from .metrics import case_metrics, judge, limited_fraction_from_series

#: the law every case's thrust is compared with (the battery's thrust criterion)
REFERENCE = "paper"


def add_parser(subparsers):
    """``flapfoil controller test``: its parser under the command line's subparsers (``args.func`` is
    :func:`run`)."""
    p = subparsers.add_parser("controller", help="test a pitch controller on a battery of cases")
    sub = p.add_subparsers(dest="controller_command", required=True)
    t = sub.add_parser("test", help="run a test battery for a controller against the built-in laws; exit 0 "
                                    "when every case passes, 1 when a criterion fails, 2 for a bad controller "
                                    "or battery file")
    t.add_argument("controller", metavar="CONTROLLER",
                   help="paper, state_feedback, a controller FMU (.fmu) or a YAML file with a controller: section")
    t.add_argument("--battery", default="quick", help="quick, standard or a battery YAML file (default quick)")
    t.add_argument("--against", default=REFERENCE,
                   help="comma-separated laws (or controller files) to compare with on the same waves (default "
                        "paper; the paper law always runs: the thrust criterion is against it)")
    where = t.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local Dask worker processes (default: cores)")
    where.add_argument("--scheduler", default=None, help="a Dask scheduler's address (tcp://host:8786)")
    t.add_argument("--out", default=None, help="output folder (default results/controller_test/NAME_BATTERY)")
    t.add_argument("--junit", default=None, help="JUnit XML file (default OUT/junit.xml)")
    t.add_argument("--realtime", nargs="?", const=1.0, type=float, default=None, metavar="FACTOR",
                   help="pace every case to the wall clock (hardware in the loop: a controller FMU that talks to a "
                        "real PLC; with --workers 1), FACTOR simulated seconds a wall second (default 1); the "
                        "report gives each case's overruns and step lateness")
    t.add_argument("--quiet", action="store_true", help="no progress display")
    t.set_defaults(func=run)  # the command line dispatches on args.func
    return p


def _error(msg):
    print(f"flapfoil: error: {msg}", file=sys.stderr)
    return 2


def plan(under_test, against, battery):
    """The cases: [{"id", "controller", "group", "kind", "values", "variant", "scenario" or "skipped"}]."""
    controllers = [under_test] + [c for c in against if c.label != under_test.label]
    planned = []
    for group, values, sea in sea_cases(battery):
        for c in controllers:
            entry = {"controller": c.label, "group": group.name, "kind": group.kind, "values": values,
                     "variant": None}
            why = c.skips(group.kind)
            if why:
                planned.append({**entry, "skipped": why})
                continue
            data = case_scenario(battery, group, sea, c)
            planned.append({**entry, "scenario": data, "id": case_id(data)})
            if c is under_test and any(t.takes(group.name, values) for t in battery.variants_on):
                for name, variant in battery.variants.items():
                    varied = apply_variant(data, variant)
                    planned.append({**entry, "variant": name, "scenario": varied, "id": case_id(varied)})
    return controllers, planned


def _check_scenarios(planned, battery):
    seen = set()
    for p in planned:
        if "scenario" not in p or p["id"] in seen:
            continue
        seen.add(p["id"])
        source = f"{battery._path}: group {p['group']!r} ({p['controller']})"
        try:
            scenario_from_dict(p["scenario"], source)
        except ScenarioError as err:
            raise BatteryError(str(err)) from None


def execute(planned, out, workers=None, scheduler=None, progress=True):
    """Run every distinct case not already stored in OUT/cases (the sweep's machinery: Dask, resumable);
    returns {case id: summary}."""
    from .. import sweep

    scen_dir, cases_dir = out / "scenarios", out / "cases"
    scen_dir.mkdir(parents=True, exist_ok=True)
    cases_dir.mkdir(parents=True, exist_ok=True)
    cases = {}
    for p in planned:
        if "scenario" not in p or p["id"] in cases:
            continue
        path = scen_dir / f"{p['id']}.yaml"
        text = yaml.safe_dump(p["scenario"], sort_keys=True)
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
        cases[p["id"]] = {"id": p["id"], "values": {"case": p["id"]}, "sets": [], "base": str(path)}
    summaries, todo = {}, []
    for c in cases.values():
        done = sweep._done(c, cases_dir)
        if done is not None:
            summaries[c["id"]] = done
        else:
            todo.append(c)
    if todo:
        if not scheduler:
            sweep._prebuild_fmus(todo)
        results, interrupted = sweep._execute(todo, cases_dir, workers, scheduler, progress)
        summaries.update(results)
        if interrupted:
            raise KeyboardInterrupt
    return summaries, len(todo)


def evaluate(planned, summaries, battery, cases_dir=None):
    """Each planned case with its summary, metrics, missing metrics and criteria (a variant case is judged like
    its nominal one: against the paper law on the same waves)."""
    ref_of = {}
    for p in planned:
        if "id" in p and p["controller"] == REFERENCE and p["variant"] is None:
            ref_of[(p["group"], json.dumps(p["values"], sort_keys=True))] = p["id"]
    results = []
    for p in planned:
        r = {k: v for k, v in p.items() if k != "scenario"}
        if "skipped" in p:
            results.append(r)
            continue
        s = summaries.get(p["id"], {"status": "failed", "reason": "not run"})
        r["summary"] = s
        r["metrics"], r["missing"] = case_metrics(s)
        if "theta_limited_fraction" in r["missing"] and s.get("status") == "ok" and cases_dir is not None:
            sim = p["scenario"].get("simulation", {})
            value, why = limited_fraction_from_series(Path(cases_dir) / p["id"] / "timeseries.nc",
                                                      battery.actuator_limits,
                                                      p["scenario"].get("sea", {}).get("ramp", 20.0),
                                                      sim.get("step", 0.05))
            if value is not None:
                r["metrics"]["theta_limited_fraction"] = value
                del r["missing"]["theta_limited_fraction"]
            else:
                r["missing"]["theta_limited_fraction"] = why
        results.append(r)
    by_id = {r["id"]: r for r in results if "id" in r}
    for r in results:
        if "id" not in r:
            continue
        ref_id = ref_of.get((r["group"], json.dumps(r["values"], sort_keys=True)))
        ref = by_id.get(ref_id) if ref_id and ref_id != r["id"] else None
        r["criteria"] = judge(r, ref, battery.criteria)
        r["passed"] = all(ok for _, ok, _ in r["criteria"])
    return results


def run(args) -> int:
    from .report import write_report
    from .response import ResponseError, controller_response

    try:
        under_test = controller_from_arg(args.controller)
        against = [controller_from_arg(a.strip()) for a in args.against.split(",") if a.strip()]
        if REFERENCE not in [c.label for c in against] and under_test.label != REFERENCE:
            against.insert(0, controller_from_arg(REFERENCE))
        battery = load_battery(args.battery)
        controllers, planned = plan(under_test, against, battery)
        realtime = args.realtime
        if realtime is not None:
            if not realtime > 0:
                raise BatteryError(f"--realtime {realtime:g}: expected a factor > 0 (simulated seconds a wall "
                                   "second)")
            for p in planned:
                if "scenario" in p:
                    p["scenario"].setdefault("simulation", {})["realtime"] = realtime
                    p["id"] = case_id(p["scenario"])
        _check_scenarios(planned, battery)
        response = controller_response(under_test, battery, [c for c in controllers if not c.is_fmu])
    except (ControllerError, BatteryError, ResponseError) as err:
        return _error(err)
    except ScenarioError as err:
        return _error(err)
    out = Path(args.out or Path("results") / "controller_test" / f"{Path(under_test.label).stem}_{battery.name}")
    out.mkdir(parents=True, exist_ok=True)
    try:
        summaries, executed = execute(planned, out, args.workers, args.scheduler, progress=not args.quiet)
    except KeyboardInterrupt:
        print("flapfoil: controller test interrupted; run it again to resume (finished cases are kept in "
              f"{out / 'cases'})", file=sys.stderr)
        return 130
    results = evaluate(planned, summaries, battery, out / "cases")
    junit = Path(args.junit) if args.junit else out / "junit.xml"
    verdict = write_report(out, junit, under_test, controllers, battery, results, response, executed)
    for line in verdict["lines"]:
        print(line)
    return 0 if verdict["passed"] else 1
