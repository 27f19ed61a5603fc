import json

import pytest

from flapfoil.models.constants import GRAVITY
from flapfoil.models.hull_geometry import (DEFAULT_HULL_SHAPE, PAPER_HYDROSTATICS, default_hull,
                                           fit_series60_like_parameters, form_hydrostatics_by_quadrature,
                                           hull_from_mesh_file, series60_like_form, wigley_form, wigley_hull)
from flapfoil.orchestrator.cli import main


@pytest.fixture(scope="module")
def paper_hull():
    return default_hull()


def test_default_hull_meets_the_paper_hydrostatics_via_cli(capsys):
    assert main(["hull", "info", "--json"]) == 0
    h = json.loads(capsys.readouterr().out)
    p = PAPER_HYDROSTATICS
    for key in ("displacement_volume_m3", "waterplane_area_m2", "waterplane_inertia_long_m4"):
        assert h[key] == pytest.approx(p[key], rel=0.02), key
    for key in ("lcf_m", "lcb_m", "kb_m"):
        assert h[key] == pytest.approx(p[key], abs=0.15), key
    assert h["bml_m"] == pytest.approx(p["bml_m"], rel=0.03)
    assert h["displacement_mass_kg"] == pytest.approx(512e3, rel=0.02)


def test_mesh_hydrostatics_agree_with_direct_quadrature_of_the_offsets(paper_hull):
    mesh = paper_hull.hydrostatics()
    quad = form_hydrostatics_by_quadrature(series60_like_form())
    for key in ("displacement_volume_m3", "waterplane_area_m2", "waterplane_inertia_long_m4"):
        assert mesh[key] == pytest.approx(quad[key], rel=0.01), key
    for key in ("lcf_m", "lcb_m", "kb_m"):
        assert mesh[key] == pytest.approx(quad[key], abs=0.03), key


def test_restoring_matrix_matches_the_textbook_formulas(paper_hull):
    h = paper_hull.hydrostatics()
    rho, g = paper_hull.rho, GRAVITY
    A, xf, V = h["waterplane_area_m2"], h["lcf_m"], h["displacement_volume_m3"]
    xr, zr = paper_hull.x_r, paper_hull.z_r
    zb, zg = h["kb_m"] - paper_hull.draught, paper_hull.vcg
    c = paper_hull.restoring_matrix()
    assert c[0, 0] == pytest.approx(rho * g * A, rel=1e-3)
    assert c[0, 1] == pytest.approx(-rho * g * A * (xf - xr), rel=1e-2)
    c55 = rho * g * (h["waterplane_inertia_long_m4"] + A * (xf - xr) ** 2) + rho * g * V * (zb - zr) - rho * V * g * (zg - zr)
    assert c[1, 1] == pytest.approx(c55, rel=2e-3)
    assert c[1, 1] == pytest.approx(rho * g * V * h["gml_m"], rel=0.01)


def test_mass_matrix_about_an_offset_rotation_centre():
    hull = wigley_hull("III", n_length=16, n_depth=4)
    from dataclasses import replace
    moved = replace(hull, rotation_centre=(0.5, 0.0))
    m = moved.mass
    M = moved.mass_matrix()
    dx, dz = hull.lcg - 0.5, hull.vcg
    assert M[0, 1] == pytest.approx(-m * dx) and M[1, 0] == M[0, 1]
    assert M[1, 1] == pytest.approx(m * (hull.pitch_radius_of_gyration**2 + dx**2 + dz**2))


def test_wigley_volume_matches_the_analytic_form():
    # (1 - zeta^2)(1 - xi^2)(1 + 0.2 xi^2): Cb = 2/3 * (1 - 0.8/3 - 0.04) = 0.46222
    h = wigley_hull("III", n_length=40, n_depth=10).hydrostatics()
    assert h["block_coefficient"] == pytest.approx(2 / 3 * (1 - 0.8 / 3 - 0.04), rel=0.01)
    q = form_hydrostatics_by_quadrature(wigley_form())
    assert q["displacement_volume_m3"] == pytest.approx(0.0780, rel=0.002)  # Journee's 0.0780 m^3


def test_default_shape_parameters_come_from_the_hydrostatic_fit():
    shape, hydro = fit_series60_like_parameters()
    committed = form_hydrostatics_by_quadrature(series60_like_form(shape=DEFAULT_HULL_SHAPE))
    for key, value in committed.items():
        assert hydro[key] == pytest.approx(value, rel=2e-3, abs=2e-3), key


def write_gdf(mesh, path):
    """A WAMIT GDF file of the half mesh with the y-symmetry flag (ISY = 1)."""
    half = mesh.half
    lines = ["wigley test mesh", "1.0 9.81", "0 1", f"{half.nb_faces}"]
    for face in half.faces:
        quad = list(face) if len(face) == 4 else list(face) + [face[-1]]
        lines += [" ".join(f"{c:.9f}" for c in half.vertices[v]) for v in quad]
    path.write_text("\n".join(lines) + "\n")


def test_any_mesh_file_capytaine_reads(tmp_path):
    hull = wigley_hull("III", n_length=20, n_depth=5)
    path = tmp_path / "wigley.gdf"
    write_gdf(hull.mesh, path)
    loaded = hull_from_mesh_file(path, kg=0.17)
    h = loaded.hydrostatics()
    assert h["displacement_volume_m3"] == pytest.approx(hull.displacement_volume, rel=1e-3)
    assert loaded.length == pytest.approx(3.0, rel=1e-6)
    assert loaded.beam == pytest.approx(0.3, rel=1e-3)
    assert loaded.draught == pytest.approx(0.1875, rel=1e-6)


def test_bad_hull_names_and_files_are_clear_errors(tmp_path, capsys):
    assert main(["hull", "info", "--hull", "no_such_hull"]) == 2
    assert "no_such_hull" in capsys.readouterr().err
    bad = tmp_path / "broken.stl"
    bad.write_text("this is not a mesh")
    assert main(["hull", "info", "--hull", str(bad)]) == 2
    assert "broken.stl" in capsys.readouterr().err
