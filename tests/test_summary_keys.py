"""Every summary key belongs to the system that ran: each shipped system (60 s runs) and a user's controller.

A key is computed for that system or left out with ``balance_note`` naming it; never copied from the bow wing in
head seas, never 0 for "unknown".  The run's own criteria are checked against the run's own time series
(recorded at every macro step here) to a relative 1e-9: the same numbers by another path in the same process.
At 60 s the record after the ramp is too short for the run's own transfer functions (tests/test_run_balance.py
runs each system kind long enough for them), so the RAO keys here are the linear reference's, where it models
the system, and the note says why the run's are not there.
"""

import json
import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import session_fmu_cache

from flapfoil.orchestrator.balance import BALANCE_KEYS, COHERENCE_KEYS, RUN_CRITERIA

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
#: the shipped scenarios (sweep and voyage files are not scenarios)
SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.yaml") if not p.name.startswith(("sweep", "example_voyage")))
PAPER = "paper_ss5_10p6kn"
USER_FMU = "paper_ss5_10p6kn with a controller FMU"
DURATION = 60.0
SETS = [f"simulation.duration={DURATION}", "simulation.output_interval=0.05", "output.plots=false"]
#: the systems the linear frequency-domain reference models (horizontal wings, quasi-steady linear lift, the
#: built-in paper law, long-crested head seas) and the bare hull in head seas
REFERENCE_SYSTEMS = {"paper_ss5_10p6kn", "paper_ss5_12p9kn", "paper_ss5_10p6kn_no_wing", "paper_ss5_12p9kn_no_wing",
                     "paper_assumptions_10p6kn", "paper_assumptions_12p9kn", "small_waves_linear", "regular_wave",
                     "regular_resonance", "two_foils_10p6kn",
                     # the paper's case with its own propulsion: surge only, the reference's heave and pitch
                     "paper_ss5_constant_power", "paper_ss5_constant_speed"}
#: keys of the run's set-up, equal between runs of the same step, ramp, duration and hull
SET_UP = {"simulated_time_s", "statistics_from_s", "macro_step_s", "statistics_windows", "freeboard_fp_m",
          "wing_mean_chord_m", "calm_water_resistance_N"}


def build_c_controller(folder):
    """The C controller of tests/data/c_controller as an FMU (gcc and fmpy's headers)."""
    import fmpy

    src = ROOT / "tests" / "data" / "c_controller"
    binaries = folder / "binaries" / "linux64"
    binaries.mkdir(parents=True)
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o",
                    str(binaries / "CPaperLaw.so"), str(src / "paper_law.c"), "-lm"], check=True)
    shutil.copy(src / "modelDescription.xml", folder)
    fmu = folder.parent / "CPaperLaw.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        for f in folder.rglob("*"):
            if f.is_file():
                z.write(f, f.relative_to(folder))
    return fmu


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{name: (scenario, summary, dataset)}: every shipped system and the user's controller, one FMU cache."""
    from flapfoil.orchestrator.run import run_scenario
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario, scenario_from_dict

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))
        out = {}
        for name in SHIPPED:
            scenario = load_scenario(SCENARIOS / f"{name}.yaml", SETS)
            summary, dataset, _ = run_scenario(scenario, write=False)
            out[name] = (scenario, summary, dataset)
        # a user's controller: the paper law compiled from C (tests/data/c_controller), an FMU the summary
        # knows nothing about
        if shutil.which("gcc") is not None:
            base = out[PAPER][0]
            data = base.model_dump(mode="json")
            arm = base.wing.x_position - check_against_hull(base).rotation_centre[0]
            data["controller"]["fmu"] = {"path": str(build_c_controller(tmp_path_factory.mktemp("c"))),
                                         "parameters": {"w": 0.5, "arm": arm},
                                         "variables": {"theta": "theta_cmd", "heave_velocity": "hv",
                                                       "pitch_velocity": "pv", "speed": "U"}}
            scenario = scenario_from_dict(data)
            summary, dataset, _ = run_scenario(scenario, write=False)
            out[USER_FMU] = (scenario, summary, dataset)
        yield out


def _numbers(summary):
    return {k: v for k, v in summary.items() if isinstance(v, float) and not isinstance(v, bool)}


def test_no_key_is_the_bow_wing_head_sea_cases_unless_the_system_is_that_case(runs):
    paper_scenario, paper, _ = runs[PAPER]
    copied = {}
    for name, (scenario, s, _) in runs.items():
        assert s["status"] == "ok", (name, s.get("reason"))
        if name in (PAPER, USER_FMU):  # the user's FMU is the paper law itself: its run is the paper case's
            continue
        same_bare_hull = scenario.ship == paper_scenario.ship and scenario.sea == paper_scenario.sea
        if (scenario.propulsion.mode is not None and same_bare_hull and scenario.wing == paper_scenario.wing
                and scenario.controller == paper_scenario.controller):
            continue  # the paper case with its own propulsion: the surge acts on neither heave nor pitch
        for k, v in _numbers(s).items():
            if v == 0.0 or paper.get(k) != v or k in SET_UP:
                continue
            if same_bare_hull and ("without_foil" in k or "without_wing" in k):  # (the old name, until 0.2)
                continue  # the same hull in the same sea: the bare hull's numbers are the paper case's own
            copied.setdefault(name, []).append(k)
    assert not copied, copied


def test_the_runs_own_criteria_are_its_time_series(runs):
    from flapfoil.orchestrator.scenario import check_against_hull

    for name, (scenario, s, ds) in runs.items():
        keep = ds.time.values >= scenario.sea.ramp
        pitch = ds["pitch"].values[keep]
        assert s["pitch_rms_deg"] == pytest.approx(math.degrees(np.std(pitch)), rel=1e-9), name
        db = check_against_hull(scenario)
        x_r, length = db.rotation_centre[0], float(db.dataset.attrs["length_m"])
        for key, x in (("bow_vertical_acceleration_rms_g", 0.4 * length),
                       ("bridge_vertical_acceleration_rms_g", scenario.seakeeping.bridge_x)):
            a = ds["heave_acceleration"].values[keep] - (x - x_r) * ds["pitch_acceleration"].values[keep]
            assert s[key] == pytest.approx(np.std(a) / 9.80665, rel=1e-9), (name, key)
        if "pitch_without_wing" in ds:
            bare = ds["pitch_without_wing"].values[keep]
            assert s["pitch_rms_without_foil_deg"] == pytest.approx(math.degrees(np.std(bare)), rel=1e-9), name
    # the recorded acceleration is the motion's: the heave velocity's derivative, to 5 % in its spread
    scenario, s, ds = runs[PAPER]
    keep = ds.time.values >= scenario.sea.ramp
    derivative = np.gradient(ds["heave_velocity"].values, ds.time.values)[keep]
    assert np.std(ds["heave_acceleration"].values[keep]) == pytest.approx(np.std(derivative), rel=0.05)


def test_the_linear_reference_keys_only_for_the_systems_it_models(runs):
    from flapfoil.models.added_resistance import load_sections, sections_path_for
    from flapfoil.models.coupled_frequency_domain import coupled_raos
    from flapfoil.models.resistance_balance import mean_added_resistance_in_sea
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.sea import sea_components
    from flapfoil.orchestrator.kinds.wing import model_wing, wing_sections
    from flapfoil.orchestrator.scenario import check_against_hull

    for name, (scenario, s, _) in runs.items():
        assert ("added_resistance_N" in s) == (name in REFERENCE_SYSTEMS), (name, s["balance_note"])
        assert ("slamming_probability" in s) == (name in REFERENCE_SYSTEMS), name
        head_seas = scenario.sea.heading_deg == 180.0
        assert ("added_resistance_without_foil_N" in s) == head_seas, name
        if not head_seas:
            assert f"from {scenario.sea.heading_deg:g} deg" in s["balance_note"], name
        elif scenario.sea.kind != "calm":
            assert "no transfer functions from the run: the record after the ramp is " in s["balance_note"], name
            assert "reference_added_resistance_N" not in s, name  # the reference is a check beside the run's only
    # two foils: the reference of both wings, which the bow wing alone is not
    scenario = runs["two_foils_10p6kn"][0]
    db = check_against_hull(scenario)
    sim = CoSimulation(scenario, db)
    waves = sea_components(scenario, sim.length)
    sections = load_sections(sections_path_for("paper_ship", db.source))
    wings = [model_wing(sim, w) for w in wing_sections(sim).values()]

    def r_aw(ws):
        raos = coupled_raos(db, ws, [0.5] * len(ws), waves.omega)
        return mean_added_resistance_in_sea(sections, raos, sim.speed, sim.x_r, waves)

    reported = runs["two_foils_10p6kn"][1]["added_resistance_N"]
    assert reported == pytest.approx(r_aw(wings), rel=1e-9)
    assert abs(reported / r_aw(wings[:1]) - 1) > 0.01


def test_keys_left_out_are_named_in_the_balance_note(runs):
    for name, (_, s, _) in runs.items():
        for k in BALANCE_KEYS + COHERENCE_KEYS:
            if k not in s:
                assert k in s["balance_note"], (name, k, s["balance_note"])
            else:
                assert isinstance(s[k], float) and math.isfinite(s[k]), (name, k, s[k])


@pytest.mark.parametrize("name", ["state_feedback", USER_FMU])
def test_a_users_controller_gets_no_zero_for_the_balance(runs, name):
    if name not in runs:
        pytest.skip("the C controller needs gcc")
    s = runs[name][1]
    for k in ("thrust_share_of_resistance", "effective_power_saving_fraction", "added_resistance_N"):
        assert k not in s, (k, s.get(k))
        assert k in s["balance_note"]
    assert "paper law" in s["balance_note"] or "paper's law" in s["balance_note"]
    assert s["mean_thrust_N"] > 0 and set(RUN_CRITERIA) <= set(s)


def test_the_console_summary_shows_the_runs_modes_under_headings(runs, tmp_path, capsys):
    from flapfoil.orchestrator.cli import main

    assert main(["run", str(SCENARIOS / "vertical_foil_bow_quartering.yaml"), "--set", "simulation.duration=40",
                 "--set", "output.plots=false", "--out", str(tmp_path / "vf"), "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("vertical_foil_bow_quartering: ok;") and "from 150 deg" in lines[0]
    assert lines[1].startswith("mean thrust ") and " kN" in lines[1]
    assert lines[2].startswith("significant motions with / without the foils: roll ")
    headings = [line for line in lines if line.endswith(":") and not line.startswith(" ")]
    assert headings == ["thrust:", "motions:", "resistance and power:", "seakeeping criteria:", "run:"]
    rows = [line for line in lines if line.startswith("  ")]
    keys = {line.split()[0] for line in rows}
    assert {"roll_significant_deg", "sway_significant_m", "yaw_significant_deg", "pitch_rms_deg"} <= keys
    assert len({len(line) - len(line.split()[-1]) for line in rows}) == 1  # every value starts in one column
    assert any(line.startswith("note: ") and "150 deg" in line for line in lines)


def test_compare_aligns_its_columns_for_long_keys_and_groups_them(runs, tmp_path, capsys):
    from flapfoil.orchestrator.cli import main

    folders = []
    for name in (PAPER, "vertical_foil_bow_quartering", "two_foils_10p6kn"):
        folders.append(tmp_path / name)
        folders[-1].mkdir()
        (folders[-1] / "summary.json").write_text(json.dumps(runs[name][1]))
    assert main(["compare", *map(str, folders)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"[1] {PAPER}: ok;") and lines[1].startswith("    mean thrust")
    table = lines[3 * len(folders):]  # after each run's three-line headline
    rows = [line for line in table if not line.startswith("note") and not line.endswith(":")]
    header = rows[0]
    ends = [header.index(f"[{i}] ") + len(f"[{i}] {n}") for i, n in
            enumerate((PAPER, "vertical_foil_bow_quartering", "two_foils_10p6kn"), 1)]
    assert "  bow_vertical_acceleration_rms_without_foil_g" in [r[:46] for r in rows]
    for row in rows:
        assert len(row) == ends[-1], row
        for end in ends:  # every cell ends where its column's heading ends, a space before the next
            assert row[end - 1] != " " and (end == len(row) or row[end] == " "), row
    headings = [line for line in lines if line.endswith(":") and not line.startswith(" ")]
    assert headings == ["thrust:", "motions:", "resistance and power:", "seakeeping criteria:", "run:"]


def test_rao_with_the_wing_labels_each_peak(tmp_path, capsys):
    from flapfoil.orchestrator.cli import main

    assert main(["rao", "--wing", "--speeds-kn", "10.6", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    heave = next(line for line in out.splitlines() if "heave RAO |" in line)
    pitch = next(line for line in out.splitlines() if "pitch RAO |" in line)
    assert "[m/m]" in heave and "[-]" in pitch
    for line in (heave, pitch):
        assert "without the wing" in line and "with it" in line and "%" in line


def test_a_foreign_hull_gets_no_key_of_the_scenarios_database(runs, tmp_path):
    """A hull FMU from elsewhere (the PrescribedMotion FMU in the hull's role): ship.hull's database is not its
    hull, so its resistance and RAO keys are left out; the criteria come from its own recorded motion."""
    from flapfoil.orchestrator.fmu_cache import ensure_fmu
    from flapfoil.orchestrator.run import run_scenario
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

    motion = {"heave_amplitude": 0.4, "frequency": 1.1, "pitch_amplitude": 0.05, "phase": 1.5707963267948966}
    path = tmp_path / "prescribed_hull.yaml"
    path.write_text(
        f"extends: {SCENARIOS / 'paper_ss5_10p6kn.yaml'}\nsimulation: {{duration: 30, output_interval: 0.05}}\n"
        f"system:\n  units:\n    hull: {{fmu: {ensure_fmu('prescribed_motion')[0]}, role: hull,\n"
        f"            variables: {{hull_heave: heave}}, parameters: {json.dumps(motion)}}}\n"
        "    wing: {kind: wing}\n  connections:\n    - hull.hull_heave -> wing.heave\n    - hull -> wing\n")
    scenario = load_scenario(path)
    s, ds, _ = run_scenario(scenario, write=False)
    assert s["status"] == "ok"
    for k in BALANCE_KEYS:
        if k not in RUN_CRITERIA and k not in RUN_CRITERIA.values():
            assert k not in s and k in s["balance_note"], k
    keep = ds.time.values >= scenario.sea.ramp
    x_r = check_against_hull(scenario).rotation_centre[0]
    bow = ds["heave_acceleration"].values[keep] - (0.4 * 50.0 - x_r) * ds["pitch_acceleration"].values[keep]
    assert np.std(bow) > 0.01 and s["bow_vertical_acceleration_rms_g"] == pytest.approx(np.std(bow) / 9.80665, rel=1e-9)
