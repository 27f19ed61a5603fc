"""The hull's form as the calm-water resistance takes it: the mesh's, the paper's wetted surface, or the
scenario's ``ship.form`` (docs/hull_pipeline.md, "Calm-water resistance")."""

from pathlib import Path

import pytest
from fmu_helpers import session_fmu_cache

from flapfoil.models.calm_water_resistance import builtin_particulars, form_sensitivity, holtrop_mennen, with_form
from flapfoil.models.constants import KNOT
from flapfoil.models.resistance_balance import PAPER_WETTED_SURFACE_M2, hull_particulars

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "paper_ss5_10p6kn.yaml"


@pytest.fixture(scope="module")
def paper_db():
    from flapfoil.models.hydrodynamic_database import default_database_path, load_database

    return load_database(default_database_path("paper_ship"))


def test_the_paper_ship_runs_with_the_mesh_form_and_the_published_wetted_surface(paper_db):
    p = hull_particulars(paper_db)
    mesh = builtin_particulars("paper_ship")
    assert p.wetted_surface == PAPER_WETTED_SURFACE_M2 and mesh.wetted_surface == pytest.approx(425.1, abs=0.1)
    # the V-sectioned mesh: C_M 0.80, C_P 0.669, far from a Series 60 of the same C_B (C_M about 0.98)
    assert p.midship_coefficient == pytest.approx(0.796, abs=5e-4)
    assert p.prismatic_coefficient == pytest.approx(0.669, abs=5e-4)
    # recorded: 21.61 / 40.87 kN at 10.6 / 12.9 kn (python -m flapfoil.models.calm_water_resistance)
    r = [holtrop_mennen(p, kn * KNOT)["total_N"] for kn in (10.6, 12.9)]
    assert r == pytest.approx([21613.4, 40870.0], rel=2e-4)


def test_a_prismatic_coefficient_gives_the_midship_coefficient_at_the_hulls_block_coefficient(paper_db):
    p = hull_particulars(paper_db)
    q = hull_particulars(paper_db, form={"prismatic_coefficient": 0.54})
    assert q.block_coefficient == p.block_coefficient
    assert q.midship_coefficient == pytest.approx(p.block_coefficient / 0.54, rel=1e-12)
    assert q.prismatic_coefficient == pytest.approx(0.54, rel=1e-12)
    # the same form given by its C_M is the same particulars
    assert hull_particulars(paper_db, form={"midship_coefficient": q.midship_coefficient}) == q
    # a fuller midship section (lower C_P) lowers the wave resistance, the friction is unchanged
    r0, r1 = (holtrop_mennen(x, 12.9 * KNOT) for x in (p, q))
    assert r1["wave_N"] < 0.6 * r0["wave_N"] and r1["friction_N"] == pytest.approx(r0["friction_N"], rel=1e-12)
    assert hull_particulars(paper_db, form={"wetted_surface": "mesh"}).wetted_surface == \
        builtin_particulars("paper_ship").wetted_surface


def test_a_form_the_hull_cannot_have_is_refused_naming_the_key():
    p = builtin_particulars("paper_ship")
    with pytest.raises(ValueError, match=r"prismatic_coefficient = 0.4: gives C_M = C_B / C_P = 1.33.*expected C_P >= C_B"):
        with_form(p, prismatic_coefficient=0.4)
    with pytest.raises(ValueError, match="expected one of them"):
        with_form(p, prismatic_coefficient=0.6, midship_coefficient=0.9)
    with pytest.raises(ValueError, match=r"form keys \['cm'\]"):
        with_form(p, cm=0.9)


def test_the_sensitivity_table_starts_from_the_run_form():
    rows = form_sensitivity((10.6, 12.9))
    label, p, r = rows[0]
    assert label.startswith("as run") and p == replace_surface(builtin_particulars("paper_ship"))
    assert r == [holtrop_mennen(p, kn * KNOT) for kn in (10.6, 12.9)]
    series60 = next(r for label, _, r in rows if label.startswith("Series-60 C_M (C_P"))
    assert all(s["total_N"] < a["total_N"] for s, a in zip(series60, r))


def replace_surface(p):
    from dataclasses import replace

    return replace(p, wetted_surface=PAPER_WETTED_SURFACE_M2)


def test_ship_form_in_a_scenario_and_its_errors():
    from flapfoil.orchestrator.scenario import ScenarioError, check_against_hull, load_scenario

    s = load_scenario(SCENARIO, ["ship.form.prismatic_coefficient=0.54", "ship.form.wetted_surface=mesh"])
    assert s.ship.form.overrides() == {"prismatic_coefficient": 0.54, "wetted_surface": "mesh"}
    assert load_scenario(SCENARIO).ship.form.overrides() == {}
    with pytest.raises(ScenarioError, match="midship_coefficient or prismatic_coefficient, not both"):
        load_scenario(SCENARIO, ["ship.form.prismatic_coefficient=0.54", "ship.form.midship_coefficient=0.9"])
    with pytest.raises(ScenarioError, match=r"ship.form.wetted_surface' = -3.*expected a wetted surface > 0"):
        load_scenario(SCENARIO, ["ship.form.wetted_surface=-3"])
    with pytest.raises(ScenarioError, match=r"ship.form.midship_coefficient' = 1.2"):
        load_scenario(SCENARIO, ["ship.form.midship_coefficient=1.2"])
    # C_P below the hull's C_B needs the hull's data: refused before anything runs, naming the key
    bad = load_scenario(SCENARIO, ["ship.form.prismatic_coefficient=0.4"])
    with pytest.raises(ScenarioError, match=r"key 'ship.form' \(prismatic_coefficient = 0.4\).*expected C_P >= C_B"):
        check_against_hull(bad, "bad.yaml")


@pytest.fixture()
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def test_a_run_takes_the_scenarios_form_for_its_calm_water_resistance(fmu_cache, paper_db):
    from flapfoil.orchestrator.run import run_scenario
    from flapfoil.orchestrator.scenario import load_scenario

    calm = ["simulation.duration=30", "sea.kind=calm", "simulation.compare_without_wing=false"]
    form = ["ship.form.midship_coefficient=0.98", "ship.form.wetted_surface=mesh"]
    s = run_scenario(load_scenario(SCENARIO, calm + form), write=False)[0]
    expected = holtrop_mennen(hull_particulars(paper_db, form={"midship_coefficient": 0.98,
                                                               "wetted_surface": "mesh"}), 10.6 * KNOT)["total_N"]
    assert s["calm_water_resistance_N"] == pytest.approx(expected, rel=1e-6)  # the sections file's particulars
    assert s["calm_water_resistance_N"] == pytest.approx(20874.2, rel=1e-5)  # recorded (the docs' table: 20.87 kN)
