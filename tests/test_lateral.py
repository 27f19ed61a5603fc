"""Sway-roll-yaw: BEM database at any heading, strip-theory speed terms, roll period, RAO, decay, Ikeda damping."""

import math

import numpy as np
import pytest

from flapfoil.models.constants import GRAVITY, KNOT
from flapfoil.models.hull_geometry import PAPER_HYDROSTATICS as P
from flapfoil.models.hull_geometry import default_hull, series60_like_form
from flapfoil.models.hydrodynamic_database import HydrodynamicDatabase, build_database, strip_theory_speed_correction
from flapfoil.models.lateral_hydrodynamics import (FIVE_DOFS, LateralDatabase, LateralMassProperties,
                                                   build_lateral_database, load_lateral_database,
                                                   save_lateral_database, strip_theory_lateral_speed_correction,
                                                   transverse_metacentric_height)
from flapfoil.models.lateral_seakeeping import (damping_from_decay, lateral_raos, roll_decay, roll_extrema,
                                                roll_inertia, roll_mode, roll_natural_frequency,
                                                roll_period_formula)
from flapfoil.models.roll_damping import (IkedaRollDamping, LinearRollDamping, critical_fraction,
                                          wetted_surface_of_form)

U_PAPER = 10.6 * KNOT
OMEGAS = np.array([0.35, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.6, 2.0])


@pytest.fixture(scope="module")
def coarse_hull():
    return default_hull(n_length=12, n_depth=3)


@pytest.fixture(scope="module")
def lateral_db(coarse_hull):
    ds = build_lateral_database(coarse_hull, OMEGAS, headings_deg=(90, 150, 180),
                                radiation_omegas=OMEGAS, progress=False, lid=False)
    return LateralDatabase(ds)


def test_lateral_speed_terms_are_the_heave_pitch_ones_with_pitch_bow_up_and_heave_as_sway():
    # yaw (bow to port) is pitch taken bow up, with heave -> sway: the two implementations must agree
    rng = np.random.default_rng(3)
    a0, b0 = rng.normal(size=(3, 3)) * 1e5, rng.normal(size=(3, 3)) * 1e4
    a0, b0 = a0 + a0.T, b0 + b0.T
    we, U = 1.3, 5.0
    a, b = strip_theory_lateral_speed_correction(a0, b0, we, U)
    flip = np.diag([1.0, -1.0])  # (heave, pitch bow down) -> (sway, yaw bow up)
    s = [0, 2]  # sway, yaw
    ah, bh = strip_theory_speed_correction(flip @ a0[np.ix_(s, s)] @ flip, flip @ b0[np.ix_(s, s)] @ flip, we, U)
    np.testing.assert_allclose(a[np.ix_(s, s)], flip @ ah @ flip, rtol=1e-13)
    np.testing.assert_allclose(b[np.ix_(s, s)], flip @ bh @ flip, rtol=1e-13)
    # roll-yaw: the roll force of the yaw potential's speed part is the roll force of sway's
    assert a[1, 2] == pytest.approx(a0[1, 2] + U * b0[1, 0] / we**2)
    assert b[1, 2] == pytest.approx(b0[1, 2] - U * a0[1, 0])
    assert a[2, 1] == pytest.approx(a0[2, 1] - U * b0[0, 1] / we**2)
    assert b[2, 1] == pytest.approx(b0[2, 1] + U * a0[0, 1])
    np.testing.assert_array_equal(a[:2, :2], a0[:2, :2])  # sway and roll carry no speed term
    np.testing.assert_array_equal(b[:2, :2], b0[:2, :2])


def test_database_symmetry_mirror_and_round_trip(lateral_db, tmp_path):
    db = lateral_db
    beam = db.excitation(0.0, 90.0, dofs=FIVE_DOFS)
    head = db.excitation(0.0, 180.0, dofs=FIVE_DOFS)
    # a centre-plane-symmetric hull: head seas excite no sway, roll or yaw (to the mesh's symmetry: Capytaine
    # mirrors a non-planar quad with its vertices reversed, so its centre and normal differ slightly)
    for j in (0, 2, 4):
        assert np.abs(head[:, j]).max() < 1e-2 * np.abs(beam[:, j]).max()
    # waves from port (270 deg) are the mirror of waves from starboard: lateral modes change sign
    np.testing.assert_allclose(db.excitation(0.0, 270.0, dofs=FIVE_DOFS), beam * np.array([-1, 1, -1, 1, -1]))
    with pytest.raises(ValueError, match="heading_deg = 100.0: not in the lateral database.*expected one of 90, 150, 180"):
        db.excitation(0.0, 100.0)
    back = load_lateral_database(save_lateral_database(db.dataset, tmp_path / "lat.nc"))
    np.testing.assert_array_equal(back.excitation(U_PAPER, 150.0), db.excitation(U_PAPER, 150.0))
    np.testing.assert_array_equal(back.radiation(U_PAPER, [1.2])[1], db.radiation(U_PAPER, [1.2])[1])


def test_heave_pitch_excitation_agrees_with_the_head_sea_database_builder(coarse_hull, lateral_db):
    # two builders, one physics: the lateral database's heave and pitch excitation in head seas, speed term
    # included, equals the heave-pitch database's (strip treatment)
    w = OMEGAS[[1, 4, 7]]
    hp = HydrodynamicDatabase.from_capytaine_dataset(
        build_database(coarse_hull, w, [0.0, U_PAPER], treatment="strip", progress=False, lid=False))
    for U in (0.0, U_PAPER):
        ours = lateral_db.excitation(U, 180.0, w, dofs=("Heave", "Pitch"))
        np.testing.assert_allclose(ours, hp.excitation(U), rtol=1e-6)


def test_roll_restoring_and_mass_properties(coarse_hull, lateral_db):
    m = coarse_hull.mass
    assert lateral_db.restoring_matrix()[1, 1] == pytest.approx(m * GRAVITY * 0.9, rel=1e-12)
    assert lateral_db.mass_matrix()[1, 1] == pytest.approx(m * (0.32 * P["beam_m"]) ** 2, rel=1e-12)
    # the form's own GM (KB + BM - KG on the fine mesh) is close to the paper's 0.9 m
    assert transverse_metacentric_height(default_hull()) == pytest.approx(0.9, abs=0.05)
    with pytest.raises(ValueError, match="gm = -0.1: expected a metacentric height > 0 m"):
        LateralMassProperties(-0.1, 2.0, 11.0)


def test_roll_natural_period_matches_the_formula(lateral_db):
    # roll alone: the model's resonance is 2 pi sqrt((I44 + A44) / (rho g V GM)) within 2 %
    for U in (0.0, U_PAPER):
        wn = roll_natural_frequency(lateral_db, U, coupled=False)
        assert 2 * math.pi / wn == pytest.approx(roll_period_formula(lateral_db, wn, U), rel=0.02)
    # with sway and yaw free (the ship in the sea) the period is shorter: the sway-roll coupling A24 takes
    # inertia off roll (docs/lateral_motions.md gives both for the paper's ship)
    wc = roll_natural_frequency(lateral_db, 0.0, coupled=True)
    assert wc > roll_natural_frequency(lateral_db, 0.0, coupled=False)


def test_free_coupled_roll_oscillates_at_the_coupled_natural_frequency(lateral_db):
    # time domain, independent of the Schur complement: integrate the undamped sway-roll-yaw equations with
    # (M + A) at w_n from an initial heel and count the roll period
    from scipy.integrate import solve_ivp

    wn = roll_natural_frequency(lateral_db, 0.0, coupled=True)
    A, _ = lateral_db.radiation(0.0, [wn])
    MA, C = lateral_db.mass_matrix() + A[0], lateral_db.restoring_matrix()
    inv = np.linalg.inv(MA)

    def rhs(_, y):
        return np.r_[y[3:], -inv @ (C @ y[:3])]

    T = 2 * math.pi / wn
    t = np.linspace(0, 10 * T, 20001)
    sol = solve_ivp(rhs, (0, t[-1]), [0, 0.1, 0, 0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-12)
    roll = sol.y[1]
    up = np.flatnonzero((roll[:-1] < 0) & (roll[1:] >= 0))
    period = float(np.mean(np.diff(t[up])))
    assert period == pytest.approx(T, rel=2e-3)
    # damped: the free ship's roll decays at the roll mode's fraction of critical (BEM damping matrix + viscous)
    bv = 1e5
    wd, zeta = roll_mode(lateral_db, 0.0, viscous_roll_damping=bv)
    _, B = lateral_db.radiation(0.0, [wn])
    Bt = B[0] + np.diag([0.0, bv, 0.0])

    def damped(_, y):
        return np.r_[y[3:], -inv @ (C @ y[:3] + Bt @ y[3:])]

    sol = solve_ivp(damped, (0, t[-1]), [0, 0.1, 0, 0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-13)
    tt, amp = roll_extrema(t, sol.y[1])
    # log decrement per half cycle after the sway transient: pi zeta / sqrt(1 - zeta^2)
    delta = np.mean(np.log(amp[2:-1] / amp[3:]))
    assert delta / math.pi / math.sqrt(1 + (delta / math.pi) ** 2) == pytest.approx(zeta, rel=0.03)
    assert 2 * float(np.mean(np.diff(tt[2:]))) == pytest.approx(2 * math.pi / wd, rel=3e-3)


def test_beam_sea_roll_rao_peaks_at_the_natural_frequency(lateral_db):
    wn = roll_natural_frequency(lateral_db, U_PAPER, coupled=True)
    w = np.linspace(0.8, 1.6, 801)
    ikeda = IkedaRollDamping.from_form(series60_like_form(P["length_m"], P["beam_m"], P["draught_m"]), 0.533, 1.0)
    bv = ikeda.equivalent_linear(wn, math.radians(5.0), U_PAPER)
    for damping in (0.0, bv):
        rao = lateral_raos(lateral_db, U_PAPER, 90.0, w, viscous_roll_damping=damping)
        # beam seas: w_e = w exactly, whatever the speed
        np.testing.assert_array_equal(rao.encounter_omega.values, w)
        peak = w[np.argmax(np.abs(rao["roll"].values))]
        assert peak == pytest.approx(wn, rel=0.02)
    # long beam waves: the hull sways with the water's orbit (-i a) and rolls with the wave slope's phase (-i k a)
    rao = lateral_raos(lateral_db, 0.0, 90.0, [0.35])
    assert complex(rao["sway"].values[0]) == pytest.approx(-1j, abs=0.1)
    assert abs(np.angle(complex(rao["roll"].values[0]) / -1j)) < 0.1


def test_roll_decay_gives_back_the_damping_put_in(lateral_db):
    wn = roll_natural_frequency(lateral_db, U_PAPER, coupled=False)
    inertia = roll_inertia(lateral_db, U_PAPER, wn, coupled=False)
    c44 = float(lateral_db.restoring_matrix()[1, 1])
    wave = float(lateral_db.radiation(U_PAPER, [wn])[1][0, 1, 1])
    # equivalent linear damping (user's fraction of critical): Froude's analysis returns it, and no quadratic part
    b_user = LinearRollDamping(critical_fraction=0.05).value(inertia, c44)
    assert critical_fraction(b_user, inertia, c44) == pytest.approx(0.05, rel=1e-12)
    t, phi = roll_decay(inertia, c44, b_user, heel=math.radians(15))
    b1, b2, _ = damping_from_decay(t, phi, inertia, c44)
    assert b1 == pytest.approx(b_user, rel=0.01)
    assert abs(b2) * math.radians(15) * wn < 0.01 * b_user
    # Ikeda's: friction + lift linear, eddy quadratic, plus the BEM wave damping
    ikeda = IkedaRollDamping.from_form(series60_like_form(P["length_m"], P["beam_m"], P["draught_m"]), 0.533, 1.0)
    for U in (0.0, U_PAPER):
        lin, quad = ikeda.linear_and_quadratic(wn, U)
        lin += wave
        t, phi = roll_decay(inertia, c44, lin, quad, heel=math.radians(20), duration=40 * 2 * math.pi / wn)
        b1, b2, _ = damping_from_decay(t, phi, inertia, c44)
        assert b1 == pytest.approx(lin, rel=0.03)
        assert b2 == pytest.approx(quad, rel=0.05)


def test_ikeda_components_behave_as_the_method_says():
    form = series60_like_form(P["length_m"], P["beam_m"], P["draught_m"])
    hull = default_hull()
    og = -hull.vcg
    ikeda = IkedaRollDamping.from_form(form, 0.533, og)
    # the form's wetted surface by quadrature equals the mesh's
    assert ikeda.wetted_surface == pytest.approx(float(np.sum(hull.mesh.immersed_part().faces_areas)), rel=0.005)
    # Kato's r_f (OG positive down) is the mean distance from the roll axis to the hull surface
    m = hull.mesh.immersed_part()
    r = np.hypot(m.faces_centers[:, 1], m.faces_centers[:, 2] - hull.vcg)
    assert ikeda.friction_radius == pytest.approx(float(np.sum(r * m.faces_areas) / np.sum(m.faces_areas)), rel=0.05)
    w, a = 1.25, math.radians(5)
    zero, fast = ikeda.components(w, a, 0.0), ikeda.components(w, a, U_PAPER)
    assert zero["lift"] == 0.0 and fast["lift"] > 0
    assert fast["lift"] == pytest.approx(2 * ikeda.components(w, a, U_PAPER / 2)["lift"], rel=1e-12)
    assert fast["eddy"] < 0.5 * zero["eddy"]  # eddies are swept away at speed
    assert fast["friction"] > zero["friction"]
    # friction is linear in the roll velocity (independent of the amplitude), eddy making quadratic
    twice = ikeda.components(w, 2 * a, 0.0)
    assert twice["friction"] == pytest.approx(zero["friction"], rel=1e-12)
    assert twice["eddy"] == pytest.approx(2 * zero["eddy"], rel=1e-12)
    b1, b2 = ikeda.linear_and_quadratic(w, U_PAPER)
    assert b1 + 8 / (3 * math.pi) * w * a * b2 == pytest.approx(ikeda.equivalent_linear(w, a, U_PAPER), rel=1e-12)
    assert wetted_surface_of_form(form) == pytest.approx(ikeda.wetted_surface)
    with pytest.raises(ValueError, match="give exactly one of b44"):
        LinearRollDamping()


def test_the_committed_paper_ship_database_loads_and_its_beam_sea_roll_peaks_at_the_natural_frequency():
    from flapfoil.models.lateral_hydrodynamics import default_lateral_database_path

    path = default_lateral_database_path("paper_ship")
    assert path.stat().st_size < 1_000_000
    db = load_lateral_database(path)
    assert db.dataset.attrs["gm_m"] == 0.9 and db.dataset.attrs["n_panels"] == 1100
    np.testing.assert_allclose(db.headings_deg, np.arange(0, 181, 15), atol=1e-12)
    wn = roll_natural_frequency(db, U_PAPER, coupled=True)
    w = np.linspace(0.9, 1.6, 701)
    peak = w[np.argmax(np.abs(lateral_raos(db, U_PAPER, 90.0, w, viscous_roll_damping=1e5)["roll"].values))]
    assert peak == pytest.approx(wn, rel=0.02)


def test_vertical_foil_mean_thrust_of_the_linear_reference_is_the_time_average_of_the_foil_model(lateral_db):
    # one small regular wave at 150 deg: drive OrientedFoil (the time-domain force model) with the hull motion of
    # the frequency-domain solution and the wave's own transverse velocity; its cycle-mean thrust and roll moment
    # amplitude are the linear reference's
    from flapfoil.models.lateral_seakeeping import lateral_sea_statistics, vertical_foil_terms
    from flapfoil.models.oriented_foil import HullMotion, OrientedFoil
    from flapfoil.models.waves import RegularWave

    a = 0.01
    wave = RegularWave(2 * a, 1.0, 0.0, 0.0, heading_deg=150.0).components()
    foil = OrientedFoil(position=(0.0, 0.0, -6.0), dihedral_deg=90.0, speed=U_PAPER, rotation_centre=(-0.264, -1.0))
    stats = lateral_sea_statistics(lateral_db, wave, U_PAPER, viscous_roll_damping=1e5, foil=foil)
    d, c, f = vertical_foil_terms(lateral_db, foil, 0.5, wave.omega, U_PAPER, 150.0)
    rao = lateral_raos(lateral_db, U_PAPER, 150.0, wave.omega, viscous_roll_damping=1e5, extra_damping=d,
                       extra_stiffness=c, extra_excitation=f)
    q = a * np.array([complex(rao[n].values[0]) for n in ("sway", "roll", "yaw")])
    we = float(rao.encounter_omega.values[0])
    t = np.linspace(0, 2 * math.pi / we, 400, endpoint=False)
    ph = np.exp(1j * we * t)
    disp, vel = np.real(np.outer(ph, q)), np.real(np.outer(1j * we * ph, q))
    _, vy, vz = wave.orbital_velocity(t, *foil.position, speed=U_PAPER, ramped=False)
    thrust, roll = [], []
    for k in range(t.size):
        m = HullMotion((disp[k, 0], 0, disp[k, 1], 0, disp[k, 2]), (vel[k, 0], 0, vel[k, 1], 0, vel[k, 2]))
        zn_dot = foil.kinematics(m, 0.0).heave_velocity
        out = foil.forces(m, 0.5 * math.atan(zn_dot / U_PAPER), incident_velocity=(vy[k], vz[k]))
        thrust.append(out["thrust"])
        roll.append(out["roll_moment"])
    assert np.mean(thrust) == pytest.approx(stats["foil_mean_thrust_N"], rel=0.01)
    assert np.std(roll) == pytest.approx(stats["foil_roll_moment_rms_N_m"], rel=0.01)
    assert stats["foil_mean_thrust_N"] > 0


def test_lateral_radiation_fit_is_stable_accurate_and_keeps_the_roll_rao():
    import json

    from flapfoil.models.lateral_hydrodynamics import default_lateral_database_path
    from flapfoil.models.radiation_fit import HullFit, fit_lateral

    db = load_lateral_database(default_lateral_database_path("paper_ship"))
    for U in (0.0, U_PAPER):
        fit = fit_lateral(db, U, heading_deg=90.0)
        r = fit.report
        assert r["max_pole_real_part"] < 0
        assert np.max(r["added_mass_relative_error"]) < 0.02 and np.max(r["damping_relative_error"]) < 0.02
        # the speed terms sit in the yaw row and column only
        assert all(r["entries"][k]["constrained_K0_zero"] for k in ("Sway-Sway", "Sway-Roll", "Roll-Sway", "Roll-Roll"))
        assert all(r["entries"][k]["constrained_K0_zero"] == (U == 0.0) for k in ("Sway-Yaw", "Yaw-Yaw", "Roll-Yaw"))
        back = HullFit.from_dict(json.loads(json.dumps(fit.to_dict())))
        assert back.dofs == ("Sway", "Roll", "Yaw")
        # the beam-sea roll RAO with the fitted A(w), B(w) is the database's
        w = np.linspace(1.0, 1.5, 101)
        a_fit, b_fit = back.added_mass_and_damping(w)
        M, C = db.mass_matrix(), db.restoring_matrix()
        bv = np.diag([0.0, 1e5, 0.0])
        Z = -(w[:, None, None] ** 2) * (M + a_fit) + 1j * w[:, None, None] * (b_fit + bv) + C
        roll_fit = np.linalg.solve(Z, db.excitation(U, 90.0, w)[..., None])[:, 1, 0]
        roll_db = lateral_raos(db, U, 90.0, w, viscous_roll_damping=1e5)["roll"].values
        assert np.max(np.abs(roll_fit - roll_db)) < 0.02 * np.max(np.abs(roll_db))
    assert fit.to_dict()["dofs"] == ["Sway", "Roll", "Yaw"]  # heave-pitch fits keep their layout (no 'dofs')


def test_heave_pitch_raos_at_any_heading_from_the_two_databases():
    from flapfoil.models.hydrodynamic_database import default_database_path, load_database
    from flapfoil.models.lateral_hydrodynamics import default_lateral_database_path
    from flapfoil.models.lateral_seakeeping import vertical_raos_at_heading
    from flapfoil.models.seakeeping import response_amplitude_operators

    lat = load_lateral_database(default_lateral_database_path("paper_ship"))
    hp = load_database(default_database_path("paper_ship"))
    U = hp.speeds[np.argmin(np.abs(hp.speeds - U_PAPER))]
    w = np.array([0.4, 0.6, 0.8, 1.0, 1.2])
    # head seas: the heave-pitch model itself (two diffraction solves, radiation interpolated in w_e)
    ours, ref = vertical_raos_at_heading(hp, lat, U, 180.0, w), response_amplitude_operators(hp, U, w)
    np.testing.assert_allclose(ours.heave.values, ref.heave.values, rtol=0.01, atol=0.002)
    np.testing.assert_allclose(ours.pitch.values, ref.pitch.values, rtol=0.01, atol=2e-4)
    # long beam waves: the hull rises and falls with the water and does not pitch
    beam = vertical_raos_at_heading(hp, lat, U, 90.0, [0.4])
    assert complex(beam.heave.values[0]) == pytest.approx(1.0, abs=0.02)
    assert abs(complex(beam.pitch.values[0])) < 0.01 * abs(complex(ref.pitch.values[0]))
