"""The ``flapfoil`` command line: it parses the arguments, calls the module that does the work and prints
what comes back.

Errors a user can cause (bad arguments, missing files, values out of range)
are printed as one clear line and exit with status 2; nothing is written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from flapfoil.models.lift_curves import LIFT_MODELS

from flapfoil.files import OutputError

#: the shell's status for a process stopped by SIGINT (128 + 2)
EXIT_INTERRUPTED = 130


class UserError(Exception):
    """An error in what the user asked for: printed without a traceback, exit status 2."""


def _print(lines, file=None):
    for line in lines:
        print(line, file=file)


def _hull(args):
    from flapfoil.models.hull_geometry import load_hull

    return load_hull(getattr(args, "hull", None))


def _database_for(hull, path=None):
    from flapfoil.models.hydrodynamic_database import default_database_path, load_database

    path = Path(path) if path else default_database_path(hull.name)
    if not path.is_file():
        raise UserError(f"hydrodynamic database {str(path)!r} not found; build it with "
                        f"`flapfoil hydro build --hull {hull.name} --out {path}`")
    return load_database(path)


def _parse_list(text, name):
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"--{name} = {text!r}: expected comma-separated numbers") from None


def cmd_hull_info(args):
    from .hull_reports import hydrostatics_lines

    info = _hull(args).hydrostatics()
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        _print(hydrostatics_lines(info))
    return 0


def cmd_hull_resistance(args):
    from .hull_reports import calm_water_resistance_lines

    hull = _hull(args)
    speeds = _parse_list(args.speeds_kn, "speeds-kn")
    for kn in speeds:
        if kn <= 0:
            raise UserError(f"--speeds-kn {kn:g}: expected speeds > 0 kn")
    _print(calm_water_resistance_lines(hull, speeds, args.version, args.wetted_surface))
    return 0


def cmd_hull_fit(args):
    from flapfoil.models.constants import KNOT

    from .hull_reports import radiation_fit_report

    hull = _hull(args)
    db = _database_for(hull, args.database)
    try:  # a stored speed within 0.01 kn, or any speed between the stored ones
        speed = db.resolve_speed(args.speed_kn * KNOT, "--speed-kn", tolerance=0.01 * KNOT)
    except ValueError as err:
        raise UserError(str(err)) from None
    _print(radiation_fit_report(hull.name, db, speed, args.speed_kn, args.tolerance, args.out))
    return 0


def cmd_hydro_build(args):
    from flapfoil.models.constants import KNOT, speed_from_froude
    from flapfoil.models.hull_geometry import load_hull
    from flapfoil.models.hydrodynamic_database import PAPER_SPEEDS_KN, default_speeds

    from .hull_reports import write_database

    hull = load_hull(args.hull)
    if args.speeds_kn:
        speeds = [u * KNOT for u in _parse_list(args.speeds_kn, "speeds-kn")]
    elif args.froude:
        speeds = [speed_from_froude(f, hull.length) for f in _parse_list(args.froude, "froude")]
    else:
        speeds = default_speeds(hull.length, PAPER_SPEEDS_KN if hull.name == "paper_ship" else ())
    # the working folder, not the installed package's models/data (regenerating the committed database
    # takes an explicit --out models/data/paper_ship_hydrodynamics.nc)
    out = Path(args.out) if args.out else Path(f"{hull.name}_hydrodynamics.nc")
    print(write_database(hull, speeds, args.n_omega, args.treatment, out, progress=not args.quiet))
    return 0


def cmd_hydro_sections(args):
    from flapfoil.models.hull_geometry import load_hull

    from .hull_reports import write_sections

    print(write_sections(load_hull(args.hull), args.n_omega, args.out, progress=not args.quiet))
    return 0


def _froude_numbers(text):
    froudes = []
    for v in text.split(","):
        try:
            f = float(v)
        except ValueError:
            raise UserError(f"--froude: {v!r} is not a number; expected comma-separated Froude numbers, "
                            "e.g. 0.2,0.3,0.4") from None
        if not 0.0 < f <= 0.5:
            raise UserError(f"--froude: {f} is outside (0, 0.5]; expected forward-speed Froude numbers")
        froudes.append(f)
    return froudes


def cmd_hydro_added_resistance(args):
    from flapfoil.models.added_resistance_methods import METHODS

    from .hull_reports import added_resistance_methods_report, wigley_added_resistance_markdown

    if args.froude is None and args.method is None and not args.json:
        print(wigley_added_resistance_markdown(args.n_length, args.n_depth, args.n_omega, args.data_dir,
                                               progress=not args.quiet), end="")
        return 0
    froudes = _froude_numbers(args.froude or "0.2")
    method = args.method or "all"
    if method != "all" and method not in METHODS:
        raise UserError(f"--method: {method!r} is not a method; expected all or one of {', '.join(METHODS)}")
    _print(added_resistance_methods_report(froudes, METHODS if method == "all" else (method,), args.n_length,
                                           args.n_depth, args.n_omega, args.data_dir,
                                           progress=not args.quiet and not args.json, as_json=args.json))
    return 0


def cmd_hydro_validate(args):
    from flapfoil.models.validation import markdown_tables, wigley_comparisons

    print(markdown_tables(wigley_comparisons(args.n_length, args.n_depth, args.data_dir)), end="")
    return 0


def cmd_rao(args):
    from .frequency_reports import chosen_speeds, head_sea_report

    hull = None
    if args.database:
        # the database is the hull: its length, not the default ship's, sets the Froude numbers
        from flapfoil.models.hydrodynamic_database import load_database

        try:
            db = load_database(args.database)
        except (FileNotFoundError, ValueError) as err:
            raise UserError(f"--database {args.database}: {err}") from None
        length = float(db.dataset.attrs["length_m"]) if "length_m" in db.dataset.attrs else _hull(args).length
        hull_name = str(db.dataset.attrs.get("hull", Path(args.database).stem))
    else:
        hull = _hull(args)
        db = _database_for(hull)
        length, hull_name = hull.length, hull.name
    try:
        speeds = chosen_speeds(db, length, _parse_list(args.speeds_kn, "speeds-kn") if args.speeds_kn else None,
                               _parse_list(args.froude, "froude") if args.froude else None)
    except ValueError as err:
        raise UserError(str(err)) from None
    if args.wing and hull_name != "paper_ship":
        raise UserError(f"--wing: the paper's wing (6 m span, 15 m ahead of midship, 7 m deep) is the paper's ship's, "
                        f"not {hull_name!r}'s; expected the paper's ship, or a scenario with this ship's own wing "
                        f"(flapfoil run; docs/own_ship.md)")
    if args.wing and any(u <= 0 for u in speeds):
        raise UserError("--wing: the wing needs forward speed; leave Fn = 0 out of --froude")
    sea = {"hs": args.hs, "tp": args.tp, "gamma": args.gamma, "components": args.components, "seed": args.seed}
    _print(head_sea_report(db, speeds, length, hull_name, args.out, args.feathering if args.wing else None, sea, hull))
    return 0


def cmd_ship(args):
    from .ship_build import build_ship, ship_info

    if args.ship_command == "build":
        lines = build_ship(args.ship, args.out, progress=not args.quiet, panels=args.panels)
    else:
        lines = ship_info(args.ship, convergence=args.convergence)
    for line in lines:
        print(line, flush=True)
    return 0


def cmd_fmu_build(args):
    from .fmu_builds import build_fmus, hull_data_set_names, unit_specs

    specs = unit_specs()
    units = [u.strip() for u in args.units.split(",")] if args.units else list(specs)
    for u in units:
        if u not in specs:
            raise UserError(f"--units {u!r}: expected some of {', '.join(specs)}")
    hulls = tuple(args.hull or ["paper_ship"])
    try:
        names = hull_data_set_names(hulls)
    except ValueError as err:
        raise UserError(f"--hull {err}") from None
    _print(f"wrote {path}" for path in build_fmus(units, args.out, specs, hulls))
    if "hull" in units:
        print(f"  Hull.fmu data sets (parameter hull_data_set): {', '.join(names)}")
    return 0


def cmd_fmu_docs(args):
    from .fmu_builds import write_fmu_docs

    write_fmu_docs(args.out)
    print(f"wrote {args.out}")
    return 0


def cmd_kinds(args):
    from .kinds import listing

    print("\n".join(listing()))
    return 0


def _strouhal_list(text):
    import numpy as np

    try:
        if ":" in text:
            a, b, n = text.split(":")
            return list(np.linspace(float(a), float(b), int(n)))
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"--st = {text!r}: expected START:STOP:N or comma-separated numbers") from None


def _tank_foil(args):
    """(WingGeometry, text) of the foil the tank runs: a rectangular foil, or the paper's wing."""
    from flapfoil.models.wing import WingGeometry

    if (args.chord is None) != (args.span is None):
        raise UserError("--chord and --span: give both (a rectangular foil) or neither (the paper's wing)")
    if args.chord is None:
        g = WingGeometry(pivot_fraction=args.pivot)
        return g, (f"the paper's wing (span {g.span:g} m, chords {g.root_chord:g}/{g.tip_chord:g} m, "
                   f"AR {g.aspect_ratio:.3g})")
    if not (args.chord > 0 and args.span > 0):
        raise UserError(f"--chord {args.chord:g}, --span {args.span:g}: expected lengths > 0 m")
    g = WingGeometry(span=args.span, root_chord=args.chord, tip_chord=args.chord, sweep_le_deg=0.0,
                     pivot_fraction=args.pivot)
    return g, f"rectangular foil c = {args.chord:g} m, span {args.span:g} m (AR {g.aspect_ratio:.3g})"


def cmd_foil_tank(args):
    from .tank_report import TankCase, tank_table_lines, write_tank_files

    sts = _strouhal_list(args.st)
    if any(s <= 0 for s in sts):
        raise UserError(f"--st: Strouhal numbers must be > 0, got {sts}")
    if not args.speed > 0:
        raise UserError(f"--speed {args.speed:g}: expected a carriage speed > 0 m/s")
    geometry, foil = _tank_foil(args)
    case = TankCase(args.h0c, args.alpha_max_deg, args.psi_deg, geometry, foil, args.speed, args.lift_model,
                    not args.quasi_steady, args.chi, args.reynolds)
    # beside the JSON on stdout, the notes go to stderr
    note = sys.stderr if args.json else sys.stdout
    rows, notes = case.rows(sts)
    for text, warning in notes:
        print(text, file=sys.stderr if warning else note)
    if not rows:
        raise UserError(f"no Strouhal number of {sts} reaches alpha_max = {args.alpha_max_deg:g} deg")
    title = case.title(rows)
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        _print(tank_table_lines(title, rows))
    print(write_tank_files(rows, args.out, title), file=note)
    return 0


def _seconds(text):
    try:
        return float(text[:-1]) if text.endswith("s") else float(text)
    except ValueError:
        raise UserError(f"--checkpoint-every {text!r}: expected simulated seconds, e.g. 600s") from None


def _load_run_input(path, sets):
    """A scenario file, or a system structure file (.ssp, .ssd, OspSystemStructure.xml or its folder) with
    the sea and the duration from --set (the file's step and stop time where --set gives none)."""
    from .scenario import load_scenario
    from .system_files import is_system_file, read_system_file, scenario_for, with_file_timing

    if is_system_file(path):
        return scenario_for(path, sets)
    scenario = load_scenario(path, sets)
    if scenario.system is not None and scenario.system.file is not None:
        scenario = with_file_timing(scenario, read_system_file(scenario.system.file))
    return scenario


def cmd_run(args):
    from .console import near_surface_warning, results_line, summary_lines
    from .run import CHECKPOINT, run_scenario
    from .scenario import scenario_from_dict

    if args.resume:
        # the run continues as it started: its scenario, its folder
        given = [name for name, value in (("a scenario file", args.scenario), ("--set", args.set),
                                           ("--out", args.out), ("--overwrite", args.overwrite),
                                           ("--realtime", args.realtime)) if value]
        if given:
            raise UserError(f"--resume {args.resume}: {' and '.join(given)} cannot be given with it (a resumed run "
                            f"continues with the scenario and the folder it started with); expected only "
                            f"--resume DIR [--checkpoint-every S] [--quiet]")
        folder = Path(args.resume)
        if not (folder / CHECKPOINT).is_file() or not (folder / "scenario.json").is_file():
            raise UserError(f"--resume {folder}: no checkpoint of a run there (expected {CHECKPOINT} and scenario.json)")
        try:
            data = json.loads((folder / "scenario.json").read_text())
        except ValueError as err:
            raise UserError(f"--resume {folder}: scenario.json is unreadable ({err})") from None
        scenario = scenario_from_dict(data, str(folder / "scenario.json"))
        out = folder
    else:
        if not args.scenario:
            raise UserError("run: expected a scenario file (or --resume DIR)")
        sets = list(args.set or ())
        if args.realtime is not None:
            sets.append(f"simulation.realtime={args.realtime}")
        scenario = _load_run_input(args.scenario, sets)
        out = args.out
    every = _seconds(args.checkpoint_every) if args.checkpoint_every else None
    if every is not None and every <= 0:
        raise UserError(f"--checkpoint-every {args.checkpoint_every}: expected a positive time")
    if args.resume and every is None:
        every = 600.0  # a resumed run goes on saving its checkpoint
    summary, _, out = run_scenario(scenario, out, progress=not args.quiet, source=args.scenario or args.resume,
                                   checkpoint_every=every, resume=bool(args.resume), overwrite=args.overwrite)
    _print(summary_lines(summary))
    warning = near_surface_warning(summary)
    if warning:
        print(warning)
    print(results_line(out))
    return {"ok": 0, "interrupted": EXIT_INTERRUPTED}.get(summary["status"], 1)


def cmd_compare(args):
    from .console import compare_table
    from .run import run_scenario
    from .scenario import load_scenario

    summaries = []
    for item in args.scenarios:
        p = Path(item)
        if p.is_dir() and (p / "summary.json").is_file():
            summaries.append(json.loads((p / "summary.json").read_text()))
        else:
            scenario = load_scenario(p, args.set or ())
            # run for the comparison only: nothing written (another run's folder is never touched)
            summaries.append(run_scenario(scenario, progress=not args.quiet, source=item, write=False)[0])
    _print(compare_table(summaries))
    return 0


def cmd_scenario_check(args):
    from .scenario import check_against_hull, check_statistics_window

    from .master import CoSimulation

    scenario = _load_run_input(args.file, args.set or ())
    check_statistics_window(scenario, args.file)
    sim = CoSimulation(scenario, check_against_hull(scenario, args.file), source=args.file)
    order = sim.plan(sim.system)[2]  # the system's units and connections, checked against the FMUs
    print(f"{args.file}: ok ({scenario.name}, digest {scenario.digest()}; step order {' -> '.join(order.units)})")
    return 0


def cmd_sweep(args):
    from .console import sweep_lines
    from .sweep import Sweep, SweepInterrupted, run_sweep

    try:
        ds, summaries, executed = run_sweep(args.sweep, workers=args.workers, scheduler=args.scheduler,
                                            progress=not args.quiet, out_dir=args.out, overrides=args.set or (),
                                            retry_failed=args.retry_failed)
        interrupted = False
    except SweepInterrupted as stop:
        summaries, executed, interrupted = stop.summaries, stop.executed, True
    sweep = Sweep(args.sweep, args.set or ())
    out = Path(args.out) if args.out else sweep.output
    _print(sweep_lines(summaries, executed, interrupted, args.retry_failed, out))
    if sweep.year is not None and not interrupted:  # the annual fuel map (docs/voyage.md, "The year")
        from .benefit import fuel_map_lines

        _print(fuel_map_lines(json.loads((out / "fuel_map.json").read_text()), out))
    if interrupted:
        return EXIT_INTERRUPTED
    return 0 if not any(s.get("status") == "failed" for s in summaries) else 1


def cmd_voyage(args):
    from .voyage import run_voyage, voyage_lines

    result, executed, interrupted, out = run_voyage(args.voyage, workers=args.workers, scheduler=args.scheduler,
                                               progress=not args.quiet, out_dir=args.out,
                                               retry_failed=args.retry_failed)
    if interrupted:
        print(f"voyage interrupted: the finished cases are kept in {out}/cases ({executed} were to run); run the "
              "same command again to resume")
        return EXIT_INTERRUPTED
    _print(voyage_lines(result, executed, out))
    return 0


def cmd_export(args):
    from .console import fmpy_prefix_warning, osp_export_line, ssp_export_line
    from .export import export_osp, export_ssp
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario, args.set or ())
    if args.format == "osp":
        print(osp_export_line(export_osp(scenario, args.target, source=args.scenario, native=args.native)))
    else:
        out = export_ssp(scenario, args.target, source=args.scenario, native=args.native)
        print(ssp_export_line(out))
        warning = fmpy_prefix_warning(out)
        if warning:
            print(warning, file=sys.stderr)
    return 0


HULL_HELP = ("built-in hull (paper_ship, wigley_III, wigley_IV) or a mesh file Capytaine reads "
             "(default paper_ship)")


def build_parser():
    p = argparse.ArgumentParser(prog="flapfoil", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    hull = sub.add_parser("hull", help="hull geometry and hydrostatics").add_subparsers(dest="hull_command", required=True)
    info = hull.add_parser("info", help="hydrostatics of a hull computed from its mesh")
    info.add_argument("--hull", default=None, help=HULL_HELP)
    info.add_argument("--json", action="store_true", help="print JSON with SI keys")
    info.set_defaults(func=cmd_hull_info)

    res = hull.add_parser("resistance", help="calm-water resistance (Holtrop-Mennen, ITTC-57 friction)")
    res.add_argument("--hull", default=None, help=HULL_HELP)
    res.add_argument("--speeds-kn", default="8.61,10.6,12.9", help="comma-separated speeds in knots")
    res.add_argument("--version", default="1984", choices=["1982", "1984"], help="Holtrop-Mennen version")
    res.add_argument("--wetted-surface", type=float, default=None,
                     help="bare-hull wetted surface [m2] (default: the paper's 380 m2 for paper_ship, else the mesh's)")
    res.set_defaults(func=cmd_hull_resistance)

    fit = hull.add_parser("fit", help="state-space fit of the radiation memory at one speed (JSON + PNG)")
    fit.add_argument("--hull", default=None, help=HULL_HELP)
    fit.add_argument("--database", default=None, help="NetCDF database (default: the hull's committed one)")
    fit.add_argument("--speed-kn", type=float, required=True, help="forward speed in knots (a database speed)")
    fit.add_argument("--tolerance", type=float, default=0.005, help="target relative fit error per entry")
    fit.add_argument("--out", default="results/fit", help="output directory")
    fit.set_defaults(func=cmd_hull_fit)

    ship = sub.add_parser("ship", help="your own ship from a ship file (docs/own_ship.md)").add_subparsers(
        dest="ship_command", required=True)
    sb = ship.add_parser("build", help="prepare the ship folder a scenario's ship: {file: SHIP.yaml} runs on: the "
                         "wetted hull, the database at the ship's speeds, its sections, the fits (resumable)")
    sb.add_argument("ship", help="ship file (YAML)")
    sb.add_argument("--out", default=None, help="ship folder (default: the ship file's folder: key, or NAME_ship "
                    "beside it)")
    sb.add_argument("--panels", type=int, default=None, help="BEM panels instead of the ship file's")
    sb.add_argument("--quiet", action="store_true", help="no progress bar")
    sb.set_defaults(func=cmd_ship)
    si = ship.add_parser("info", help="the ship's hydrostatics, mass check and assumptions, and its mesh against "
                         "a finer one at three frequencies")
    si.add_argument("ship", help="ship file (YAML)")
    si.add_argument("--no-convergence", dest="convergence", action="store_false",
                    help="leave out the mesh convergence check")
    si.set_defaults(func=cmd_ship)

    fmu = sub.add_parser("fmu", help="FMI 2.0 co-simulation units").add_subparsers(dest="fmu_command", required=True)
    fb = fmu.add_parser("build", help="build the FMUs (pythonfmu)")
    fb.add_argument("--out", default="build/fmus", help="output directory")
    fb.add_argument("--units", default=None, help="comma-separated units (default: all)")
    fb.add_argument("--hull", action="append", default=None,
                    help="hull the Hull FMU embeds: a built-in name or a database file from 'flapfoil hydro build' "
                         "(repeatable; default paper_ship)")
    fb.set_defaults(func=cmd_fmu_build)

    fd = fmu.add_parser("docs", help="write the FMUs' variable documentation from their model descriptions")
    fd.add_argument("--out", default="docs/fmus.md")
    fd.set_defaults(func=cmd_fmu_docs)

    kinds = sub.add_parser("kinds", help="the unit kinds a system may name: one a line, where it comes from, its ports")
    kinds.set_defaults(func=cmd_kinds)

    ex = sub.add_parser("export", help="export a scenario's system for other simulators")
    ex.add_argument("format", choices=["osp", "ssp"], help="osp: a folder for libcosim / OSP; ssp: an .ssp archive")
    ex.add_argument("scenario")
    ex.add_argument("target", help="folder (osp) or .ssp file (ssp)")
    ex.add_argument("--set", action="append", metavar="KEY=VALUE")
    ex.add_argument("--native", action="store_true", help="the Hull, PitchController and Wing as native C FMUs "
                    "(linux64 and win64, no Python on the host; docs/interoperability.md)")
    ex.set_defaults(func=cmd_export)

    hydro = sub.add_parser("hydro", help="hydrodynamic database").add_subparsers(dest="hydro_command", required=True)
    build = hydro.add_parser("build", help="solve the BEM problems (Capytaine) and write the NetCDF database")
    build.add_argument("--hull", default=None, help=HULL_HELP)
    build.add_argument("--treatment", default="strip", choices=["strip", "capytaine"],
                       help="forward-speed treatment (default strip: see docs/hull_pipeline.md)")
    build.add_argument("--speeds-kn", default=None, help="comma-separated speeds in knots")
    build.add_argument("--froude", default=None, help="comma-separated Froude numbers")
    build.add_argument("--n-omega", type=int, default=80, help="number of wave frequencies")
    build.add_argument("--out", default=None, help="NetCDF path (default: HULL_hydrodynamics.nc in the working folder)")
    build.add_argument("--quiet", action="store_true", help="no progress bar")
    build.set_defaults(func=cmd_hydro_build)

    sec = hydro.add_parser("sections", help="sectional heave added mass and damping per strip of the mesh "
                           "(Capytaine pressure; for the added resistance), NetCDF")
    sec.add_argument("--hull", default=None, help=HULL_HELP)
    sec.add_argument("--n-omega", type=int, default=40, help="number of radiation frequencies")
    sec.add_argument("--out", default=None, help="NetCDF path (default: HULL_sections.nc in the working folder, "
                     "beside hydro build's HULL_hydrodynamics.nc: the added resistance looks for it there)")
    sec.add_argument("--quiet", action="store_true")
    sec.set_defaults(func=cmd_hydro_sections)

    ar = hydro.add_parser("added-resistance", help="Gerritsma-Beukelman added resistance against Journee's Wigley "
                          "peaks, and against Maruo's far-field formula at Fn 0 (Markdown)")
    ar.add_argument("--n-length", type=int, default=24, help="panels along the half length")
    ar.add_argument("--n-depth", type=int, default=6, help="panels down the draught")
    ar.add_argument("--n-omega", type=int, default=16, help="BEM wave frequencies (lambda/L 0.5 to 2.5)")
    ar.add_argument("--data-dir", default=None, help="folder of your own published-data tables (default: the "
                    "package's, models/data/published/)")
    ar.add_argument("--froude", default=None, help="comma-separated Froude numbers: compare every method "
                    "(Gerritsma-Beukelman, + Faltinsen short-wave reflection, SNNM) on the same motions")
    ar.add_argument("--method", default=None, help="all (default with --froude) or one of gerritsma_beukelman, "
                    "gerritsma_beukelman_faltinsen, snnm")
    ar.add_argument("--json", action="store_true", help="with --froude: print the rows as JSON")
    ar.add_argument("--quiet", action="store_true")
    ar.set_defaults(func=cmd_hydro_added_resistance)

    val = hydro.add_parser("validate", help="compare the BEM pipeline with Journee's Wigley experiments (Markdown)")
    val.add_argument("--n-length", type=int, default=40, help="panels along the half length")
    val.add_argument("--n-depth", type=int, default=8, help="panels down the draught")
    val.add_argument("--data-dir", default=None, help="folder of your own published-data tables (default: the "
                     "package's, models/data/published/)")
    val.set_defaults(func=cmd_hydro_validate)

    rao = sub.add_parser("rao", help="frequency-domain heave and pitch RAOs: PNG like the paper's Fig. 2 and a CSV")
    rao.add_argument("--hull", default=None, help=HULL_HELP + "; ignored with --database")
    rao.add_argument("--database", default=None, help="NetCDF database (default: the hull's committed one)")
    rao.add_argument("--froude", default=None, help="comma-separated Froude numbers to plot (default: a ship "
                     "folder's speeds, else 0,0.1,0.2,0.25,0.3 where the database has them, else its speeds)")
    rao.add_argument("--speeds-kn", default=None, help="comma-separated database speeds in knots (instead of --froude)")
    rao.add_argument("--out", default="results/rao", help="output directory")
    rao.add_argument("--wing", action="store_true",
                     help="overlay the RAOs with the paper's wing (linear lift) and print sea-state statistics")
    rao.add_argument("--feathering", type=float, default=0.5, help="w of the paper's pitch law (with --wing)")
    rao.add_argument("--hs", type=float, default=5.0, help="Hs [m] for the statistics (with --wing)")
    rao.add_argument("--tp", type=float, default=11.0, help="Tp [s] for the statistics (with --wing)")
    rao.add_argument("--gamma", type=float, default=3.3, help="JONSWAP gamma for the statistics")
    rao.add_argument("--components", type=int, default=200, help="wave components for the statistics")
    rao.add_argument("--seed", type=int, default=1, help="seed of the sea for the statistics")
    rao.set_defaults(func=cmd_rao)

    foil = sub.add_parser("foil", help="the wing alone").add_subparsers(dest="foil_command", required=True)
    tank = foil.add_parser("tank", help="towing-tank mode: C_T and efficiency against Strouhal number")
    tank.add_argument("--h0c", type=float, default=0.75, help="heave amplitude / chord")
    tank.add_argument("--alpha-max-deg", type=float, default=15.0, help="peak angle of attack [deg]")
    tank.add_argument("--psi-deg", type=float, default=90.0, help="phase of pitch ahead of heave [deg]")
    tank.add_argument("--st", default="0.2:0.4:5", help="Strouhal numbers, START:STOP:N or comma-separated")
    tank.add_argument("--chord", type=float, default=None, help="chord of a rectangular foil [m] (with --span; "
                      "default: the paper's wing)")
    tank.add_argument("--span", type=float, default=None, help="span of the rectangular foil [m]")
    tank.add_argument("--pivot", type=float, default=1.0 / 3.0, help="pivot from the leading edge, chord fraction")
    tank.add_argument("--speed", type=float, default=1.0, help="carriage speed U [m/s]")
    tank.add_argument("--reynolds", type=float, default=None,
                      help="Reynolds number of the section data (default U c / nu, fresh water at 20 degC)")
    tank.add_argument("--chi", type=float, default=1.0, help="lift correction factor")
    tank.add_argument("--lift-model", default="naca0012_static", choices=list(LIFT_MODELS))
    unsteady = tank.add_mutually_exclusive_group()
    unsteady.add_argument("--unsteady", dest="quasi_steady", action="store_false",
                          help="Wagner lift and added mass (the default)")
    unsteady.add_argument("--quasi-steady", dest="quasi_steady", action="store_true",
                          help="no Wagner lift or added mass")
    tank.add_argument("--json", action="store_true", help="print the rows as JSON (notes go to stderr)")
    tank.set_defaults(quasi_steady=False)
    tank.add_argument("--out", default="results/tank", help="output directory for the PNG and CSV")
    tank.set_defaults(func=cmd_foil_tank)
    run = sub.add_parser("run", help="co-simulate a scenario (Hull, PitchController and Wing FMUs via fmpy)")
    run.add_argument("scenario", nargs="?", help="scenario YAML file, or a system structure: an .ssp archive, a "
                     ".ssd, an OspSystemStructure.xml or its folder (sea and duration from --set)")
    run.add_argument("--checkpoint-every", default=None, metavar="SECONDS",
                     help="save the FMU states every so many simulated seconds (e.g. 600s)")
    run.add_argument("--resume", default=None, metavar="DIR", help="continue a killed run from its checkpoint")
    run.add_argument("--out", default=None, help="output directory (default: output.directory or results/NAME)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key, e.g. sea.hs=3")
    run.add_argument("--overwrite", action="store_true",
                     help="replace the results of another run in the output folder (refused otherwise)")
    run.add_argument("--realtime", nargs="?", const="1", default=None, metavar="FACTOR",
                     help="pace the run to the wall clock (FACTOR simulated seconds per wall second, default 1): "
                          "hardware in the loop; the summary gives the overruns and the step lateness")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)

    cmp_ = sub.add_parser("compare", help="summaries of several scenarios (or result folders) side by side")
    cmp_.add_argument("scenarios", nargs="+")
    cmp_.add_argument("--set", action="append", metavar="KEY=VALUE")
    cmp_.add_argument("--quiet", action="store_true")
    cmp_.set_defaults(func=cmd_compare)

    sw = sub.add_parser("sweep", help="run a sweep of a base scenario on Dask and collect the summaries")
    sw.add_argument("sweep", help="sweep YAML file")
    sw.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    sw.add_argument("--scheduler", default=None, help="address of an existing dask.distributed scheduler")
    sw.add_argument("--out", default=None, help="output folder (default: the sweep file's output)")
    sw.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a key of the base scenario (after the sweep file's set:), e.g. simulation.duration=600")
    sw.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=True,
                    help="run again the cases that failed before (default); --no-retry-failed keeps their failure")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=cmd_sweep)

    vy = sub.add_parser("voyage", help="a route's legs as cases on Dask: fuel, CO2 and time with and without the "
                        "foils (voyage.json, a NetCDF per leg, plots; docs/voyage.md)")
    vy.add_argument("voyage", help="voyage YAML file")
    vy.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    vy.add_argument("--scheduler", default=None, help="address of an existing dask.distributed scheduler")
    vy.add_argument("--out", default=None, help="output folder (default: the voyage file's output)")
    vy.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=True,
                    help="run again the cases that failed before (default)")
    vy.add_argument("--quiet", action="store_true")
    vy.set_defaults(func=cmd_voyage)

    from .bench import command as controller_bench

    controller_bench.add_parser(sub)  # flapfoil controller test

    sc = sub.add_parser("scenario", help="scenario files").add_subparsers(dest="scenario_command", required=True)
    chk = sc.add_parser("check", help="validate a scenario without running it")
    chk.add_argument("file")
    chk.add_argument("--set", action="append", metavar="KEY=VALUE")
    chk.set_defaults(func=cmd_scenario_check)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (UserError, ValueError, FileNotFoundError) as err:
        print(f"flapfoil: error: {err}", file=sys.stderr)
        return 2
    except OutputError as err:  # a full disk: what was being written, and what is kept
        print(f"flapfoil: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # outside a run's own handling (a build, a plot): no traceback
        print("flapfoil: interrupted by the user", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `flapfoil compare ... | head`: the reader has gone, as for any Unix tool
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return 141


if __name__ == "__main__":
    sys.exit(main())
