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


def wing_outputs(unit):
    names = [v.name for v in unit.md.modelVariables if v.causality == "output"]
    return dict(zip(names, unit.get(*names)))


def test_wing_fmu_with_ship_speed_unconnected_or_zero_is_the_wing_at_its_speed_parameter(fmus):
    """The input's start value 0, never set or set to 0 every step: every output the same, bit for bit (the
    recorded scenario baselines, where no scenario connects it, hold the numbers of the parameter's wing)."""
    units = [Unit(fmus["wing"], name) for name in ("unset", "zero")]
    try:
        for u in units:
            u.start(unsteady=1, lift_model=2, sea_state_kind=1, speed=5.45)
        for k in range(400):
            t = (k + 1) * 0.05
            for u, extra in zip(units, ({}, {"ship_speed": 0.0})):
                u.set(heave_velocity=math.sin(0.7 * t), theta=0.3 * math.cos(0.7 * t), **extra)
                u.slave.doStep(k * 0.05, 0.05)
            assert wing_outputs(units[0]) == wing_outputs(units[1])
        assert wing_outputs(units[0])["lift"] != 0.0
    finally:
        for u in units:
            u.close()


def steady_wing(fmus, ship_speed, heave_velocity=0.0, theta=0.05, **params):
    """Lift, drag, angles of the Wing FMU in calm water after 20 steps with the inputs held (linear lift)."""
    w = Unit(fmus["wing"], "steady")
    try:
        w.start(sea_state_kind=0, lift_model=0, speed=5.0, **params)
        for k in range(20):
            w.set(heave_velocity=heave_velocity, theta=theta, ship_speed=ship_speed)
            w.slave.doStep(k * 0.05, 0.05)
        return wing_outputs(w)
    finally:
        w.close()


def test_wing_fmu_lift_follows_ship_speed_squared_and_the_inflow_angle_its_atan2(fmus):
    g = WingGeometry()
    slope = 2 * math.pi * g.aspect_ratio / (g.aspect_ratio + 2)  # the linear curve's finite-span slope
    theta = 0.05
    # no vertical inflow: the angle of attack is theta at any speed; doubling ship_speed quadruples the lift
    slow, fast = steady_wing(fmus, 5.0), steady_wing(fmus, 10.0)
    assert slow["angle_of_attack"] == fast["angle_of_attack"] == pytest.approx(theta, abs=1e-15)
    assert fast["lift"] / slow["lift"] == pytest.approx(4.0, rel=1e-12)
    # the wing moving down at 0.8 m/s: phi = atan2(0.8, U) with U = ship_speed (the parameter says 5 m/s)
    for U in (5.0, 7.5, 10.0):
        f = steady_wing(fmus, U, heave_velocity=-0.8)
        phi = math.atan2(0.8, U)
        assert f["inflow_angle"] == pytest.approx(phi, rel=1e-14)
        assert f["angle_of_attack"] == pytest.approx(theta + phi, rel=1e-14)
        q = 0.5 * 1025.0 * (U * U + 0.8 * 0.8) * g.area
        assert f["lift"] == pytest.approx(q * slope * (theta + phi), rel=1e-12)
        assert f["thrust"] == pytest.approx(f["lift"] * math.sin(phi), rel=1e-12)
    # ½ rho U^2 S: with dynamic_pressure 1 (forward speed) the lift at twice the speed is four times it, for
    # the same angle of attack (theta and the vertical inflow doubled with it)
    slow = steady_wing(fmus, 5.0, heave_velocity=-0.8, dynamic_pressure=1)
    fast = steady_wing(fmus, 10.0, heave_velocity=-1.6, dynamic_pressure=1)
    assert fast["angle_of_attack"] == pytest.approx(slow["angle_of_attack"], rel=1e-14)
    assert fast["lift"] / slow["lift"] == pytest.approx(4.0, rel=1e-12)


def test_wing_fmu_at_a_ship_speed_is_the_wing_whose_speed_parameter_it_is(fmus):
    """Calm water, linear lift, Wagner states and added mass (every term with U: the inflow angle, the dynamic
    pressure, the Wagner rates, the 3/4-chord lever, the added-mass lift): the wing with speed 5 and ship_speed
    7 gives, bit for bit, the wing with speed 7; the one at speed 5 differs."""
    units = {name: Unit(fmus["wing"], name) for name in ("input", "parameter", "nominal")}
    try:
        for name, u in units.items():
            u.start(sea_state_kind=0, lift_model=0, unsteady=1, speed=7.0 if name == "parameter" else 5.0)
        lift = {name: [] for name in units}
        for k in range(300):
            t = (k + 1) * 0.05
            for name, u in units.items():
                u.set(heave_velocity=math.sin(0.9 * t), heave_acceleration=0.9 * math.cos(0.9 * t),
                      theta=0.1 * math.cos(0.9 * t), **({"ship_speed": 7.0} if name == "input" else {}))
                u.slave.doStep(k * 0.05, 0.05)
                lift[name].append(u.get("lift")[0])
            assert wing_outputs(units["input"]) == wing_outputs(units["parameter"])
        a, b = np.array(lift["input"]), np.array(lift["nominal"])
        assert np.max(np.abs(a - b)) > 0.1 * np.max(np.abs(a))
    finally:
        for u in units.values():
            u.close()


def test_wing_fmu_refuses_a_negative_or_non_finite_ship_speed_naming_it(fmus):
    from fmpy.fmi1 import FMICallException

    for value, expected in ((-1.5, "ship_speed = -1.5 m/s: expected a speed through the water > 0 m/s"),
                            (math.nan, "ship_speed = nan: expected a finite number")):
        w = Unit(fmus["wing"], "bad", collect_messages=True)
        try:
            w.start()
            w.slave.doStep(0.0, 0.05)
            w.set(ship_speed=value)
            with pytest.raises(FMICallException):
                w.slave.doStep(0.05, 0.05)
            assert expected in w.messages[-1][1], w.messages[-1]
        finally:
            w.close()
    w = Unit(fmus["wing"], "fast", collect_messages=True)  # beyond a ship's speed: a warning, the step taken
    try:
        w.start()
        w.set(ship_speed=40.0)
        w.slave.doStep(0.0, 0.05)
        assert any(s == 1 and "input ship_speed = 40.0 m/s is beyond +/-30" in m for s, m in w.messages)
    finally:
        w.close()
