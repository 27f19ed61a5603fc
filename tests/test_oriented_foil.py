"""The foil at any orientation: the vertical foil in sway is the horizontal one in heave; moments; linear terms."""

import math

import numpy as np
import pytest

from flapfoil.models.coupled_frequency_domain import wing_linear_terms
from flapfoil.models.oriented_foil import HullMotion, OrientedFoil, linear_foil_terms
from flapfoil.models.wing import FlappingWing, WingGeometry, WingKinematics

U = 5.453111
X_R, Z_R = -0.264, -1.0


def _cycle(amplitude=1.0, omega=1.2, n=80):
    t = np.linspace(0.0, 2 * math.pi / omega, n, endpoint=False)
    return t, amplitude * np.sin(omega * t), amplitude * omega * np.cos(omega * t), -amplitude * omega**2 * np.sin(omega * t)


@pytest.mark.parametrize("lift_model,unsteady", [("linear", False), ("naca0012_static", False), ("linear", True)])
def test_vertical_foil_in_pure_sway_gives_the_thrust_of_the_horizontal_foil_in_the_same_heave(lift_model, unsteady):
    # symmetry: turning the whole problem by 90 deg about x maps heave to sway, the wing's normal z to y
    t, y, v, a = _cycle(amplitude=1.5)
    vertical = OrientedFoil(position=(-5.0, 0.0, -4.0), dihedral_deg=90.0, speed=U, rotation_centre=(X_R, Z_R),
                            lift_model=lift_model, unsteady=unsteady)
    horizontal = FlappingWing(WingGeometry(), x_position=15.0, depth=7.0, speed=U, rotation_centre=(X_R, Z_R),
                              lift_model=lift_model, unsteady=unsteady)
    dt = t[1] - t[0]
    thrust_v, thrust_h = [], []
    for yi, vi, ai in zip(y, v, a):
        theta = 0.5 * math.atan(vi / U)  # the paper's law on the foil's own motion along its normal
        out_v = vertical.forces(HullMotion((yi, 0, 0, 0, 0), (vi, 0, 0, 0, 0), (ai, 0, 0, 0, 0)), theta)
        k = WingKinematics(heave=yi, pitch=0.0, heave_velocity=vi, pitch_velocity=0.0, theta=theta,
                           heave_acceleration=ai)
        out_h = horizontal.forces(k)
        thrust_v.append(out_v["thrust"])
        thrust_h.append(out_h["thrust"])
        assert out_v["sway_force"] == pytest.approx(out_h["heave_force"], rel=1e-12, abs=1e-9)
        assert out_v["heave_force"] == 0.0
        # side force below the rotation centre rolls the ship; ahead of it, yaws it
        assert out_v["roll_moment"] == pytest.approx(-(-4.0 - Z_R) * out_v["sway_force"], rel=1e-12, abs=1e-9)
        assert out_v["yaw_moment"] == pytest.approx((-5.0 - X_R) * out_v["sway_force"] - yi * out_v["thrust"],
                                                    rel=1e-12, abs=1e-9)
        vertical.wing.advance_unsteady(vertical.kinematics(HullMotion((yi, 0, 0, 0, 0), (vi, 0, 0, 0, 0)), theta), dt)
        horizontal.advance_unsteady(k, dt)
    np.testing.assert_allclose(thrust_v, thrust_h, rtol=1e-12, atol=1e-9)
    assert np.mean(thrust_v) > 0  # a flapping foil at w = 0.5 pushes


def test_horizontal_orientation_reproduces_the_bow_wing_with_its_lever_arms():
    # dihedral 0 at (15, 0, -7): the existing wing's heave force, pitch moment (thrust moment included), thrust
    foil = OrientedFoil(position=(15.0, 0.0, -7.0), dihedral_deg=0.0, speed=U, rotation_centre=(X_R, Z_R),
                        lift_model="naca0012_static")
    wing = FlappingWing(WingGeometry(), x_position=15.0, depth=7.0, speed=U, rotation_centre=(X_R, Z_R),
                        lift_model="naca0012_static", include_thrust_moment=True)
    for heave, pitch, hv, pv, th, vinc in [(0.3, 0.02, 1.1, -0.05, 0.1, 0.4), (-0.8, -0.03, -0.6, 0.08, -0.2, -1.2)]:
        out = foil.forces(HullMotion((0, heave, 0, pitch, 0), (0, hv, 0, pv, 0)), th, incident_velocity=(0.0, vinc))
        ref = wing.forces(WingKinematics(heave, pitch, hv, pv, th, incident_vertical_velocity=vinc))
        for key_ours, key_ref in (("heave_force", "heave_force"), ("pitch_moment", "pitch_moment"),
                                  ("thrust", "thrust"), ("angle_of_attack", "angle_of_attack")):
            assert out[key_ours] == pytest.approx(ref[key_ref], rel=1e-12), key_ours
        assert out["sway_force"] == 0.0 and out["roll_moment"] == 0.0


def test_the_vertical_foil_sees_sway_roll_and_yaw_as_a_rigid_point_of_the_hull():
    # velocity of the foil's centre along y from a small rigid rotation of the hull about the rotation centre
    x, z = 8.0, -4.5
    foil = OrientedFoil(position=(x, 0.0, z), dihedral_deg=90.0, speed=U, rotation_centre=(X_R, Z_R))
    eps = 1e-6
    r = np.array([x - X_R, 0.0, z - Z_R])
    for mode, axis in ((2, np.array([1.0, 0, 0])), (4, np.array([0, 0, 1.0]))):  # roll about x, yaw about z
        moved = r + eps * np.cross(axis, r)
        dy = moved[1] - r[1]
        rates = [0.0] * 5
        rates[mode] = eps
        k = foil.kinematics(HullMotion(velocity=tuple(rates)), 0.0)
        assert k.heave_velocity == pytest.approx(dy, rel=1e-9)
    # yaw bow to port turns the foil's chord toward +y: more angle of attack, like pitch bow up for the bow wing
    k = foil.kinematics(HullMotion(displacement=(0, 0, 0, 0, 0.01)), 0.0)
    assert foil.wing.quasi_steady_angle_of_attack(k) == pytest.approx(0.01)
    # the transverse orbital velocity is the vertical foil's inflow, the vertical one is spanwise (none)
    k = foil.kinematics(HullMotion(), 0.0, incident_velocity=(0.7, 3.0))
    assert k.incident_vertical_velocity == 0.7


def test_linear_terms_reduce_to_the_bow_wing_reference_and_give_the_vertical_foil_roll_damping():
    omega = np.array([0.5, 1.0])
    wing = FlappingWing(WingGeometry(), x_position=15.0, depth=7.0, speed=U, rotation_centre=(X_R, Z_R))
    foil = OrientedFoil(position=(15.0, 0.0, -7.0), dihedral_deg=0.0, speed=U, rotation_centre=(X_R, Z_R))
    from flapfoil.models.coupled_frequency_domain import incident_vertical_velocity

    d_ref, c_ref, f_ref = wing_linear_terms(wing, 0.5, omega)
    d, c, f = linear_foil_terms(foil, 0.5, incident_vertical_velocity(wing, omega), modes=("Heave", "Pitch"))
    np.testing.assert_allclose(d, d_ref, rtol=1e-12)
    np.testing.assert_allclose(c, c_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(f, f_ref, rtol=1e-12)
    # a vertical foil 3.5 m below the rotation centre damps roll by (1 - w) G/U dz^2, positive
    vertical = OrientedFoil(position=(0.0, 0.0, -4.5), dihedral_deg=90.0, speed=U, rotation_centre=(X_R, Z_R))
    d, c, _ = linear_foil_terms(vertical, 0.5, np.zeros(2), modes=("Sway", "Roll", "Yaw"))
    G = vertical.linear_gain()
    assert d[1, 1] == pytest.approx(0.5 * G / U * 3.5**2)
    assert np.all(np.linalg.eigvalsh(d) >= -1e-9 * G)
    # yaw sets the angle of attack: a side force G xi6 to port, with its levers 3.5 m (roll) and -x_r (yaw)
    np.testing.assert_allclose(c[:, 2], -G * np.array([1.0, 3.5, -X_R]), rtol=1e-12)
    np.testing.assert_array_equal(c[:, :2], 0.0)


def test_bad_orientation_and_position_name_the_field():
    with pytest.raises(ValueError, match="dihedral_deg = 120"):
        OrientedFoil(dihedral_deg=120.0)
    with pytest.raises(ValueError, match="position z = 1.0"):
        OrientedFoil(position=(0.0, 0.0, 1.0))
