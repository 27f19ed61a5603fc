"""The paper's assumptions as options (their physics, one at a time), and the default case unchanged."""

import math

import numpy as np
import pytest

from flapfoil.models.controllers import PaperPitchLaw, StateFeedbackPitch
from flapfoil.models.lift_curves import LADSON, PROFILE_DRAG_NACA0012, AIRFOIL_DIR, _read_table
from flapfoil.models.wing import FlappingWing, WingGeometry, WingKinematics, glauert_span_efficiency

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"
U = 5.453111
RHO = 1025.0


def wing(**options):
    return FlappingWing(WingGeometry(), 15.0, 7.0, U, (-0.264214, -1.0), "linear", rho=RHO, **options)


def kinematics(v_inc=0.6, pitch=0.03, theta=0.05, heave_velocity=0.4, pitch_velocity=0.0):
    return WingKinematics(heave=0.2, pitch=pitch, heave_velocity=heave_velocity, pitch_velocity=pitch_velocity,
                          theta=theta, incident_vertical_velocity=v_inc)


def test_hull_motion_inflow_ignores_a_prescribed_orbital_velocity():
    w = wing(inflow="hull_motion")
    calm, wavy = w.forces(kinematics(v_inc=0.0)), w.forces(kinematics(v_inc=0.9))
    assert wavy == calm
    zdot = 0.4 - w.arm * 0.0
    assert wavy["inflow_angle"] == pytest.approx(math.atan(-zdot / U), rel=1e-14)
    relative = wing().forces(kinematics(v_inc=0.9))
    assert relative["inflow_angle"] == pytest.approx(math.atan((0.9 - zdot) / U), rel=1e-14)


def test_absolute_angle_reference_makes_alpha_independent_of_a_prescribed_hull_pitch():
    """theta_rate = 0 and no pitch rate: the controller adds the hull pitch, the wing takes it off again."""
    alphas = {"hull": [], "absolute": []}
    for reference in alphas:
        for pitch in (-0.06, 0.0, 0.04, 0.09):
            law = PaperPitchLaw(0.5, angle_reference=reference, wing_arm=15.264214)
            theta = law.step(0.2, pitch, 0.4, 0.0, U, 0.0)
            alphas[reference].append(wing().forces(kinematics(pitch=pitch, theta=theta))["angle_of_attack"])
    a = np.array(alphas["absolute"])
    assert np.ptp(a) < 1e-15
    phi = math.atan((0.6 - 0.4) / U)
    assert a[0] == pytest.approx(0.5 * math.atan(0.4 / U) + phi, rel=1e-14)
    # relative to the hull the pitch enters alpha one for one
    assert np.diff(alphas["hull"]) == pytest.approx(-np.diff([-0.06, 0.0, 0.04, 0.09]), rel=1e-12)
    # every law: the limits act on the output, relative to the hull
    fin = StateFeedbackPitch((0.0, 0.0, 0.0, 0.0), angle_reference="absolute", theta_max=0.1)
    assert fin.step(0.0, 0.3, 0.0, 0.0, U, 0.0) == 0.1


def test_lift_normal_to_the_chord_gives_T_equal_L_sin_of_the_chord_angle():
    k = kinematics()
    f = wing(lift_normal_to="chord").forces(k)
    chord_nose_down = k.pitch - k.theta
    assert f["drag"] == 0.0
    assert f["thrust"] == pytest.approx(f["lift"] * math.sin(chord_nose_down), rel=1e-14)
    assert f["heave_force"] == pytest.approx(f["lift"] * math.cos(chord_nose_down), rel=1e-14)
    inflow = wing().forces(k)
    assert f["lift"] == inflow["lift"]  # the direction changes, not the magnitude
    assert inflow["thrust"] == pytest.approx(inflow["lift"] * math.sin(inflow["inflow_angle"]), rel=1e-14)


def test_forward_speed_dynamic_pressure_is_half_rho_U_squared():
    k = kinematics(v_inc=1.5)
    w = wing(dynamic_pressure="forward_speed")
    f = w.forces(k)
    cl = w.lift_curve.slope * f["angle_of_attack"]
    assert f["lift"] == pytest.approx(0.5 * RHO * U**2 * 4.5 * cl, rel=1e-14)
    vrel = 1.5 - 0.4
    assert wing().forces(k)["lift"] == pytest.approx(0.5 * RHO * (U**2 + vrel**2) * 4.5 * cl, rel=1e-14)


def test_parametric_drag_is_profile_plus_induced_drag_along_the_inflow():
    w = wing(drag="parametric")
    k = kinematics()
    f = w.forces(k)
    e = WingGeometry().span_efficiency
    cl = w.lift_curve.slope * f["angle_of_attack"]
    vrel = 0.6 - 0.4
    q = 0.5 * RHO * (U**2 + vrel**2) * 4.5
    assert f["drag"] == pytest.approx(q * (PROFILE_DRAG_NACA0012 + cl**2 / (math.pi * 8.0 * e)), rel=1e-13)
    phi = f["inflow_angle"]
    assert f["thrust"] == pytest.approx(f["lift"] * math.sin(phi) - f["drag"] * math.cos(phi), rel=1e-13)
    # the drag costs thrust: at zero angle of attack only the profile drag is left, all of it along -x
    still = w.forces(WingKinematics(0.0, 0.0, 0.0, 0.0, 0.0))
    assert still["thrust"] == pytest.approx(-0.5 * RHO * U**2 * 4.5 * PROFILE_DRAG_NACA0012, rel=1e-14)
    assert wing().forces(WingKinematics(0.0, 0.0, 0.0, 0.0, 0.0))["thrust"] == 0.0
    with pytest.raises(ValueError, match="parametric polar is for the linear model"):
        FlappingWing(lift_model="naca0012_static", drag="parametric")


def test_the_profile_drag_is_ladsons_zero_lift_drag():
    alpha, cl, cd = _read_table(f"{AIRFOIL_DIR}/{LADSON}")
    i = int(np.argmin(np.abs(alpha)))
    assert PROFILE_DRAG_NACA0012 == cd[i]


def test_glauert_span_efficiency_elliptic_rectangular_and_the_paper_wing():
    assert glauert_span_efficiency(6.0, lambda eta: math.sqrt(max(1 - eta * eta, 0.0))) == pytest.approx(1, abs=1e-9)
    # rectangular AR 6: Glauert's delta = 0.049 (Glauert 1926, "The elements of aerofoil and airscrew theory")
    assert 1 / glauert_span_efficiency(6.0, lambda eta: 1.0) - 1 == pytest.approx(0.049, abs=0.002)
    # taper 0.5 is close to elliptic loading: e between the rectangular wing's and 1
    e = WingGeometry().span_efficiency
    assert glauert_span_efficiency(8.0, lambda eta: 1.0) < e < 1.0  # the rectangular wing of the same AR 8


def test_inflow_sensor_feathers_into_the_whole_relative_inflow():
    law = PaperPitchLaw(0.5, measures="inflow", wing_arm=15.264214)
    zdot, v_inc = 0.4, 0.9
    theta = law.step(0.0, 0.0, zdot, 0.0, U, 0.0, v_inc)
    assert theta == pytest.approx(0.5 * math.atan((zdot - v_inc) / U), rel=1e-14)
    f = wing().forces(kinematics(v_inc=v_inc, pitch=0.0, theta=theta))
    phi = math.atan((v_inc - zdot) / U)
    assert f["angle_of_attack"] == pytest.approx(0.5 * phi, rel=1e-12)  # (1 - w) of the whole inflow angle
    # hull_motion ignores the sensor's velocity
    assert PaperPitchLaw(0.5).step(0.0, 0.0, zdot, 0.0, U, 0.0, v_inc) == 0.5 * math.atan(zdot / U)
    with pytest.raises(ValueError, match="measures"):
        PaperPitchLaw(0.5, measures="wave_radar")


def test_every_option_reaches_the_fmus_and_they_run_the_models_bit_for_bit(tmp_path_factory, monkeypatch):
    """All options away from their defaults: the co-simulated FMUs equal the same models stepped in-process."""
    from flapfoil.orchestrator.in_process import run_in_process
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

    monkeypatch.setenv("FLAPFOIL_CACHE", str(tmp_path_factory.getbasetemp() / "flapfoil_cache"))
    sets = ["simulation.duration=60", "simulation.compare_without_wing=false", "wing.inflow=hull_motion",
            "wing.lift_normal_to=chord", "wing.dynamic_pressure=forward_speed", "wing.drag=parametric",
            "controller.angle_reference=absolute", "controller.measures=inflow"]
    scenario = load_scenario(SCENARIOS / "paper_ss5_10p6kn.yaml", sets)
    db = check_against_hull(scenario)
    record = CoSimulation(scenario, db).run()
    assert not record.failed, record.failed
    t, heave, pitch, thrust, _ = run_in_process(scenario, db)
    np.testing.assert_array_equal(thrust, record.columns["wing.thrust"])
    np.testing.assert_array_equal(pitch, record.columns["hull.pitch"])
    default = CoSimulation(load_scenario(SCENARIOS / "paper_ss5_10p6kn.yaml", sets[:2]), db).run()
    assert np.max(np.abs(default.columns["wing.thrust"] - thrust)) > 100.0  # the options do change the run
