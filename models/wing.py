"""The flapping wing: planform, kinematics at the wing, quasi-steady or unsteady forces.

Sign convention (docs/design.md, :mod:`constants`): ship axes x forward, z up;
pitch xi5 bow down positive; the wing's self-pitch theta relative to the
hull nose up positive.  At the wing, z_w = xi3 - (x_w - x_r) xi5 and the
relative inflow is V = (-U, v_inc - dz_w/dt); the inflow angle is
phi = atan((v_inc - dz_w/dt) / U) and the angle of attack
alpha = theta - xi5 + phi.  Lift acts normal to V, (sin phi, cos phi);
drag along it, (-cos phi, sin phi):

    thrust   T   = L sin phi - D cos phi        (+x)
    vertical F_z = L cos phi + D sin phi        (+z, on the hull)
    pitch    M5  = (z_w - z_r) T - (x_w - x_r) F_z   (about the rotation centre, bow down +)

The first term of M5 (thrust acting below the rotation centre) trims the
ship bow-up; the paper keeps only the second (``include_thrust_moment``).

The paper's assumptions, as options (the defaults are the physical reading):

* ``inflow``: 'relative' (v_inc in phi) or 'hull_motion' (the paper's eq. 3:
  phi = atan(-dz_w/dt / U), the incident orbital velocity left out).
* ``lift_normal_to``: 'inflow' (lift normal to V, tilted forward by phi) or
  'chord' (normal to the chord, tilted forward by the chord's nose-down angle
  psi = xi5 - theta: T = L sin psi - D cos phi, the other reading of the
  paper's eq. 20).  Drag stays along the inflow.
* ``dynamic_pressure``: 'inflow' (1/2 rho |V|^2 S) or 'forward_speed' (1/2 rho U^2 S).
* ``drag`` of the linear model: 'none' or 'parametric' (:mod:`lift_curves`).

Unsteady option: Wagner's indicial lift as four first-order states
(coefficients fitted to Theodorsen's function, :data:`WAGNER_A`, :data:`WAGNER_B`)
driven by the three-quarter-chord angle, plus Theodorsen's non-circulatory
(added-mass) lift and pivot moment, with the span integral of pi rho (c/2)^2
and the mean aerodynamic semichord in the lever terms (a strip-theory
extension of the 2-D theory; the circulatory lift uses the finite-span curve).

numpy only: embedded in the Wing FMU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import KINEMATIC_VISCOSITY_SEA_WATER, RHO_SEA_WATER
from .dynamic_stall import LeishmanBeddoes
from .lift_curves import PROFILE_DRAG_NACA0012, LiftCurve

#: the paper's assumptions: each option's values, the index of a value its integer code in the FMUs (0 the
#: default, physical reading)
INFLOW = ("relative", "hull_motion")
LIFT_NORMAL_TO = ("inflow", "chord")
DYNAMIC_PRESSURE = ("inflow", "forward_speed")
DRAG = ("none", "parametric")  # the linear model's drag (lift_curves)
#: scenario ``wing:`` key -> (the Wing and VerticalFoil FMUs' parameter, its values in code order): the one
#: table the kinds (value -> code) and the slaves (code -> value) read
OPTIONS = {"inflow": ("inflow", INFLOW), "lift_normal_to": ("lift_normal_to", LIFT_NORMAL_TO),
           "dynamic_pressure": ("dynamic_pressure", DYNAMIC_PRESSURE), "drag": ("drag_model", DRAG)}

#: Wagner function phi(s) = 1 - sum A_i exp(-b_i s), s = U t / (c/2): four terms fitted to Theodorsen's
#: C(k) = H1(k) / (H1(k) + i H0(k)) over 0.005 <= k <= 3 (max |error| 0.23 %; see fit_wagner_coefficients).
WAGNER_A = (0.021586, 0.108451, 0.257298, 0.111205)
WAGNER_B = (0.007768, 0.052015, 0.185914, 0.591270)


def _check_speed(speed):
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed = {speed!r}: the wing needs a forward speed > 0 m/s")


@dataclass(frozen=True)
class WingGeometry:
    """Trapezoidal planform [m, deg] and the pivot as a fraction of the chord from the leading edge."""

    span: float = 6.0
    root_chord: float = 1.0
    tip_chord: float = 0.5
    sweep_le_deg: float = 9.4
    pivot_fraction: float = 1.0 / 3.0

    def __post_init__(self):
        for key in ("span", "root_chord", "tip_chord"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{key} = {v!r}: expected a length > 0 m")
        if self.tip_chord > self.root_chord:
            raise ValueError(f"tip_chord = {self.tip_chord}: expected <= root_chord = {self.root_chord}")
        if not (0.0 <= self.pivot_fraction <= 1.0):
            raise ValueError(f"pivot_fraction = {self.pivot_fraction!r}: expected a chord fraction in [0, 1]")
        if not (-60 < self.sweep_le_deg < 60):
            raise ValueError(f"sweep_le_deg = {self.sweep_le_deg!r}: expected between -60 and 60 deg")

    @property
    def area(self):
        """Planform area S_w [m^2]."""
        return 0.5 * self.span * (self.root_chord + self.tip_chord)

    @property
    def aspect_ratio(self):
        return self.span**2 / self.area

    @property
    def taper_ratio(self):
        return self.tip_chord / self.root_chord

    @property
    def mean_aerodynamic_chord(self):
        lam = self.taper_ratio
        return 2.0 / 3.0 * self.root_chord * (1 + lam + lam**2) / (1 + lam)

    @property
    def span_efficiency(self):
        """Span efficiency e of the planform's induced drag (Glauert's lifting line, 2 pi sections)."""
        cr, ct = self.root_chord, self.tip_chord
        return glauert_span_efficiency(self.span, lambda eta: cr - (cr - ct) * eta)

    @property
    def chord_squared_integral(self):
        """int c(y)^2 dy over the span [m^3] (non-circulatory added mass pi rho/4 of it)."""
        cr, ct = self.root_chord, self.tip_chord
        return self.span * (cr**2 + cr * ct + ct**2) / 3.0


@dataclass(slots=True)
class WingKinematics:
    """What the wing sees at one instant (SI; ship axes)."""

    heave: float
    pitch: float
    heave_velocity: float
    pitch_velocity: float
    theta: float  # self-pitch relative to the hull, nose up +
    theta_rate: float = 0.0
    incident_vertical_velocity: float = 0.0  # v_inc at the wing
    heave_acceleration: float = 0.0
    pitch_acceleration: float = 0.0
    theta_acceleration: float = 0.0


class FlappingWing:
    """A wing at (x_w, -depth) under a hull pitching about (x_r, z_r), at forward speed U.

    lift_model: 'linear', 'naca0012_static' or 'naca0012_dynamic_stall' (:mod:`lift_curves`,
    :mod:`dynamic_stall`); unsteady: Wagner lift states and added-mass lift.  The NACA 0012
    section data are taken at ``reynolds``, by default U c_mac / nu.

    ``speed`` is the nominal speed, and the inflow speed until :meth:`set_speed` gives another (the ship's
    speed through the water, from a surge model): ``speed`` is the current one, ``nominal_speed`` the
    constructor's.  Chosen at construction and kept at the nominal speed: the Reynolds number of the lift
    curve (its section data), and whatever places the wing in the earth frame (the Wing FMU's wave probe,
    whose encounter follows the hull's linear seakeeping at the nominal speed): only the relative inflow
    follows the current speed.
    """

    def __init__(self, geometry=WingGeometry(), x_position=15.0, depth=7.0, speed=5.453111,
                 rotation_centre=(0.0, 0.0), lift_model="linear", chi=1.0, unsteady=False,
                 include_thrust_moment=True, rho=RHO_SEA_WATER, reynolds=None,
                 kinematic_viscosity=KINEMATIC_VISCOSITY_SEA_WATER, *, inflow="relative", lift_normal_to="inflow",
                 dynamic_pressure="inflow", drag="none", profile_drag=PROFILE_DRAG_NACA0012, span_efficiency=None):
        for key, value, allowed in (("inflow", inflow, INFLOW), ("lift_normal_to", lift_normal_to, LIFT_NORMAL_TO),
                                    ("dynamic_pressure", dynamic_pressure, DYNAMIC_PRESSURE)):
            if value not in allowed:
                raise ValueError(f"{key} = {value!r}: expected one of {', '.join(allowed)}")
        _check_speed(speed)
        if not (depth > 0):
            raise ValueError(f"depth = {depth!r}: expected the wing below the calm waterline (depth > 0 m)")
        self.geometry = geometry
        self.x_position = float(x_position)
        self.depth = float(depth)
        #: the inflow speed U [m/s] (set_speed); nominal_speed: the constructor's
        self.speed = self.nominal_speed = float(speed)
        self.x_r, self.z_r = (float(v) for v in rotation_centre)
        if reynolds is None:
            if not (kinematic_viscosity > 0):
                raise ValueError(f"kinematic_viscosity = {kinematic_viscosity!r}: expected > 0 m^2/s")
            reynolds = self.nominal_speed * geometry.mean_aerodynamic_chord / kinematic_viscosity
        #: Reynolds number of the section data (U c_mac / nu at the nominal speed unless given)
        self.reynolds = float(reynolds)
        self.lift_curve = LiftCurve(lift_model, geometry.aspect_ratio, chi, drag=drag, profile_drag=profile_drag,
                                    span_efficiency=(geometry.span_efficiency if span_efficiency is None
                                                     else span_efficiency),
                                    reynolds=None if lift_model == "linear" else self.reynolds)
        self.dynamic_stall = LeishmanBeddoes(self.lift_curve) if lift_model == "naca0012_dynamic_stall" else None
        self.inflow, self.lift_normal_to, self.dynamic_pressure = inflow, lift_normal_to, dynamic_pressure
        self._relative_inflow = inflow == "relative"
        self._lift_normal_to_chord = lift_normal_to == "chord"
        self._inflow_pressure = dynamic_pressure == "inflow"
        self.unsteady = bool(unsteady)
        self.include_thrust_moment = bool(include_thrust_moment)
        self.rho = float(rho)
        self.wagner_state = [0.0] * len(WAGNER_A)  # the lag states [rad], floats
        self._wagner_gain, self._wagner_b = list(WAGNER_A), list(WAGNER_B)
        self._wagner_direct = 1.0 - sum(WAGNER_A)  # phi(0): the part of the lift that follows at once
        # pivot position in semichords aft of mid-chord (Theodorsen's a)
        self._a = (geometry.pivot_fraction - 0.5) / 0.5
        self._semichord = 0.5 * geometry.mean_aerodynamic_chord
        self._speed_constants()
        self._added_mass = math.pi * self.rho / 4.0 * geometry.chord_squared_integral
        self._area, self._mean_chord = geometry.area, geometry.mean_aerodynamic_chord
        self.arm = self.x_position - self.x_r  # x_w - x_r [m]: the wing's lever arm about the rotation centre

    # --- the inflow speed ---------------------------------------------------
    def set_speed(self, speed):
        """The inflow speed U [m/s] from now on: the ship's speed through the water.

        Everything that depends on U follows: the inflow angle atan2(v_rel, U), the dynamic pressure, the
        Wagner states' rates b_i U / (c/2) (their decay over the next step), the three-quarter-chord lever
        (1/2 - a) (c/2) / U, the dynamic-stall recursion's reduced time step U dt / (c/2), the added-mass lift
        and the linear gain.  The constants are recomputed only when U changes (a call with the current U is
        one comparison).  The Reynolds number of the section data and the nominal speed stay (the class's
        docstring)."""
        if speed != self.speed:
            _check_speed(speed)
            self.speed = float(speed)
            self._speed_constants()

    def _speed_constants(self):
        U, semichord = self.speed, self._semichord
        self._wagner_rates = [b * U / semichord for b in self._wagner_b]
        self._decay_dt, self._decay = None, None  # the Wagner decays over a step, for the rates above
        # Theodorsen's downwash at 3/4 chord adds (1/2 - a) b dalpha/dt / U to the quasi-steady angle
        self._three_quarter_lever = (0.5 - self._a) * semichord / U

    # --- kinematics -------------------------------------------------------
    @property
    def z_mean(self):
        return -self.depth

    def vertical_displacement(self, k: WingKinematics):
        return k.heave - self.arm * k.pitch

    def vertical_velocity(self, k: WingKinematics):
        return k.heave_velocity - self.arm * k.pitch_velocity

    def vertical_acceleration(self, k: WingKinematics):
        return k.heave_acceleration - self.arm * k.pitch_acceleration

    def relative_vertical_velocity(self, k: WingKinematics):
        """v_inc - dz_w/dt, with v_inc left out under the paper's ``inflow='hull_motion'``."""
        v_inc = k.incident_vertical_velocity if self._relative_inflow else 0.0
        return v_inc - self.vertical_velocity(k)

    def inflow_angle(self, k: WingKinematics):
        return math.atan2(self.relative_vertical_velocity(k), self.speed)

    def quasi_steady_angle_of_attack(self, k: WingKinematics):
        return k.theta - k.pitch + self.inflow_angle(k)

    # --- unsteady lift states ---------------------------------------------
    def _three_quarter_chord_angle(self, k, alpha=None):
        if alpha is None:
            alpha = self.quasi_steady_angle_of_attack(k)
        return alpha + self._three_quarter_lever * (k.theta_rate - k.pitch_velocity)

    def effective_angle(self, k: WingKinematics, alpha=None):
        """Circulatory (lagged) angle of attack: quasi-steady, or Wagner-filtered 3/4-chord angle.

        alpha: the quasi-steady angle when the caller has it already."""
        if not self.unsteady:
            return self.quasi_steady_angle_of_attack(k) if alpha is None else alpha
        return self._wagner_direct * self._three_quarter_chord_angle(k, alpha) + sum(self.wagner_state)

    def advance_unsteady(self, k: WingKinematics, dt):
        """Advance the Wagner states over dt with the 3/4-chord angle held at its value for k (exact for a
        held input: each state relaxes as exp(-b_i U dt / (c/2)))."""
        if self.unsteady:
            if dt != self._decay_dt:
                self._decay_dt, self._decay = dt, [math.exp(-r * dt) for r in self._wagner_rates]
            a34 = self._three_quarter_chord_angle(k)
            self.wagner_state = [d * x + (1.0 - d) * g * a34
                                 for d, x, g in zip(self._decay, self.wagner_state, self._wagner_gain)]
        if self.dynamic_stall is not None:  # its lags run on the circulatory angle the states give
            alpha_e = (self._wagner_direct * a34 + sum(self.wagner_state) if self.unsteady
                       else self.quasi_steady_angle_of_attack(k))
            self.dynamic_stall.advance(alpha_e * self.lift_curve.span_factor, self.speed * dt / self._semichord)

    # --- forces -------------------------------------------------------------
    def forces(self, k: WingKinematics):
        """Forces on the hull and the wing's own quantities, as a dict of floats (SI)."""
        U = self.speed
        arm = self.arm
        zdot = k.heave_velocity - arm * k.pitch_velocity
        vrel = (k.incident_vertical_velocity if self._relative_inflow else 0.0) - zdot
        phi = math.atan2(vrel, U)
        alpha = k.theta - k.pitch + phi
        alpha_lift = self.effective_angle(k, alpha) if self.unsteady else alpha
        geometry, curve = self.geometry, self.lift_curve
        q = 0.5 * self.rho * ((U * U + vrel * vrel) if self._inflow_pressure else U * U) * self._area
        if self.dynamic_stall is None:
            cl, cd = curve.coefficients(alpha_lift)
        else:  # section loads with the dynamic-stall states, C_m about the quarter chord
            cl, cd, cm, stalled = self.dynamic_stall.coefficients(alpha_lift * curve.span_factor)
            cl, cd = curve.finite_wing(cl, cd)
        lift, drag = q * float(cl), q * float(cd)  # cl, cd are floats on the per-step path
        noncirculatory_moment = 0.0
        if self.unsteady:
            # Theodorsen's non-circulatory (added-mass) lift and moment about the pivot, with the
            # span integral of pi rho b^2; h down + in Theodorsen is -z_w here, alpha' the geometric pitch rate
            b, a = self._semichord, self._a
            zdd = self.vertical_acceleration(k)
            ad = k.theta_rate - k.pitch_velocity
            add = k.theta_acceleration - k.pitch_acceleration
            lift += self._added_mass * (-zdd + U * ad - b * a * add)
            noncirculatory_moment = self._added_mass * (-b * a * zdd - U * b * (0.5 - a) * ad
                                                         - b * b * (0.125 + a * a) * add)
        s, c = math.sin(phi), math.cos(phi)
        if self._lift_normal_to_chord:  # lift tilted forward by the chord's nose-down angle xi5 - theta
            psi = k.pitch - k.theta
            thrust = lift * math.sin(psi) - drag * c
            fz = lift * math.cos(psi) + drag * s
        else:
            thrust = lift * s - drag * c
            fz = lift * c + drag * s
        displacement = k.heave - arm * k.pitch
        m5 = -arm * fz + ((self.z_mean + displacement - self.z_r) * thrust if self.include_thrust_moment else 0.0)
        # hydrodynamic moment about the pivot, nose up +: normal force at the centre of pressure
        normal = (lift if self._lift_normal_to_chord else lift * math.cos(alpha)) + drag * math.sin(alpha)
        if self.dynamic_stall is None:
            x_cp = 0.25 if abs(alpha) <= curve.stall_angle else 0.25 + 0.25 * min(1.0, abs(math.sin(alpha)))
            pivot_torque = normal * (geometry.pivot_fraction - x_cp) * self._mean_chord + noncirculatory_moment
            stalled = curve.stalled(alpha_lift)
        else:
            pivot_torque = ((normal * (geometry.pivot_fraction - 0.25) + q * curve.chi * cm) * self._mean_chord
                            + noncirculatory_moment)
        # the actuator holds the wing against the hydrodynamic moment (wing inertia neglected)
        actuator_power = -pivot_torque * k.theta_rate
        return {
            "heave_force": fz, "pitch_moment": m5, "thrust": thrust, "lift": lift, "drag": drag,
            "angle_of_attack": alpha, "effective_angle_of_attack": alpha_lift, "inflow_angle": phi,
            "pivot_torque": pivot_torque, "actuator_power": actuator_power,
            "wing_vertical_velocity": zdot, "wing_vertical_displacement": displacement,
            "stalled": 1.0 if stalled else 0.0,
        }

    # --- linearisation (the frequency-domain reference) ---------------------
    def linear_gain(self):
        """G = 1/2 rho U^2 S_w dC_L/dalpha [N/rad], at the current speed U (:meth:`set_speed`)."""
        return 0.5 * self.rho * self.speed**2 * self.geometry.area * self.lift_curve.slope


def glauert_span_efficiency(span, chord, n_modes=40):
    """Span efficiency e = 1 / (1 + delta) of a symmetric planform by Glauert's lifting-line solution.

    chord: c(eta) [m] with eta = 2|y|/b in [0, 1].  Sections of slope 2 pi, no twist: the circulation
    Gamma = 2 b U sum A_n sin(n t) (odd n, y = b/2 cos t) solves
    sum A_n sin(n t) (mu n + sin t) = mu alpha sin t, mu = 2 pi c / (4 b), at n_modes points in (0, pi/2];
    delta = sum_{n > 1} n (A_n / A_1)^2 (Glauert 1926; Anderson, Fundamentals of Aerodynamics, sec. 5.3.2).
    An elliptic planform gives e = 1.
    """
    t = np.arange(1, n_modes + 1) * (0.5 * math.pi / n_modes)
    n = 2 * np.arange(n_modes) + 1
    mu = 2 * math.pi * np.array([chord(float(e)) for e in np.cos(t)]) / (4.0 * span)
    matrix = np.sin(np.outer(t, n)) * (mu[:, None] * n[None, :] + np.sin(t)[:, None])
    a = np.linalg.solve(matrix, mu * np.sin(t))
    delta = float(np.sum(n[1:] * (a[1:] / a[0]) ** 2))
    return 1.0 / (1.0 + delta)


def fit_wagner_coefficients(n_terms=4, k_min=0.005, k_max=3.0):
    """Least-squares fit of Theodorsen's function by 1 - sum A_i ik/(ik + b_i) (needs scipy).

    Used to derive :data:`WAGNER_A` and :data:`WAGNER_B`; not called at run time.
    """
    from scipy.optimize import least_squares
    from scipy.special import hankel2

    k = np.geomspace(k_min, k_max, 400)
    exact = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))

    def model(p):
        a, b = p[:n_terms], p[n_terms:]
        return 1 - sum(a[i] * 1j * k / (1j * k + b[i]) for i in range(n_terms))

    p0 = np.concatenate([np.full(n_terms, 0.5 / n_terms), np.geomspace(0.02, 1.0, n_terms)])
    res = least_squares(lambda p: np.concatenate([(model(p) - exact).real, (model(p) - exact).imag]), p0,
                        bounds=(0, np.inf))
    err = float(np.max(np.abs(model(res.x) - exact) / np.abs(exact)))
    return tuple(res.x[:n_terms]), tuple(res.x[n_terms:]), err
