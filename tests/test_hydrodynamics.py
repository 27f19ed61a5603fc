"""BEM database and frequency-domain RAOs against Journee's Wigley experiments (coarse meshes)."""

import math

import numpy as np
import pytest

from conftest import read_published_csv
from flapfoil.models.constants import GRAVITY
from flapfoil.models.hull_geometry import wigley_hull
from flapfoil.models.hydrodynamic_database import (HEAD_SEAS, HydrodynamicDatabase, build_database, load_database,
                                                   read_wamit, save_database, strip_theory_speed_correction)
from flapfoil.models.seakeeping import response_amplitude_operators

L = 3.0
FN02 = 0.2 * math.sqrt(GRAVITY * L)


def omega_of(lambda_over_L):
    return np.sqrt(2 * math.pi * GRAVITY / (np.asarray(lambda_over_L) * L))


@pytest.fixture(scope="module")
def wigley3():
    return wigley_hull("III", n_length=24, n_depth=6)


@pytest.fixture(scope="module")
def databases(wigley3):
    lam = [1.0, 1.25, 1.5, 2.0, 20.0]
    om = omega_of(lam)
    return {tr: HydrodynamicDatabase.from_capytaine_dataset(
        build_database(wigley3, om, [0.0, FN02], treatment=tr, progress=False)) for tr in ("strip", "capytaine")}


def test_zero_speed_raos_match_journee_table10(databases):
    rows = [r for r in read_published_csv("wigley_zero_speed_table10.csv") if r["model"] == "III"]
    lam = np.array([r["lambda_over_L"] for r in rows])
    rao = response_amplitude_operators(databases["strip"], 0.0, omega_of(lam), length=L)
    for r, heave, pitch in zip(rows, rao.heave_rao.values, rao.pitch_rao.values):
        assert heave == pytest.approx(r["heave_za_over_zeta"], rel=0.10), r
        assert pitch == pytest.approx(r["pitch_theta_over_k_zeta"], rel=0.10), r


@pytest.mark.parametrize("treatment", ["strip", "capytaine"])
def test_long_waves_heave_follows_and_pitch_follows_the_slope(databases, treatment):
    # eta = Re(a e^{i(wt + kx)}): the hull heaves with a and pitches bow-down by -i k a (e^{+iwt}),
    # which fixes the sign of the time-convention conversion.
    for U in (0.0, FN02):
        rao = response_amplitude_operators(databases[treatment], U, omega_of([20.0]), length=L)
        k = rao.omega.values[0] ** 2 / GRAVITY
        assert complex(rao.heave.values[0]) == pytest.approx(1.0, abs=0.03)
        assert complex(rao.pitch.values[0]) / k == pytest.approx(-1j, abs=0.05)


def test_forward_speed_heave_rao_matches_journee_at_fn02_with_the_chosen_treatment(databases):
    rows = read_published_csv("wigley3_fn020_heave_rao.csv")
    lam = np.array([r["lambda_over_L"] for r in rows])
    measured = np.array([r["heave_za_over_zeta"] for r in rows])
    errors = {}
    for tr, db in databases.items():
        rao = response_amplitude_operators(db, FN02, omega_of(lam), length=L)
        errors[tr] = np.abs(rao.heave_rao.values / measured - 1)
    assert np.all(errors["strip"] < 0.10), errors
    # the default treatment is the one closer to the experiment (docs/hull_pipeline.md)
    assert errors["strip"].max() < errors["capytaine"].max()


def test_strip_theory_speed_terms_agree_in_sign_with_capytaine_forward_speed(databases):
    # two independent forward-speed treatments: the coupling terms they add must have the same sign and size order
    s, c = databases["strip"], databases["capytaine"]
    _, A0, B0 = s.radiation(0.0)
    for db in (s, c):
        _, A, B = db.radiation(FN02)
        dA, dB = A[1:] - A0[1:], B[1:] - B0[1:]  # the four short waves (index 0 is the long wave)
        assert np.all(dA[:, 0, 1] < 0) and np.all(dA[:, 1, 0] > 0)
        assert np.all(dB[:, 0, 1] > 0) and np.all(dB[:, 1, 0] < 0)
    _, As, Bs = s.radiation(FN02)
    _, Ac, Bc = c.radiation(FN02)
    ratio = (Bc[1:, 0, 1] - B0[1:, 0, 1]) / (Bs[1:, 0, 1] - B0[1:, 0, 1])
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_strip_theory_correction_formulas():
    a0 = np.array([[2.0, 0.1], [0.1, 5.0]])
    b0 = np.array([[3.0, 0.2], [0.2, 7.0]])
    a, b = strip_theory_speed_correction(a0, b0, 2.0, 1.5)
    assert a[0, 1] == pytest.approx(0.1 - 1.5 * 3.0 / 4.0) and a[1, 0] == pytest.approx(0.1 + 1.5 * 3.0 / 4.0)
    assert b[0, 1] == pytest.approx(0.2 + 1.5 * 2.0) and b[1, 0] == pytest.approx(0.2 - 1.5 * 2.0)
    assert a[1, 1] == pytest.approx(5.0 + 2.25 * 2.0 / 4.0) and b[1, 1] == pytest.approx(7.0 + 2.25 * 3.0 / 4.0)
    assert a[0, 0] == 2.0 and b[0, 0] == 3.0


def test_database_round_trips_through_netcdf(databases, tmp_path):
    db = databases["strip"]
    path = save_database(db.dataset, tmp_path / "db.nc")
    back = load_database(path)
    np.testing.assert_allclose(back.excitation(FN02), db.excitation(FN02), rtol=1e-12)
    np.testing.assert_allclose(back.radiation(FN02)[1], db.radiation(FN02)[1], rtol=1e-12)
    np.testing.assert_allclose(back.mass_matrix(), db.mass_matrix())
    assert back.dataset.attrs["forward_speed_treatment"] == "strip"
    with pytest.raises(ValueError, match=r"speed = 17.49 kn \(9 m/s\): outside the speeds of .* expected 0 to "
                                         r"2.109 kn \(0 to 1.085 m/s\)"):
        back.at_speed(9.0)


def test_wamit_reader_undoes_capytaine_wamit_export(tmp_path):
    # Capytaine's own WAMIT writer (an independent implementation) writes e^{+iwt}; reading it back must
    # give Capytaine's e^{-iwt} dataset again.
    import capytaine as cpt
    from capytaine.io.wamit import export_to_wamit

    mesh = cpt.mesh_sphere(radius=1.0, center=(0, 0, 0), resolution=(8, 12)).immersed_part()
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)), center_of_mass=(0, 0, -0.2))
    body.mass = body.disp_mass(rho=1025.0)
    omegas = [1.0, 2.0]
    problems = [cpt.RadiationProblem(body=body, omega=w, radiating_dof=d, rho=1025.0) for w in omegas for d in body.dofs]
    problems += [cpt.DiffractionProblem(body=body, omega=w, wave_direction=HEAD_SEAS, rho=1025.0) for w in omegas]
    results = cpt.BEMSolver().solve_all(problems, progress_bar=False)
    ds = cpt.assemble_dataset(results, hydrostatics=True)
    prefix = tmp_path / "sphere"
    export_to_wamit(ds, str(prefix), exports=("1", "3", "hst"))
    db = read_wamit(prefix, rho=1025.0)
    dofs = ["Heave", "Pitch"]
    ref_exc = np.conj(ds.excitation_force.sel(wave_direction=HEAD_SEAS, influenced_dof=dofs).values)
    np.testing.assert_allclose(db.excitation(0.0), ref_exc, rtol=1e-4, atol=1e-6 * np.abs(ref_exc).max())
    ref_a = ds.added_mass.sel(influenced_dof=dofs, radiating_dof=dofs).values
    ref_b = ds.radiation_damping.sel(influenced_dof=dofs, radiating_dof=dofs).values
    _, a, b = db.radiation(0.0)
    np.testing.assert_allclose(a, ref_a, rtol=1e-4, atol=1e-6 * np.abs(ref_a).max())
    np.testing.assert_allclose(b, ref_b, rtol=1e-4, atol=1e-6 * np.abs(ref_b).max())
    ref_c = ds.hydrostatic_stiffness.sel(influenced_dof=dofs, radiating_dof=dofs).values
    np.testing.assert_allclose(db.restoring_matrix(), ref_c, rtol=1e-4, atol=1e-6 * np.abs(ref_c).max())


def test_wamit_excitation_line_is_read_in_the_plus_i_omega_t_convention(tmp_path):
    # One hand-written line: WAMIT's Re/Im are the e^{+iwt} amplitude; flapfoil's accessor returns it unchanged.
    (tmp_path / "box.1").write_text("  6.283185   3   3  1.0  2.0\n")
    (tmp_path / "box.3").write_text("  6.283185   180.0   3  2.236  63.43  1.0  2.0\n")
    db = read_wamit(tmp_path / "box", rho=1000.0, length_scale=2.0)
    assert db.excitation(0.0)[0, 0] == pytest.approx((1.0 + 2.0j) * 1000.0 * GRAVITY * 4.0)
    _, a, b = db.radiation(0.0)
    assert a[0, 0, 0] == pytest.approx(1.0 * 1000.0 * 8.0)
    assert b[0, 0, 0] == pytest.approx(2.0 * 1000.0 * 1.0 * 8.0)
    # stored in Capytaine's e^{-iwt}: the conjugate
    assert complex(db.dataset.excitation_force.values[0, 0, 0, 0]) == pytest.approx((1.0 - 2.0j) * 1000.0 * GRAVITY * 4.0)
