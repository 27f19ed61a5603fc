"""Wing.fmu, PitchController.fmu and PrescribedMotion.fmu run by fmpy."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_helpers import Unit
from flapfoil.fmus.build import build_fmu
from flapfoil.models.tank import pitch_amplitude_for_alpha_max, tank_test
from flapfoil.models.wing import WingGeometry


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    return {u: build_fmu(u, out) for u in ("wing", "controller", "prescribed_motion")}


@pytest.mark.parametrize("unit", ["wing", "controller", "prescribed_motion"])
def test_fmus_validate_and_carry_units_and_descriptions(fmus, unit):
    assert validate_fmu(str(fmus[unit])) == []
    md = read_model_description(str(fmus[unit]))
    assert all(v.description for v in md.modelVariables)
    assert all(v.unit for v in md.modelVariables if v.type == "Real")


def test_controller_fmu_applies_the_paper_law_with_limits(fmus):
    c = Unit(fmus["controller"], "ctl")
    try:
        c.start(law=0, feathering=0.5, wing_arm=15.0, theta_max=math.radians(10), theta_rate_max=math.radians(1000))
        c.set(heave_velocity=1.0, pitch_velocity=0.02, speed=5.0)
        c.slave.doStep(0.0, 0.05)
        assert c.get("theta")[0] == pytest.approx(0.5 * math.atan((1.0 - 15.0 * 0.02) / 5.0))
        c.set(heave_velocity=40.0, pitch_velocity=0.0)
        c.slave.doStep(0.05, 0.05)
        assert c.get("theta")[0] == pytest.approx(math.radians(10))
    finally:
        c.close()


def run_tank_by_fmi(fmus, strouhal, steps_per_cycle=400, cycles=8, lift_model=1, reynolds=0.0):
    """PrescribedMotion.fmu -> Wing.fmu (Gauss-Seidel) for the towing-tank case of models.tank."""
    g = WingGeometry()
    chord, speed = g.mean_aerodynamic_chord, 1.0
    h0 = 0.75 * chord
    omega = math.pi * strouhal * speed / h0
    theta0 = pitch_amplitude_for_alpha_max(h0, omega, speed, math.radians(15), math.radians(90))
    motion, wing = Unit(fmus["prescribed_motion"], "motion"), Unit(fmus["wing"], "wing")
    try:
        motion.start(heave_amplitude=h0, frequency=omega, pitch_amplitude=theta0, phase=math.radians(90))
        wing.start(x_position=0.0, depth=10 * chord, rotation_centre_x=0.0, rotation_centre_z=0.0, speed=speed,
                   lift_model=lift_model, unsteady=1, include_thrust_moment=0, sea_state_kind=0, reynolds=reynolds)
        dt = 2 * math.pi / omega / steps_per_cycle
        names = ("heave", "heave_velocity", "heave_acceleration", "theta")
        thrust, power = [], []
        for k in range(cycles * steps_per_cycle):
            motion.slave.doStep(k * dt, dt)
            wing.set(**dict(zip(names, motion.get(*names))))
            wing.slave.doStep(k * dt, dt)
            t, fz, tau, rate = wing.get("thrust", "heave_force", "pivot_torque", "theta_rate")
            hv = motion.get("heave_velocity")[0]
            thrust.append(t)
            power.append(-(fz * hv + tau * rate))
        last = slice((cycles // 2) * steps_per_cycle, None)
        q = 0.5 * 1025.0 * speed**2 * g.area
        return np.mean(thrust[last]) / q, np.mean(thrust[last]) * speed / np.mean(power[last])
    finally:
        motion.close()
        wing.close()


@pytest.mark.parametrize("lift_model, code", [("naca0012_static", 1), ("naca0012_dynamic_stall", 2)])
def test_tank_by_fmi_matches_the_model(fmus, lift_model, code):
    ref = tank_test(0.3, lift_model=lift_model)
    ct_fmi, eta_fmi = run_tank_by_fmi(fmus, 0.3, lift_model=code, reynolds=ref["reynolds"])
    # the model uses the exact theta rate and acceleration; the FMU differentiates its theta input
    # (backward differences, half a step late), which enters the 3/4-chord angle and the added mass
    assert ct_fmi == pytest.approx(ref["thrust_coefficient"], rel=0.02)
    assert eta_fmi == pytest.approx(ref["efficiency"], rel=0.03)


@pytest.mark.parametrize("lift_model", [1, 2])
def test_wing_fmu_rollback_includes_the_wagner_and_dynamic_stall_states(fmus, lift_model):
    w = Unit(fmus["wing"], "wing")
    try:
        w.start(unsteady=1, lift_model=lift_model, sea_state_kind=1, speed=5.45)
        amplitude = 0.1 if lift_model == 1 else 0.4  # dynamic stall: through stall, the vortex states in play
        def run(t0, n):
            out = []
            for k in range(n):
                w.set(heave_velocity=math.sin(0.7 * (t0 + k * 0.05)), theta=amplitude * math.cos(0.7 * (t0 + k * 0.05)))
                w.slave.doStep(t0 + k * 0.05, 0.05)
                out.append(w.get("lift", "thrust", "effective_angle_of_attack", "pivot_torque"))
            return np.array(out)
        run(0.0, 200)
        state = w.slave.getFMUstate()
        first = run(10.0, 40)
        w.slave.setFMUstate(state)
        again = run(10.0, 40)
        assert np.array_equal(first, again)
    finally:
        w.close()
