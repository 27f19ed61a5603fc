"""The ship's own propulsion, models layer: B-series propeller, Holtrop-Mennen propulsion factors, machinery
and governors, surge, Newman's slowly varying added resistance, the calm-water operating point
(docs/propulsion.md)."""

import math

import numpy as np
import pytest

from flapfoil.models.calm_water_resistance import holtrop_mennen, propulsion_factors
from flapfoil.models.constants import KNOT
from flapfoil.models.machinery import Engine, PIController, SetpointController, Transmission
from flapfoil.models.operating_point import (operating_point, paper_ship_propulsion, speed_at_delivered_power,
                                             speed_at_shaft_speed)
from flapfoil.models.propeller import (MSS_PUBLISHED_VALUES, AxialWaveVelocity, BSeriesPropeller, ShipPropeller,
                                       open_water_terms, reynolds_terms, section_drag_scale_effect,
                                       submerged_disc_fraction)
from flapfoil.models.propulsion_reference import PropulsionSystem
from flapfoil.models.surge import (SlowlyVaryingAddedResistance, Surge, holtrop_mennen_resistance,
                                   slowly_varying_double_sum, soding_surge_added_mass, surge_added_mass)
from flapfoil.models.waves import SeaState, WaveComponents


@pytest.fixture(scope="module")
def paper():
    particulars, design = paper_ship_propulsion(10.6)
    return particulars, design


# --- B-series open water --------------------------------------------------------------------------------

def test_tables_hold_the_published_number_of_terms():
    ow, rc = open_water_terms(), reynolds_terms()
    assert [ow[q][0].size for q in ("K_T", "K_Q")] == [39, 47]  # Oosterveld & van Oossanen 1975, Table 5/6
    assert [rc[q][0].size for q in ("K_T", "K_Q")] == [9, 13]


# Fossen's MSS (cybergalactic/MSS, CRAFT/AUV/models/remus100.m) publishes, for the REMUS 100's B-series
# propeller (Z = 3, A_E/A_0 = 0.718, P/D = 1.0), K_T and K_Q at J = 0 and J = 0.6632 from his wageningen.m:
# 0.4566, 0.0700 and 0.1798, 0.0312 (to the 4 decimals printed; propeller.MSS_PUBLISHED_VALUES).
@pytest.mark.parametrize("z, area, pd, j, kt, kq", MSS_PUBLISHED_VALUES)
def test_b_series_against_published_values_b3_72(z, area, pd, j, kt, kq):
    p = BSeriesPropeller(z, area, pd, 0.14)
    assert p.thrust_coefficient(j) == pytest.approx(kt, abs=5e-5)
    assert p.torque_coefficient(j) == pytest.approx(kq, abs=5e-5)


def test_b_series_scalar_and_array_evaluations_agree():
    p = BSeriesPropeller(4, 0.70, 1.0, 2.0)
    j = np.linspace(0, 1.0, 11)
    for re in (None, 3e7):
        np.testing.assert_allclose(p.thrust_coefficient(j, re), [p.thrust_coefficient(float(x), re) for x in j],
                                   rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(p.torque_coefficient(j, re), [p.torque_coefficient(float(x), re) for x in j],
                                   rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("blades, area, pd", [(4, 0.70, 1.0), (4, 0.40, 1.4), (3, 0.50, 0.8)])
def test_reynolds_correction_sign_and_size(blades, area, pd):
    """Full scale the blades' friction falls: K_T rises and K_Q falls by a few per cent (Oosterveld & van
    Oossanen's correction), of the size the ITTC-78 method's section-drag argument gives (within a factor 3:
    it takes the drag at 0.75 R for the whole blade)."""
    p = BSeriesPropeller(blades, area, pd, 2.0)
    rn = 5e7
    for j in np.linspace(0.2, 0.8 * p.zero_thrust_advance_ratio(), 5):
        dkt = p.thrust_coefficient(j, rn) - p.thrust_coefficient(j)
        dkq = p.torque_coefficient(j, rn) - p.torque_coefficient(j)
        assert dkt > 0 and dkq < 0
        assert 0.005 < -dkq / p.torque_coefficient(j) < 0.10
        _, ittc_kq = section_drag_scale_effect(p, 2e6, rn)
        assert 1 / 3 < dkq / ittc_kq < 3
    assert p.thrust_coefficient(0.5, 2e6) == p.thrust_coefficient(0.5)  # no correction at the series' own Rn


@pytest.mark.parametrize("kwargs, field, value", [
    ({"pitch_ratio": 0.4}, "pitch_ratio", "0.4"), ({"pitch_ratio": 1.5}, "pitch_ratio", "1.5"),
    ({"area_ratio": 0.25}, "area_ratio", "0.25"), ({"area_ratio": 1.1}, "area_ratio", "1.1"),
    ({"blades": 1}, "blades", "1"), ({"blades": 8}, "blades", "8"), ({"blades": 4.5}, "blades", "4.5"),
    ({"diameter": 0.0}, "diameter", "0.0"), ({"diameter": -1.0}, "diameter", "-1.0")])
def test_bad_propeller_refused_naming_field_value_and_range(kwargs, field, value):
    with pytest.raises(ValueError) as e:
        BSeriesPropeller(**{"blades": 4, "area_ratio": 0.55, "pitch_ratio": 1.0, "diameter": 2.0, **kwargs})
    msg = str(e.value)
    assert msg.startswith(f"{field} = {value}") and "expected" in msg and "\n" not in msg


def test_speed_setting_above_the_engines_reach_refused(paper):
    particulars, d = paper
    sp, f = d["ship_propeller"], d["factors"]
    r = holtrop_mennen_resistance(particulars)
    reach = speed_at_delivered_power(sp, f.thrust_deduction, r, d["mcr_power_W"] * 0.98 * 0.99)
    assert 10.6 * KNOT < reach < 15 * KNOT
    with pytest.raises(ValueError, match=r"^setpoint = 7\.71.*above the engine's reach"):
        SetpointController("ship_speed", 15 * KNOT, 15.0, 1.0, 0.1, 20.0, reach=reach)


# --- near the surface ------------------------------------------------------------------------------------

def test_submerged_disc_fraction_is_the_circle_segment():
    R = 0.9
    assert submerged_disc_fraction(R, R) == 1.0 and submerged_disc_fraction(-R, R) == 0.0
    assert submerged_disc_fraction(0.0, R) == pytest.approx(0.5, abs=1e-15)
    y = np.linspace(-R, R, 200001)
    chord = 2 * np.sqrt(R**2 - y**2)
    for h in (-0.6, -0.2, 0.3, 0.8):
        wet = y < h  # the surface is h above the axis
        area = np.trapezoid(np.where(wet, chord, 0.0), y)
        assert submerged_disc_fraction(h, R) == pytest.approx(area / (math.pi * R**2), abs=2e-4)


def test_immersion_and_thrust_loss_near_the_surface():
    sp = ShipPropeller(BSeriesPropeller(4, 0.55, 1.0, 2.0), 0.2, 1.0, x=-24.0, z=-1.7)
    # bow down 0.02 rad lifts the stern by 24 * 0.02 m; a trough of 0.4 m above the propeller
    h = sp.immersion(heave=0.1, pitch=0.02, wave_elevation=-0.4, x_rotation_centre=0.0)
    assert h == pytest.approx(1.7 - (0.1 + 24 * 0.02) - 0.4)
    deep, shallow = sp.load(15.0, 5.0), sp.load(15.0, 5.0, immersion=h)
    beta = submerged_disc_fraction(h, 1.0)
    assert shallow.emerged and not deep.emerged
    assert shallow.thrust == pytest.approx(beta * deep.thrust) and shallow.torque == pytest.approx(beta * deep.torque)


def test_axial_wave_velocity_is_the_seas_own():
    comps = SeaState.from_parameters(hs=3.0, tp=8.0, n_components=60, seed=4).components()
    x, z, U = -24.0, -1.7, 5.45
    probe = AxialWaveVelocity(comps, x, z, U)
    t = np.array([3.0, 25.0, 101.35, 640.0])
    u, _, _ = comps.orbital_velocity(t, x, 0.0, z, U)
    eta = comps.elevation(t, x, U)
    for i, ti in enumerate(t):
        assert probe.at(float(ti)) == pytest.approx((u[i], eta[i]), abs=1e-12)
    # the grid path (a block of steps at a time) gives the direct values
    h = 0.05
    assert probe.at(640.0, h) == pytest.approx(probe.at(640.0), abs=1e-12)
    # head seas: under a crest the water moves aft, the inflow rises
    sp = ShipPropeller(BSeriesPropeller(4, 0.55, 1.0, 2.0), 0.2)
    assert sp.advance_speed(U, -0.3) == pytest.approx(0.8 * U + 0.3)


# --- Holtrop-Mennen propulsion factors -------------------------------------------------------------------

def test_holtrop_mennen_propulsion_factors_of_the_paper_ship(paper):
    particulars, d = paper
    for version in ("1982", "1984"):
        f = propulsion_factors(particulars, 10.6 * KNOT, d["propeller"].diameter, d["propeller"].area_ratio, version)
        # a fine single screw: wake and thrust deduction of 0.1-0.3, eta_R about 1 (Holtrop & Mennen's sample)
        assert 0.05 < f.wake_fraction < 0.35 and 0.05 < f.thrust_deduction < 0.3
        assert 0.95 < f.relative_rotative_efficiency < 1.05
    # a larger propeller draws more of the hull's flow: t falls with D in both versions (the D^2 and D^-0.26 terms)
    small = propulsion_factors(particulars, 10.6 * KNOT, 1.6, 0.5)
    big = propulsion_factors(particulars, 10.6 * KNOT, 2.0, 0.5)
    assert big.thrust_deduction < small.thrust_deduction


# --- operating point -------------------------------------------------------------------------------------

def test_operating_point_consistency(paper):
    particulars, d = paper
    sp, f, op = d["ship_propeller"], d["factors"], d["operating_point"]
    p = sp.propeller
    U = 10.6 * KNOT
    assert op.resistance == pytest.approx(holtrop_mennen(particulars, U)["total_N"], rel=1e-12)
    # K_T / J^2 = T / (rho D^2 V_A^2)
    assert op.thrust_coefficient / op.advance_ratio**2 == pytest.approx(
        op.thrust / (sp.rho * p.diameter**2 * (op.ship_speed * (1 - f.wake_fraction)) ** 2), rel=1e-9)
    # the propeller model at that shaft speed gives the thrust, and the thrust the balance
    load = sp.load(op.shaft_speed, U)
    assert load.thrust == pytest.approx(op.thrust, rel=1e-9)
    assert (1 - f.thrust_deduction) * load.thrust == pytest.approx(op.resistance, rel=1e-9)
    assert load.torque * op.shaft_speed == pytest.approx(op.delivered_power, rel=1e-9)
    # and the inverse problem returns the speed (on the formula itself, and on its table: surge.py)
    def r(u):
        return holtrop_mennen(particulars, u)["total_N"]
    assert speed_at_shaft_speed(sp, f.thrust_deduction, r, op.shaft_speed, u_max=8.0) == pytest.approx(U, rel=1e-9)
    r_table = holtrop_mennen_resistance(particulars)
    assert speed_at_shaft_speed(sp, f.thrust_deduction, r_table, op.shaft_speed) == pytest.approx(U, rel=1e-5)
    # the design: the series' range, the engine above the design power by its margins
    assert 0.5 <= p.pitch_ratio <= 1.4 and 0.3 <= p.area_ratio <= 1.05
    assert d["mcr_power_W"] == pytest.approx(d["brake_power_W"] / (0.9 * 0.85), rel=1e-12)
    assert 0.5 < op.open_water_efficiency < 0.8


# --- surge -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("dt", [0.05, 1.0, 30.0])
def test_surge_step_response_exact(dt):
    """Linear resistance c u under a thrust step: u(t) = (1 - t) T / c (1 - exp(-c t / M)) at every step size."""
    m, a11, c, t_ded, thrust = 5.0e5, 3.5e4, 8.0e3, 0.18, 2.5e4
    s = Surge(m, a11, lambda u: c * u, t_ded)
    M = m + a11
    for k in range(1, int(600 / dt) + 1):
        s.step(dt, thrust)
        if k % max(1, int(60 / dt)) == 0:
            exact = (1 - t_ded) * thrust / c * (1 - math.exp(-c * k * dt / M))
            assert s.speed == pytest.approx(exact, rel=1e-10)


def test_surge_reaches_the_holtrop_mennen_balance(paper):
    particulars, d = paper
    r = holtrop_mennen_resistance(particulars)
    m = particulars.rho * particulars.displacement_volume
    a11 = soding_surge_added_mass(particulars.displacement_volume, particulars.length, particulars.rho)
    assert 0.04 < a11 / m < 0.12  # the usual 5-10 % of the mass
    s = Surge(m, a11, r, 0.18)
    thrust = 2.6e4
    for _ in range(1200):
        s.step(1.0, thrust)
    assert r(s.speed) == pytest.approx((1 - 0.18) * thrust, rel=1e-6)


def test_bad_surge_values_refused():
    with pytest.raises(ValueError, match=r"^mass = -1\.0: expected"):
        Surge(-1.0, 0.0, lambda u: u, 0.1)
    with pytest.raises(ValueError, match=r"^thrust_deduction = 1\.2: expected 0 <= t < 1"):
        Surge(1.0, 0.0, lambda u: u, 1.2)


# --- Newman's slowly varying added resistance -------------------------------------------------------------

def test_slowly_varying_added_resistance_equals_the_double_sum():
    comps = SeaState.from_parameters(hs=3.0, tp=8.0, n_components=40, seed=2).components()
    r_aw = 2.0e3 * np.exp(-((comps.omega - 0.9) / 0.3) ** 2)
    sv = SlowlyVaryingAddedResistance(comps, r_aw, 5.45)
    t = np.array([2.0, 30.0, 333.3, 1800.0])
    np.testing.assert_allclose([sv.at(float(x)) for x in t], slowly_varying_double_sum(comps, r_aw, t, 5.45),
                               rtol=1e-10)
    assert sv.mean() == pytest.approx(float(np.sum(comps.amplitude**2 * r_aw)), rel=1e-14)
    assert sv.at(1800.0, 0.05) == pytest.approx(sv.at(1800.0), rel=1e-10)


def test_slowly_varying_added_resistance_of_two_components_is_newmans():
    """Two components: R(t) = a1^2 T1 + a2^2 T2 + a1 a2 (T1 + T2) cos((w_e1 - w_e2) t + phase difference);
    one component: its mean drift force, constant."""
    a, om, ph, T = np.array([0.5, 0.3]), np.array([0.8, 0.9]), np.array([0.3, 1.1]), np.array([1.0e3, 2.0e3])
    comps = WaveComponents(om, a, ph, np.zeros(2))
    U = 4.0
    we = comps.encounter_frequency(U)
    sv = SlowlyVaryingAddedResistance(comps, T, U)
    for t in (0.0, 7.3, 55.0):
        c = comps.complex_amplitudes(0.0)
        expected = (a[0] ** 2 * T[0] + a[1] ** 2 * T[1]
                    + a[0] * a[1] * (T[0] + T[1]) * math.cos((we[0] - we[1]) * t + np.angle(c[0]) - np.angle(c[1])))
        assert sv.at(t) == pytest.approx(expected, rel=1e-12)
    single = SlowlyVaryingAddedResistance(WaveComponents(om[:1], a[:1], ph[:1], np.zeros(1)), T[:1], U)
    assert [single.at(t) for t in (0.0, 3.0, 90.0)] == pytest.approx([a[0] ** 2 * T[0]] * 3, rel=1e-12)


# --- machinery, governors, and the coupled steady states --------------------------------------------------

def _system(paper, shaft_speed, speed, trim=False, governor_period=0.02):
    particulars, design = paper
    system = PropulsionSystem.from_design(particulars, design, shaft_speed, speed, trim=trim,
                                          governor_period=governor_period)
    return system, system.ship_propeller, system.machinery, system.surge


def test_governor_holds_shaft_speed_and_calm_water_steady_state_is_the_operating_point(paper):
    particulars, d = paper
    op, f = d["operating_point"], d["factors"]
    system, sp, mach, surge = _system(paper, 0.8 * op.shaft_speed, 0.8 * op.ship_speed)
    rec = system.run(900.0, 0.1, op.shaft_speed)
    assert rec[-1, 1] == pytest.approx(op.shaft_speed, rel=1e-4)
    # the co-simulation's calm-water steady state is the operating point (speed and delivered power, 0.1 %)
    assert rec[-1, 2] == pytest.approx(op.ship_speed, rel=1e-3)
    assert rec[-1, 4] == pytest.approx(op.delivered_power, rel=1e-3)
    # brake power = delivered power / (eta_S eta_G) at the steady state
    assert rec[-1, 3] == pytest.approx(rec[-1, 4] / (0.98 * 0.99), rel=1e-3)
    # a resistance step of 20 %: the governor brings the shaft speed back (integral action)
    step = 0.2 * op.resistance
    rec2 = system.run(900.0, 0.1, op.shaft_speed, added_resistance=lambda t: step)
    assert np.max(np.abs(rec2[:, 1] / op.shaft_speed - 1)) < 0.01
    assert rec2[-1, 1] == pytest.approx(op.shaft_speed, rel=1e-4)
    # the mean balance at the steady state: R_calm(u) + R_aw = (1 - t) T(u) (+ T_foil, below)
    u = rec2[-1, 2]
    assert surge.resistance(u) + step == pytest.approx((1 - f.thrust_deduction) * sp.load(op.shaft_speed, u).thrust,
                                                       rel=1e-3)


def test_mean_balance_with_added_resistance_and_foil_thrust(paper):
    particulars, d = paper
    op, f = d["operating_point"], d["factors"]
    system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed, trim=True)
    r_aw, t_foil = 0.25 * op.resistance, 0.15 * op.resistance
    rec = system.run(1200.0, 0.2, op.shaft_speed, added_resistance=lambda t: r_aw, foil_thrust=t_foil)
    u = rec[-1, 2]
    assert not mach.governor.at_limit and rec[-1, 1] == pytest.approx(op.shaft_speed, rel=1e-4)
    expected = speed_at_shaft_speed(sp, f.thrust_deduction, surge.resistance, op.shaft_speed, foil_thrust=t_foil,
                                    added_resistance=r_aw)
    assert u == pytest.approx(expected, rel=1e-3)
    assert surge.resistance(u) + r_aw == pytest.approx(
        (1 - f.thrust_deduction) * sp.load(op.shaft_speed, u).thrust + t_foil, rel=1e-3)
    assert u < op.ship_speed  # the net added resistance costs speed at the same shaft speed


def test_heavy_running_meets_the_engines_torque_limit(paper):
    """Half as much again resistance at the design shaft speed asks more torque than the load diagram allows there
    (its air limit, Q_max ~ N below the MCR speed): the governor saturates and the shaft slows."""
    particulars, d = paper
    op = d["operating_point"]
    system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed, trim=True)
    rec = system.run(900.0, 0.2, op.shaft_speed, added_resistance=lambda t: 0.5 * op.resistance)
    assert mach.governor.at_limit and mach.fuel_index == 1.0
    assert rec[-1, 1] < 0.99 * op.shaft_speed
    assert mach.brake_power == pytest.approx(mach.engine.power_limit(mach.engine_speed), rel=1e-12)


def test_constant_power_mode_holds_power(paper):
    particulars, d = paper
    op, f = d["operating_point"], d["factors"]
    system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed)
    target = 0.8 * d["mcr_power_W"]
    outer = SetpointController("power", target, op.shaft_speed, 0.0, 2e-5, mach.max_shaft_speed(),
                               reach=d["mcr_power_W"])
    rec = system.run(1500.0, 0.1, outer)
    tail = rec[rec[:, 0] > 1300.0]
    assert np.mean(tail[:, 3]) == pytest.approx(target, rel=2e-3)
    # the speed is the calm-water speed at that power (delivered = brake x eta_S eta_G)
    u = speed_at_delivered_power(sp, f.thrust_deduction, surge.resistance, target * 0.98 * 0.99)
    assert tail[-1, 2] == pytest.approx(u, rel=2e-3)
    with pytest.raises(ValueError, match=r"^setpoint = .* above the engine's reach"):
        SetpointController("power", 1.1 * d["mcr_power_W"], op.shaft_speed, 0.0, 1e-5, 20.0, reach=d["mcr_power_W"])


def test_governor_does_not_wind_up():
    pi = PIController(0.5, 0.2, 0.0, 1.0)
    for _ in range(1000):  # a long time far below the setpoint: output at its upper limit
        assert pi.step(10.0, 0.1) == 1.0
    assert pi.at_limit
    # the error reverses: the output leaves the limit at once (a wound-up integrator would hold it there)
    assert pi.step(-1.0, 0.1) < 1.0


def test_engine_load_diagram():
    e = Engine(240e3, 157.0)
    assert e.torque_limit(157.0) * 157.0 == pytest.approx(240e3)
    assert e.torque_limit(0.5 * 157.0) == pytest.approx(0.5 * e.mcr_torque)  # air limit, P ~ N^2
    assert e.torque_limit(1.04 * 157.0) == pytest.approx(e.mcr_torque)  # mean effective pressure limit
    assert e.torque_limit(1.06 * 157.0) == 0.0  # overspeed
    with pytest.raises(ValueError, match=r"^mcr_power = 0: expected"):
        Engine(0, 157.0)
    with pytest.raises(ValueError, match=r"^gear_ratio = -2: expected"):
        Transmission(-2)


def test_constant_ship_speed_mode_holds_the_speed(paper):
    particulars, d = paper
    op, f = d["operating_point"], d["factors"]
    system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed, trim=True)
    target = 10.0 * KNOT
    # PI on ship speed about the design shaft speed: kp ~ the plant's inverse gain U / Omega, ki = kp / its
    # time constant M / R' (about 70 s)
    outer = SetpointController("ship_speed", target, op.shaft_speed, 3.0, 0.04, mach.max_shaft_speed())
    rec = system.run(1500.0, 0.2, outer)
    assert rec[-1, 2] == pytest.approx(target, rel=1e-3)
    at_10 = operating_point(sp, f.thrust_deduction, surge.resistance(target), target)
    assert rec[-1, 1] == pytest.approx(at_10.shaft_speed, rel=2e-3)


def test_mean_speed_at_constant_power_in_waves_is_the_mean_balance(paper):
    """Head seas, Hs 3 m: the wave's axial velocity at the propeller and Newman's slowly varying added resistance
    (an R_aw(w) curve of the paper ship's order, peaked near its pitch resonance; the balance's methods give
    the real one at the kinds' level), a foil thrust, constant power.  The run's mean speed is the mean
    balance's, R_calm(u) + R_aw = (1 - t) T(u, n_mean) + T_foil, within 1 %; with the propeller breaking the
    surface (its immersion under the wave) the mean thrust falls and the ship runs slower than that balance."""
    particulars, d = paper
    op, f = d["operating_point"], d["factors"]
    comps = SeaState.from_parameters(hs=3.0, tp=7.0, n_components=80, seed=3).components()
    r_aw_per_a2 = 4.0e3 * np.exp(-((comps.encounter_frequency(op.ship_speed) - 1.3) / 0.4) ** 2)
    t_foil = 0.10 * op.resistance
    target = 0.75 * d["mcr_power_W"]
    speeds = []
    for immersion in (False, True):
        system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed, trim=True, governor_period=0.05)
        outer = SetpointController("power", target, op.shaft_speed, 0.0, 2e-5, mach.max_shaft_speed())
        rec = system.run(2400.0, 0.2, outer, comps, r_aw_per_a2, t_foil, immersion=immersion)
        tail = rec[rec[:, 0] > 600.0]
        assert np.mean(tail[:, 3]) == pytest.approx(target, rel=5e-3)
        assert np.std(tail[:, 2]) > 0.0  # the sea moves the ship
        r_aw_mean = np.mean(tail[:, 6])
        assert r_aw_mean == pytest.approx(SlowlyVaryingAddedResistance(comps, r_aw_per_a2, op.ship_speed).mean(),
                                          rel=0.15)  # the record's mean of Newman's force
        balance = speed_at_shaft_speed(sp, f.thrust_deduction, surge.resistance, float(np.mean(tail[:, 1])),
                                       foil_thrust=t_foil, added_resistance=r_aw_mean)
        speeds.append((float(np.mean(tail[:, 2])), balance, float(np.mean(tail[:, 7] < 1))))
    (u, balance, emerged), (u_imm, balance_imm, emerged_imm) = speeds
    assert emerged == 0.0 and u == pytest.approx(balance, rel=0.01)
    assert emerged_imm > 0.05 and u_imm < balance_imm


def test_tabulated_holtrop_mennen_is_the_formula(paper):
    particulars, _ = paper
    r = holtrop_mennen_resistance(particulars)
    for u in np.linspace(1.0, r.max_speed, 97):
        assert r(float(u)) == pytest.approx(holtrop_mennen(particulars, float(u))["total_N"], rel=1e-5)
    assert r(0.0) == 0.0
    with pytest.raises(ValueError, match=r"^speed = 9\.5 m/s: above 8\.859 m/s, Fn = 0\.4"):
        r(9.5)


@pytest.mark.parametrize("dt", [0.5, 1.0])
def test_machinery_is_stable_at_long_macro_steps(paper, dt):
    """The propeller's torque is held as a coefficient over the step (its damping of the shaft acts inside it):
    at macro steps well above the shaft's time constant (0.16 s) the governor still holds the shaft speed."""
    op = paper[1]["operating_point"]
    system, sp, mach, surge = _system(paper, op.shaft_speed, op.ship_speed, trim=True)
    rec = system.run(300.0, dt, op.shaft_speed, added_resistance=lambda t: 0.1 * op.resistance if t > 20 else 0.0)
    assert np.all(np.isfinite(rec)) and np.max(np.abs(rec[:, 1] / op.shaft_speed - 1)) < 0.01
    assert rec[-1, 1] == pytest.approx(op.shaft_speed, rel=1e-4)


def test_surge_added_mass_from_the_database_or_sodings_estimate(paper):
    import xarray as xr

    from flapfoil.models.hydrodynamic_database import default_database_path

    particulars, _ = paper
    with xr.open_dataset(default_database_path("paper_ship")) as ds:
        value, source = surge_added_mass(ds, particulars.displacement_volume, particulars.length)
        assert "Söding" in source and value == soding_surge_added_mass(particulars.displacement_volume,
                                                                       particulars.length)
        # a database that holds surge gives its own low-frequency value
        dofs = ["Surge", "Heave"]
        a = np.zeros((2, 3, 2, 2))
        a[:, :, 0, 0] = [[4.0e4, 3.9e4, 3.8e4], [4.1e4, 4.0e4, 3.9e4]]
        db = xr.Dataset({"added_mass": (("forward_speed", "omega", "influenced_dof", "radiating_dof"), a)},
                        coords={"forward_speed": [0.0, 5.0], "omega": [0.2, 0.5, 1.0], "influenced_dof": dofs,
                                "radiating_dof": dofs})
        assert surge_added_mass(db, 500.0, 50.0) == (4.0e4, "the hydrodynamic database's surge added mass at its "
                                                            "lowest frequency")
