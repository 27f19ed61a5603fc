"""The wing, its controllers, the towing tank and the coupled frequency-domain reference."""

import math

import numpy as np
import pytest

from flapfoil.models.constants import GRAVITY, KNOT
from flapfoil.models.controllers import PaperPitchLaw, StateFeedbackPitch, design_lqr_gains
from flapfoil.models.coupled_frequency_domain import coupled_raos, spectral_statistics, wing_linear_terms
from flapfoil.models.hydrodynamic_database import default_database_path, load_database
from flapfoil.models.lift_curves import LiftCurve
from flapfoil.models.seakeeping import response_amplitude_operators
from flapfoil.models.tank import plunge_lift_phasor, tank_test, theodorsen_plunge_lift
from flapfoil.models.waves import SeaState
from flapfoil.models.wing import WAGNER_A, WAGNER_B, FlappingWing, WingGeometry, WingKinematics, fit_wagner_coefficients

U = 10.6 * KNOT


def paper_wing(**kw):
    args = dict(geometry=WingGeometry(), x_position=15.0, depth=7.0, speed=U, rotation_centre=(-0.264, -1.0))
    args.update(kw)
    return FlappingWing(**args)


def test_paper_planform():
    g = WingGeometry()
    assert g.area == pytest.approx(4.5) and g.aspect_ratio == pytest.approx(8.0)
    assert LiftCurve("linear", 8.0).slope == pytest.approx(2 * math.pi * 8 / 10)


def test_angle_of_attack_is_theta_minus_pitch_without_heave_velocity_or_waves():
    wing = paper_wing()
    for theta, pitch in ((0.05, 0.0), (0.0, 0.03), (0.1, -0.02)):
        f = wing.forces(WingKinematics(0.3, pitch, 0.0, 0.0, theta))
        assert f["angle_of_attack"] == pytest.approx(theta - pitch, abs=1e-15)
        assert f["inflow_angle"] == 0.0 and f["thrust"] == pytest.approx(0.0, abs=1e-9)


def test_forces_follow_the_sign_convention():
    wing = paper_wing()
    # wing moving down (bow heaving down): inflow from below, lift up and tilted forward -> thrust
    f = wing.forces(WingKinematics(0.0, 0.0, -1.0, 0.0, 0.0))
    assert f["inflow_angle"] > 0 and f["lift"] > 0 and f["thrust"] > 0 and f["heave_force"] > 0
    # an upward force ahead of the rotation centre pitches the bow up (negative); thrust below it too
    assert f["pitch_moment"] < 0
    no_thrust_moment = paper_wing(include_thrust_moment=False).forces(WingKinematics(0.0, 0.0, -1.0, 0.0, 0.0))
    assert f["pitch_moment"] - no_thrust_moment["pitch_moment"] == pytest.approx((-7.0 + 1.0) * f["thrust"])


def mean_thrust(feathering, amplitude, omega=1.0, wing=None, cycles=4, n=400):
    """Mean thrust over whole cycles of harmonic hull heave in calm water with the paper's law."""
    wing = wing or paper_wing()
    law = PaperPitchLaw(feathering, wing_arm=wing.arm, theta_max=10.0, theta_rate_max=100.0)
    t = np.linspace(0, cycles * 2 * math.pi / omega, cycles * n, endpoint=False)
    thrust = []
    for tk in t:
        z, zd = amplitude * math.sin(omega * tk), amplitude * omega * math.cos(omega * tk)
        theta = law.command(z, 0.0, zd, 0.0, wing.speed)
        thrust.append(wing.forces(WingKinematics(z, 0.0, zd, 0.0, theta))["thrust"])
    return float(np.mean(thrust))


def test_thrust_from_heave_is_positive_proportional_to_one_minus_w_and_to_amplitude_squared():
    t_half = mean_thrust(0.5, 0.05)
    assert t_half > 0
    assert mean_thrust(1.0, 0.05) == pytest.approx(0.0, abs=1e-9 * t_half)
    assert mean_thrust(0.25, 0.05) / t_half == pytest.approx(0.75 / 0.5, rel=1e-3)
    assert mean_thrust(0.0, 0.05) / t_half == pytest.approx(1.0 / 0.5, rel=1e-3)
    assert mean_thrust(0.5, 0.10) / t_half == pytest.approx(4.0, rel=1e-3)
    # and the small-motion value is the linear theory's G (1 - w) <zdot^2> / U^2
    G = paper_wing().linear_gain()
    assert t_half == pytest.approx(G * 0.5 * (0.05**2 / 2) / U**2, rel=1e-3)


def test_static_naca0012_curve_stalls_and_recovers_flat_plate_values():
    curve = LiftCurve("naca0012_static", 8.0)
    alpha = np.radians(np.linspace(0, 40, 401))
    cl, cd = curve.coefficients(alpha)
    i = int(np.argmax(cl))
    assert math.degrees(alpha[i]) == pytest.approx(17.13 * 10 / 8, abs=0.2)  # stall moved out by (AR+2)/AR
    assert cl[i + 30] < 0.8 * cl[i]  # C_L falls beyond a few degrees past stall
    cl_neg, _ = curve.coefficients(-alpha)
    np.testing.assert_allclose(cl_neg, -cl)
    assert np.all(cd > 0)


def test_the_per_step_scalar_lift_curve_equals_the_array_curve():
    """The Wing FMU's float path (bisect on lists) and the vectorised numpy path are one curve."""
    curve = LiftCurve("naca0012_static", 8.0, chi=0.9)
    alpha = np.concatenate([np.random.default_rng(3).uniform(-2 * math.pi, 2 * math.pi, 3000),
                            curve._alpha / curve.span_factor, [0.0, math.pi, -math.pi]])
    cl, cd = curve.coefficients(alpha)
    scalar = np.array([curve.coefficients(float(a)) for a in alpha])
    np.testing.assert_allclose(scalar[:, 0], cl, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(scalar[:, 1], cd, rtol=1e-12, atol=1e-14)


def test_wagner_states_reproduce_theodorsen_for_harmonic_heave():
    wing = paper_wing(unsteady=True, speed=2.0)
    for k in (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0):
        measured, h0, omega = plunge_lift_phasor(wing, k)
        exact = theodorsen_plunge_lift(wing, k, h0, omega)
        assert abs(measured) == pytest.approx(abs(exact), rel=0.02), k
        assert np.angle(measured) == pytest.approx(np.angle(exact), abs=0.02), k


def test_set_speed_gives_theodorsen_at_the_new_speed():
    """A wing built at the paper's speed, then set to 2 m/s: Wagner's rates and the lever follow the new U."""
    wing = paper_wing(unsteady=True)
    wing.set_speed(2.0)
    for k in (0.1, 0.3, 1.0):
        measured, h0, omega = plunge_lift_phasor(wing, k)
        exact = theodorsen_plunge_lift(wing, k, h0, omega)
        assert abs(measured) == pytest.approx(abs(exact), rel=0.02), k
        assert np.angle(measured) == pytest.approx(np.angle(exact), abs=0.02), k


def step_wing(wing, speeds, dt=0.05):
    """The wing's forces over a harmonic heave and pitch, set_speed(U) before each step (None: not called)."""
    out = []
    for i, U in enumerate(speeds):
        t = (i + 1) * dt
        k = WingKinematics(0.5 * math.sin(0.8 * t), 0.0, 0.4 * math.cos(0.8 * t), 0.0, 0.35 * math.sin(0.8 * t + 1),
                           0.28 * math.cos(0.8 * t + 1), 0.0, -0.32 * math.sin(0.8 * t), 0.0,
                           -0.224 * math.sin(0.8 * t + 1))
        if U is not None:
            wing.set_speed(U)
        wing.advance_unsteady(k, dt)
        out.append(wing.forces(k))
    return out


def test_set_speed_makes_the_wing_built_at_that_speed_and_back():
    """Dynamic stall with Wagner lift and added mass (every term with U): a wing built at U1 and set to U2
    steps bit for bit as the wing built at U2 (the same Reynolds number: the section data stay), and set back
    to U1 as the wing built at U1; a U that does not change recomputes nothing."""
    kw = dict(lift_model="naca0012_dynamic_stall", unsteady=True, reynolds=3e6)
    U1, U2 = 5.0, 6.5
    moved, at_u2, at_u1 = paper_wing(speed=U1, **kw), paper_wing(speed=U2, **kw), paper_wing(speed=U1, **kw)
    assert step_wing(moved, [U2] * 200) == step_wing(at_u2, [None] * 200)
    assert step_wing(moved, [U1] * 200) != step_wing(at_u1, [None] * 200)  # the states remember U2's history
    fresh_u1 = paper_wing(speed=U1, **kw)
    moved.set_speed(U1)
    for name in ("speed", "_wagner_rates", "_three_quarter_lever"):
        assert getattr(moved, name) == getattr(fresh_u1, name), name
    assert moved.nominal_speed == U1 and moved.reynolds == fresh_u1.reynolds
    rates = moved._wagner_rates
    moved.set_speed(U1)
    assert moved._wagner_rates is rates  # nothing recomputed
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="speed = .*: the wing needs a forward speed > 0 m/s"):
            moved.set_speed(bad)
    assert moved.speed == U1


def test_wagner_coefficients_come_from_the_theodorsen_fit():
    a, b, err = fit_wagner_coefficients()
    np.testing.assert_allclose(a, WAGNER_A, atol=2e-4)
    np.testing.assert_allclose(b, WAGNER_B, atol=2e-4)
    assert err < 0.003


def test_controllers_limit_angle_and_rate():
    law = PaperPitchLaw(0.5, wing_arm=15.0, theta_max=math.radians(10), theta_rate_max=math.radians(20))
    assert law.command(0, 0, 2.0, 0.0, 5.0) == pytest.approx(0.5 * math.atan(2.0 / 5.0))
    assert law.command(0, 0, 0.0, 0.1, 5.0) == pytest.approx(0.5 * math.atan(-1.5 / 5.0))
    assert law.step(0, 0, 50.0, 0, 5.0, 0.0) == pytest.approx(math.radians(10))  # angle limit
    law.theta = 0.0
    assert law.step(0, 0, 2.0, 0, 5.0, 0.1) == pytest.approx(math.radians(2))  # rate limit: 20 deg/s x 0.1 s
    with pytest.raises(ValueError, match="w = 1.5"):
        PaperPitchLaw(1.5)
    fb = StateFeedbackPitch((0.1, 1.0, 0.2, 2.0), theta_max=1.0, theta_rate_max=10.0)
    assert fb.command(0.1, 0.01, 0.2, 0.02, 5.0) == pytest.approx(-(0.01 + 0.01 + 0.04 + 0.04))


@pytest.fixture(scope="module")
def db():
    return load_database(default_database_path("paper_ship"))


def test_lqr_gains_stabilise_and_damp_the_linearised_ship(db):
    speed = db.speeds[np.argmin(np.abs(db.speeds - U))]
    wing = paper_wing(speed=speed, rotation_centre=db.rotation_centre)
    we, A, B = db.radiation(speed)
    i = int(np.argmin(np.abs(we - 1.5)))  # near the heave-pitch resonance of encounter
    bw, cw, _ = wing_linear_terms(wing, 0.0, [1.0])
    M, C = db.mass_matrix() + A[i], db.restoring_matrix() + cw
    Bt = B[i] + bw
    K = np.array(design_lqr_gains(M, Bt, C, wing.linear_gain(), wing.arm, speed))
    minv = np.linalg.inv(M)
    Aol = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ C, -minv @ Bt]])
    Bu = np.concatenate([np.zeros(2), minv @ (wing.linear_gain() * np.array([1.0, -wing.arm]))])[:, None]
    closed = np.linalg.eigvals(Aol - Bu @ K[None, :])
    assert np.all(closed.real < 0)
    # more damping than the open loop: the slowest-decaying mode decays faster
    assert closed.real.max() < np.linalg.eigvals(Aol).real.max()


def test_coupled_raos_equal_the_hand_built_linearised_system(db):
    speed = db.speeds[np.argmin(np.abs(db.speeds - U))]
    wing = paper_wing(speed=speed, rotation_centre=db.rotation_centre)
    w = 0.5
    ds = coupled_raos(db, wing, w)
    # independent: build the wing force on the hull from its definition, F_z = G alpha_lin, M5 = -x F_z,
    # alpha_lin = -xi5 + v/U - (1 - w) (xi3' - x xi5')/U, and solve the 2x2 system at each frequency
    we, A, B = db.radiation(speed)
    F = db.excitation(speed)
    M, C = db.mass_matrix(), db.restoring_matrix()
    G = 0.5 * wing.rho * speed**2 * 4.5 * (2 * math.pi * 0.8)
    x = 15.0 - db.rotation_centre[0]
    k = db.omega**2 / GRAVITY
    v = 1j * db.omega * np.exp(-7.0 * k) * np.exp(1j * 15.0 * k)
    for n in range(db.omega.size):
        iw = 1j * we[n]
        # alpha_lin as a row acting on (xi3, xi5): coefficients of xi3 and xi5
        a_row = np.array([-(1 - w) * iw / speed, -1.0 + (1 - w) * x * iw / speed])
        wing_on_hull = G * np.outer([1.0, -x], a_row)  # force = wing_on_hull @ xi + G v/U [1, -x]
        Z = -we[n] ** 2 * (M + A[n]) + iw * B[n] + C - wing_on_hull
        xi = np.linalg.solve(Z, F[n] + G * v[n] / speed * np.array([1.0, -x]))
        assert complex(ds.heave.values[n]) == pytest.approx(complex(xi[0]), rel=1e-9, abs=1e-12)
        assert complex(ds.pitch.values[n]) == pytest.approx(complex(xi[1]), rel=1e-9, abs=1e-12)


def test_linear_terms_are_the_derivatives_of_the_nonlinear_wing(db):
    # the frequency-domain reference linearises the same wing the time domain runs
    wing = paper_wing(rotation_centre=db.rotation_centre)
    w = 0.3
    law = PaperPitchLaw(w, wing_arm=wing.arm, theta_max=10.0, theta_rate_max=1e3)
    b, c, _ = wing_linear_terms(wing, w, [1.0])
    eps = 1e-6

    def force(x):
        theta = law.command(*x, wing.speed)
        f = wing.forces(WingKinematics(*x, theta))
        return np.array([f["heave_force"], -wing.arm * f["heave_force"]])

    jac = np.column_stack([(force(eps * e) - force(-eps * e)) / (2 * eps) for e in np.eye(4)])
    np.testing.assert_allclose(-jac[:, :2], c, rtol=1e-6, atol=1e-6 * np.abs(c).max())
    np.testing.assert_allclose(-jac[:, 2:], b, rtol=1e-6, atol=1e-6 * np.abs(b).max())


def test_wing_reduces_the_motions_in_the_paper_sea_and_gives_thrust(db):
    speed = db.speeds[np.argmin(np.abs(db.speeds - U))]
    wing = paper_wing(speed=speed, rotation_centre=db.rotation_centre)
    sea = SeaState.from_parameters(hs=5.0, tp=11.0, n_components=200, seed=1).components()
    bare = spectral_statistics(response_amplitude_operators(db, speed), sea)
    with_wing = spectral_statistics(coupled_raos(db, wing, 0.5), sea, wing)
    assert with_wing["heave_significant_m"] < bare["heave_significant_m"]
    assert with_wing["pitch_significant_rad"] < bare["pitch_significant_rad"]
    assert with_wing["mean_thrust_N"] > 0


def test_tank_thrust_rises_with_strouhal_number():
    rows = [tank_test(st, cycles=6, steps_per_cycle=200) for st in (0.2, 0.25, 0.3, 0.35, 0.4)]
    ct = [r["thrust_coefficient"] for r in rows]
    assert all(b > a for a, b in zip(ct, ct[1:])), ct
    assert all(abs(r["alpha_peak_deg"] - 15.0) < 0.1 for r in rows)
    # inviscid quasi-steady linear lift without drag is a lossless propulsor: eta = 1 exactly
    lossless = tank_test(0.3, lift_model="linear", unsteady=False, cycles=4, steps_per_cycle=400)
    assert lossless["efficiency"] == pytest.approx(1.0, abs=1e-3)
    # Wagner lift sheds energy into the wake: eta < 1, falling with St (Garrick's trend)
    eta = [tank_test(st, lift_model="linear", unsteady=True, cycles=6, steps_per_cycle=200)["efficiency"]
           for st in (0.2, 0.4)]
    assert eta[1] < eta[0] < 1.0


def test_tank_and_wing_rao_commands(tmp_path, capsys):
    from flapfoil.orchestrator.cli import main

    assert main(["foil", "tank", "--st", "0.2,0.3", "--out", str(tmp_path / "tank")]) == 0
    out = capsys.readouterr().out
    assert "C_T" in out and (tmp_path / "tank" / "tank.png").is_file()
    lines = (tmp_path / "tank" / "tank.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[0].split(",")[:2] == ["St", "k"] and "CT" in lines[0]
    assert main(["rao", "--wing", "--speeds-kn", "10.6", "--out", str(tmp_path / "rao")]) == 0
    out = capsys.readouterr().out
    assert "mean thrust" in out and (tmp_path / "rao" / "rao.png").is_file()
    assert "heave_rao_with_wing" in (tmp_path / "rao" / "rao.csv").read_text().splitlines()[0]
    assert main(["foil", "tank", "--st", "0.2:x:3"]) == 2
    assert main(["rao", "--wing", "--speeds-kn", "16"]) == 2  # above the database's speeds
