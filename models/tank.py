"""Towing-tank mode: the wing in calm water under prescribed harmonic heave and pitch.

As in the flapping-foil literature (e.g. Read, Hover & Triantafyllou 2003):
heave h(t) = h0 sin(w t), pitch theta(t) = theta0 sin(w t + psi), forward
speed U.  The angle of attack is alpha(t) = theta(t) - atan(h'(t)/U); theta0
is set so that max |alpha| over the cycle equals alpha_max.  Strouhal number
St = 2 f h0 / U.  Mean thrust coefficient C_T = T / (1/2 rho U^2 S), input
power P = -(F_z h' + M_pivot theta') (the heave and pitch actuators work
against the hydrodynamic force and moment), efficiency eta = T U / P, as a
tank measures it from the heave force and pitch torque on the carriage.

numpy only (the prescribed motion is embedded in the PrescribedMotion FMU).
"""

from __future__ import annotations

import math

import numpy as np

from .constants import KINEMATIC_VISCOSITY_FRESH_WATER, RHO_FRESH_WATER
from .wing import WAGNER_B, FlappingWing, WingGeometry, WingKinematics


class HarmonicMotion:
    """h(t) = h0 sin(w t), theta(t) = theta0 sin(w t + psi), and their derivatives."""

    def __init__(self, h0, omega, theta0, psi):
        if not (h0 >= 0 and omega > 0):
            raise ValueError(f"h0 = {h0!r}, omega = {omega!r}: expected h0 >= 0 m and omega > 0 rad/s")
        self.h0, self.omega, self.theta0, self.psi = float(h0), float(omega), float(theta0), float(psi)

    def at(self, t):
        w, s = self.omega, math.sin(self.omega * t)
        c = math.cos(self.omega * t)
        sp, cp = math.sin(w * t + self.psi), math.cos(w * t + self.psi)
        return {"heave": self.h0 * s, "heave_velocity": self.h0 * w * c, "heave_acceleration": -self.h0 * w * w * s,
                "theta": self.theta0 * sp, "theta_rate": self.theta0 * w * cp,
                "theta_acceleration": -self.theta0 * w * w * sp}


class AlphaMaxUnreachable(ValueError):
    """No pitch amplitude gives the asked peak angle of attack (the heave-induced angle is too curved)."""


def _alpha_peak(h0, omega, speed, psi, n=721):
    """peak(theta0): max over the cycle of |theta0 sin(w t + psi) - atan(h'(t)/U)|, for arrays of theta0."""
    t = np.linspace(0, 2 * math.pi / omega, n)
    heave_angle = np.arctan(h0 * omega * np.cos(omega * t) / speed)
    pitch = np.sin(omega * t + psi)
    return lambda theta0: np.max(np.abs(np.multiply.outer(np.atleast_1d(theta0), pitch) - heave_angle), axis=-1)


def pitch_amplitude_for_alpha_max(h0, omega, speed, alpha_max, psi, n=721):
    """theta0 such that max over the cycle of |theta(t) - atan(h'(t)/U)| = alpha_max.

    The peak angle is not monotonic in theta0: from theta0 = 0 (the heave-induced angle beta alone)
    it falls while the pitch feathers the foil into the inflow, then rises again as the pitch
    over-feathers it (the angle reversed: the foil then takes energy out of the flow, C_T < 0).
    The root taken is the first crossing from theta0 = 0: on the falling branch when beta > alpha_max;
    when beta < alpha_max the pitch must add to the heave angle and theta0 < 0 (the crossing on the
    negative side).  Raises :class:`AlphaMaxUnreachable` when no theta0 in [-90, 90] deg gives alpha_max.
    """
    peak = _alpha_peak(h0, omega, speed, psi, n)
    side = 1.0 if peak(0.0)[0] > alpha_max else -1.0
    grid = side * np.linspace(0.0, math.pi / 2, 361)
    excess = peak(grid) - alpha_max
    cross = np.nonzero(np.sign(excess[1:]) != np.sign(excess[:-1]))[0]
    if excess[0] == 0.0:
        return 0.0
    if cross.size == 0:
        # the peak's minimum may dip below alpha_max between two grid points: find it (ternary search)
        i = int(np.argmin(excess))
        a, b = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, grid.size - 1)])
        for _ in range(80):
            m1, m2 = a + (b - a) / 3, b - (b - a) / 3
            a, b = (a, m2) if peak(m1)[0] < peak(m2)[0] else (m1, b)
        best = peak(0.5 * (a + b))[0]
        if best > alpha_max:
            raise AlphaMaxUnreachable(f"alpha_max = {math.degrees(alpha_max):.4g} deg cannot be met: the peak angle "
                                      f"of attack is at best {math.degrees(best):.4g} deg at this heave and phase")
        lo, hi, f_lo = float(grid[max(i - 1, 0)]), 0.5 * (a + b), excess[max(i - 1, 0)]
    else:
        lo, hi = float(grid[cross[0]]), float(grid[cross[0] + 1])
        f_lo = excess[cross[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = peak(mid)[0] - alpha_max
        if np.sign(f_mid) == np.sign(f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def tank_test(strouhal, h0_over_chord=0.75, alpha_max=math.radians(15.0), psi=math.radians(90.0),
              geometry=WingGeometry(), speed=1.0, lift_model="naca0012_static", unsteady=True, chi=1.0,
              cycles=8, steps_per_cycle=400, rho=RHO_FRESH_WATER, reynolds=None,
              kinematic_viscosity=KINEMATIC_VISCOSITY_FRESH_WATER):
    """Mean C_T, C_P and efficiency of the wing in the towing tank at one Strouhal number.

    C_T = T/(1/2 rho U^2 S), C_P = P/(1/2 rho U^3 S) with P the mean of -(F_z h' + M_pivot theta'),
    eta = T U / P.  The section data are taken at ``reynolds`` (default U c_mac / nu, fresh water).
    Neglected: the wing's inertia (the actuators' inertial power averages to zero over a cycle) and
    viscous damping of the pitch and heave bearings.  Raises :class:`AlphaMaxUnreachable`.
    """
    chord = geometry.mean_aerodynamic_chord
    h0 = h0_over_chord * chord
    omega = math.pi * strouhal * speed / h0  # St = 2 f h0 / U
    theta0 = pitch_amplitude_for_alpha_max(h0, omega, speed, alpha_max, psi)
    motion = HarmonicMotion(h0, omega, theta0, psi)
    wing = FlappingWing(geometry, x_position=0.0, depth=10.0 * chord, speed=speed, rotation_centre=(0.0, 0.0),
                        lift_model=lift_model, chi=chi, unsteady=unsteady, include_thrust_moment=False, rho=rho,
                        reynolds=reynolds, kinematic_viscosity=kinematic_viscosity)
    period = 2 * math.pi / omega
    dt = period / steps_per_cycle
    # average over the last cycles//2 cycles, after the slowest Wagner state has settled (three of its time
    # constants) or cycles - cycles//2 cycles, whichever is longer: at low St a few cycles are not enough
    settle = 3.0 / min(WAGNER_B) * 0.5 * chord / speed if unsteady else 0.0
    cycles = max(cycles, cycles // 2 + math.ceil(settle / period))
    n = cycles * steps_per_cycle
    thrust = np.empty(n)
    power = np.empty(n)
    alpha = np.empty(n)
    stalled = np.empty(n)
    for i in range(n):
        t = (i + 1) * dt
        m = motion.at(t)
        k = WingKinematics(m["heave"], 0.0, m["heave_velocity"], 0.0, m["theta"], m["theta_rate"], 0.0,
                           m["heave_acceleration"], 0.0, m["theta_acceleration"])
        wing.advance_unsteady(k, dt)
        f = wing.forces(k)
        thrust[i] = f["thrust"]
        power[i] = -(f["heave_force"] * m["heave_velocity"] + f["pivot_torque"] * m["theta_rate"])
        alpha[i] = f["angle_of_attack"]
        stalled[i] = f["stalled"]
    last = slice(n - (cycles // 2) * steps_per_cycle, n)  # whole cycles after the start-up transient
    q = 0.5 * rho * speed**2 * geometry.area
    mean_t, mean_p = float(thrust[last].mean()), float(power[last].mean())
    return {"strouhal": strouhal, "h0_over_chord": h0_over_chord, "alpha_max_deg": math.degrees(alpha_max),
            "psi_deg": math.degrees(psi), "theta0_deg": math.degrees(theta0),
            "reduced_frequency": omega * chord / (2 * speed), "reynolds": wing.reynolds,
            "thrust_coefficient": mean_t / q, "power_coefficient": mean_p / (q * speed),
            "efficiency": mean_t * speed / mean_p if mean_p > 0 else float("nan"),
            "alpha_peak_deg": float(np.degrees(np.max(np.abs(alpha[last])))),
            "stall_fraction": float(np.mean(stalled[last] > 0.5))}


def plunge_lift_phasor(wing: FlappingWing, reduced_frequency, heave_angle=1e-3, periods=6, steps_per_period=400):
    """Steady-state lift phasor of the wing in pure harmonic plunge z = h0 sin(w t), calm water.

    k = w b / U with b the mean semichord; h0 is chosen so the heave-induced angle h0 w / U is
    ``heave_angle``.  Returns (Lhat, h0, w) with L(t) = Im(Lhat e^{iwt}) after the Wagner
    transient has died out (the slowest state's time constant, three times over).
    """
    b = 0.5 * wing.geometry.mean_aerodynamic_chord
    omega = reduced_frequency * wing.speed / b
    h0 = heave_angle * wing.speed / omega
    wing.wagner_state = [0.0] * len(wing.wagner_state)
    period = 2 * math.pi / omega
    dt = period / steps_per_period
    n = int(round((3.0 / min(WAGNER_B) * b / wing.speed + periods * period) / dt))
    t = (np.arange(n) + 1) * dt
    lift = np.empty(n)
    for i, tk in enumerate(t):
        s, c = math.sin(omega * tk), math.cos(omega * tk)
        kin = WingKinematics(h0 * s, 0.0, h0 * omega * c, 0.0, 0.0, heave_acceleration=-h0 * omega**2 * s)
        wing.advance_unsteady(kin, dt)
        lift[i] = wing.forces(kin)["lift"]
    last = t > t[-1] - 4 * period
    m = np.column_stack([np.sin(omega * t[last]), np.cos(omega * t[last])])
    cs, cc = np.linalg.lstsq(m, lift[last], rcond=None)[0]
    return complex(cs, cc), h0, omega


def theodorsen_plunge_lift(wing: FlappingWing, reduced_frequency, h0, omega):
    """Theodorsen's lift phasor for the same plunge (added mass + C(k) x circulatory; needs scipy)."""
    from scipy.special import hankel2

    k = reduced_frequency
    C = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
    m_a = math.pi * wing.rho / 4 * wing.geometry.chord_squared_integral
    q_area = 0.5 * wing.rho * wing.speed**2 * wing.geometry.area
    zd, zdd = 1j * omega * h0, -(omega**2) * h0
    return complex(m_a * (-zdd) + q_area * wing.lift_curve.slope * C * (-zd / wing.speed))
