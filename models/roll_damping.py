"""Roll damping beyond potential flow: Ikeda's component method, or a damping a user gives.

Potential flow (the BEM's B44, wave radiation) is a small part of a ship's
roll damping; the rest is viscous.  Ikeda's method (Ikeda, Himeno & Tanaka
1978; summarised by Himeno 1981, "Prediction of ship roll damping - state of
the art", and ITTC recommended procedure 7.5-02-07-04.5) adds components,
each an equivalent linear damping B44 [N m s/rad] at a roll amplitude phi_a
and frequency w:

* friction (Kato 1958, Ikeda's speed correction)
    B_F = 4/(3 pi) rho S_f r_f^3 phi_a w C_f (1 + 4.1 U / (w L)),
    C_f = 1.328 (3.22 r_f^2 phi_a^2 w / nu)^(-1/2),
    r_f = [(0.887 + 0.145 C_B) S_f / L - 2 OG] / pi;
* eddy making (separation at the bilges), section by section with Lewis forms,
    B_E0' = 4/(3 pi) rho d^4 w phi_a C_R, integrated along the length, then the
    speed reduction B_E = B_E0 (0.04 K)^2 / (1 + (0.04 K)^2), K = w L / U;
* lift (the hull as a low-aspect-ratio wing in the drift the roll gives it)
    B_L = rho/2 S_L U k_N l_0 l_R [1 - 1.4 OG / l_R + 0.7 OG^2 / (l_0 l_R)],
    S_L = L d, k_N = 2 pi d / L + kappa (4.1 B / L - 0.045), l_0 = 0.3 d, l_R = 0.5 d;
* wave: the BEM's B44(w_e), not Ikeda's empirical one (the database has it);
* bilge keels: not implemented (the paper's ship has none described; give an
  equivalent linear damping for a hull that has them).

OG is the depth of the roll axis below the calm waterline (positive down, as in
Ikeda's papers).  Friction and lift are linear in the roll velocity (independent
of phi_a), eddy making is quadratic (B_E ~ w phi_a): :meth:`IkedaRollDamping.
linear_and_quadratic` splits them so a time-domain model can use
B1 phi' + B2 phi'|phi'|, the equivalent linear damping of which at amplitude
phi_a is B1 + 8/(3 pi) w phi_a B2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .constants import KINEMATIC_VISCOSITY_SEA_WATER, RHO_SEA_WATER
from .hull_geometry import HullForm


@dataclass(frozen=True)
class Section:
    """A hull section for Ikeda's eddy component: station x [m], beam B, draught d, area coefficient sigma."""

    x: float
    beam: float
    draught: float
    area_coefficient: float

    @property
    def half_beam_to_draught(self):
        """H0 = B / (2 d)."""
        return self.beam / (2.0 * self.draught)

    @property
    def bilge_radius(self):
        """R [m] of a rectangle with rounded bilges of this area: B d (1 - sigma) = 2 (1 - pi/4) R^2, at most min(d, B/2)."""
        r = math.sqrt(max(0.0, 2.0 * self.beam * self.draught * (1.0 - self.area_coefficient) / (4.0 - math.pi)))
        return min(r, self.draught, 0.5 * self.beam)


def sections_of_form(form: HullForm, n_sections=40, n_depth=201, min_beam_fraction=0.02):
    """Sections at the centres of n equal strips along the length; sections narrower than
    ``min_beam_fraction`` B (the very ends) are left out.  Returns (sections, strip width [m])."""
    dx = form.length / n_sections
    xs = -0.5 * form.length + dx * (np.arange(n_sections) + 0.5)
    z = -np.linspace(0.0, form.draught, n_depth)
    out = []
    for x in xs:
        y = np.clip(form.offsets(np.full_like(z, x), z), 0.0, None)
        beam = 2.0 * float(y[0])
        if beam < min_beam_fraction * form.beam:
            continue
        area = float(np.trapezoid(2.0 * y, -z))
        out.append(Section(float(x), beam, form.draught, area / (beam * form.draught)))
    return out, dx


def wetted_surface_of_form(form: HullForm, n_length=801, n_depth=401):
    """S [m^2] of the form's wetted hull by quadrature of its girth (sides and flat bottom)."""
    x = np.linspace(-0.5, 0.5, n_length) * form.length
    z = -np.linspace(0.0, 1.0, n_depth) * form.draught
    y = np.clip(form.offsets(x[None, :], z[:, None]), 0.0, None)
    dy_dx = np.gradient(y, x, axis=1)
    dy_dz = np.gradient(y, z, axis=0)
    side = 2.0 * np.trapezoid(np.trapezoid(np.sqrt(1.0 + dy_dx**2 + dy_dz**2), -z, axis=0), x)
    bottom = np.trapezoid(2.0 * y[-1], x)
    return float(side + bottom)


def lewis_coefficients(h0, sigma):
    """Lewis-form (a1, a3) of a section with B/(2d) = h0 and area coefficient sigma, and the sigma used: sigma is
    limited to the range where the Lewis form exists (9 - 2 c1 >= 0); the caller reports when it was."""

    def c1_of(s):
        return 3.0 + 4.0 * s / math.pi + (1.0 - 4.0 * s / math.pi) * ((h0 - 1.0) / (h0 + 1.0)) ** 2

    s = sigma
    if 9.0 - 2.0 * c1_of(s) < 0.0:
        # c1 is linear in sigma: the largest sigma with c1 = 4.5
        r2 = ((h0 - 1.0) / (h0 + 1.0)) ** 2
        s = (4.5 - 3.0 - r2) / (4.0 / math.pi * (1.0 - r2)) * (1.0 - 1e-9)
    c1 = c1_of(s)
    a3 = (-c1 + 3.0 + math.sqrt(max(0.0, 9.0 - 2.0 * c1))) / c1
    a1 = (1.0 + a3) * (h0 - 1.0) / (h0 + 1.0)
    return a1, a3, s


def eddy_coefficient(section: Section, og):
    """Ikeda's sectional eddy-making pressure coefficient C_R (B_E0' = 4/(3 pi) rho d^4 w phi_a C_R).

    Returns (C_R, sigma used).  og: depth of the roll axis below the waterline [m].
    """
    d, h0 = section.draught, section.half_beam_to_draught
    a1, a3, sigma = lewis_coefficients(h0, section.area_coefficient)
    M = section.beam / (2.0 * (1.0 + a1 + a3))

    def radius(psi):
        return M * math.hypot((1 + a1) * math.sin(psi) - a3 * math.sin(3 * psi),
                              (1 - a1) * math.cos(psi) + a3 * math.cos(3 * psi))

    psi, r_max = 0.0, radius(0.0)
    if a3 != 0.0:
        arg = a1 * (1 + a3) / (4 * a3)
        if abs(arg) <= 1.0:
            psi2 = 0.5 * math.acos(arg)
            if radius(psi2) > r_max:
                psi, r_max = psi2, radius(psi2)
    A = (-2 * a3 * math.cos(5 * psi) + a1 * (1 - a3) * math.cos(3 * psi)
         + ((6 - 3 * a1) * a3**2 + (a1**2 - 3 * a1) * a3 + a1**2) * math.cos(psi))
    B = (-2 * a3 * math.sin(5 * psi) + a1 * (1 - a3) * math.sin(3 * psi)
         + ((6 + 3 * a1) * a3**2 + (a1**2 + 3 * a1) * a3 + a1**2) * math.sin(psi))
    H = 1 + a1**2 + 9 * a3**2 + 2 * a1 * (1 - 3 * a3) * math.cos(2 * psi) - 6 * a3 * math.cos(4 * psi)
    g = og / d
    h0p = h0 / (1 - g)
    sigp = (sigma - g) / (1 - g)
    f1 = 0.5 * (1 + math.tanh(20 * (sigma - 0.7)))
    f2 = 0.5 * (1 - math.cos(math.pi * sigma)) - 1.5 * (1 - math.exp(5 * (1 - sigma))) * math.sin(math.pi * sigma) ** 2
    f3 = 1 + 4 * math.exp(-1.65e5 * (1 - sigma) ** 2)
    gamma = (math.sqrt(math.pi) * f3 * (r_max + 2 * M / H * math.hypot(A, B))
             / (2 * d * (1 - g) * math.sqrt(h0p * sigp)))
    cp = 0.5 * (0.87 * math.exp(-gamma) - 4 * math.exp(-0.187 * gamma) + 3)
    rd = section.bilge_radius / d
    cr = (r_max / d) ** 2 * ((1 - f1 * rd) * (1 - g - f1 * rd) + f2 * (h0 - f1 * rd) ** 2) * cp
    # the fit goes slightly negative for nearly circular sections, which shed no eddies: none there
    return max(cr, 0.0), sigma


@dataclass(frozen=True)
class IkedaRollDamping:
    """Ikeda's viscous roll damping components of one hull (module docstring).

    sections and strip width from :func:`sections_of_form`; og: roll-axis depth below the waterline [m]
    (positive down); midship_coefficient picks kappa of the lift component.
    """

    length: float
    beam: float
    draught: float
    block_coefficient: float
    wetted_surface: float
    og: float
    sections: tuple = field(repr=False)
    strip_width: float = 0.0
    midship_coefficient: float = 0.98
    rho: float = RHO_SEA_WATER
    nu: float = KINEMATIC_VISCOSITY_SEA_WATER

    @classmethod
    def from_form(cls, form: HullForm, block_coefficient, og, n_sections=40, rho=RHO_SEA_WATER,
                  nu=KINEMATIC_VISCOSITY_SEA_WATER):
        sections, dx = sections_of_form(form, n_sections)
        mid = min(sections, key=lambda s: abs(s.x))
        return cls(form.length, form.beam, form.draught, float(block_coefficient), wetted_surface_of_form(form),
                   float(og), tuple(sections), dx, mid.area_coefficient, rho, nu)

    # --- components, each an equivalent linear B44 [N m s/rad] ----------------------------------------
    @property
    def friction_radius(self):
        """Kato's mean distance r_f [m] from the roll axis to the hull surface."""
        return ((0.887 + 0.145 * self.block_coefficient) * self.wetted_surface / self.length - 2 * self.og) / math.pi

    def friction(self, omega, roll_amplitude, speed=0.0):
        r = self.friction_radius
        cf = 1.328 * (3.22 * r**2 * roll_amplitude**2 * omega / self.nu) ** -0.5
        b0 = 4 / (3 * math.pi) * self.rho * self.wetted_surface * r**3 * roll_amplitude * omega * cf
        return b0 * (1 + 4.1 * speed / (omega * self.length))

    def eddy_zero_speed(self, omega, roll_amplitude):
        cr = np.array([eddy_coefficient(s, self.og)[0] for s in self.sections])
        per_length = 4 / (3 * math.pi) * self.rho * self.draught**4 * omega * roll_amplitude * cr
        return float(np.sum(per_length) * self.strip_width)

    def eddy(self, omega, roll_amplitude, speed=0.0):
        return self.eddy_zero_speed(omega, roll_amplitude) * self.eddy_speed_factor(omega, speed)

    def eddy_speed_factor(self, omega, speed):
        """(0.04 K)^2 / (1 + (0.04 K)^2), K = w L / U; 1 at zero speed."""
        if speed == 0.0:
            return 1.0
        k = 0.04 * omega * self.length / speed
        return k * k / (1 + k * k)

    @property
    def lift_kappa(self):
        cm = self.midship_coefficient
        return 0.0 if cm <= 0.92 else (0.1 if cm <= 0.97 else 0.3)

    def lift(self, speed):
        d, og = self.draught, self.og
        kn = 2 * math.pi * d / self.length + self.lift_kappa * (4.1 * self.beam / self.length - 0.045)
        l0, lr = 0.3 * d, 0.5 * d
        return 0.5 * self.rho * self.length * d * speed * kn * l0 * lr * (1 - 1.4 * og / lr + 0.7 * og**2 / (l0 * lr))

    def components(self, omega, roll_amplitude, speed=0.0):
        """Friction, eddy and lift equivalent linear dampings [N m s/rad] at (w [rad/s], phi_a [rad], U [m/s])."""
        if not (omega > 0 and roll_amplitude > 0 and speed >= 0):
            raise ValueError(f"omega = {omega!r}, roll_amplitude = {roll_amplitude!r}, speed = {speed!r}: "
                             "expected omega > 0 rad/s, roll_amplitude > 0 rad, speed >= 0 m/s")
        return {"friction": self.friction(omega, roll_amplitude, speed),
                "eddy": self.eddy(omega, roll_amplitude, speed),
                "lift": self.lift(speed)}

    def equivalent_linear(self, omega, roll_amplitude, speed=0.0):
        """Viscous B44 [N m s/rad]: friction + eddy + lift (add the BEM's wave damping for the total)."""
        return sum(self.components(omega, roll_amplitude, speed).values())

    def linear_and_quadratic(self, omega, speed=0.0, roll_amplitude=math.radians(10.0)):
        """(B1 [N m s/rad], B2 [N m s^2/rad^2]) for B1 phi' + B2 phi'|phi'| at frequency w.

        Friction and lift do not depend on phi_a (C_f ~ phi_a^-1); eddy making is B_E = 8/(3 pi) w phi_a B2,
        so the split is exact for any phi_a (the argument only evaluates it).
        """
        c = self.components(omega, roll_amplitude, speed)
        return c["friction"] + c["lift"], c["eddy"] * 3 * math.pi / (8 * omega * roll_amplitude)


@dataclass(frozen=True)
class LinearRollDamping:
    """A user's equivalent linear roll damping: B44 [N m s/rad] directly, or a fraction of critical zeta."""

    b44: float | None = None
    critical_fraction: float | None = None

    def __post_init__(self):
        if (self.b44 is None) == (self.critical_fraction is None):
            raise ValueError("LinearRollDamping: give exactly one of b44 [N m s/rad] or critical_fraction (zeta)")
        v = self.b44 if self.b44 is not None else self.critical_fraction
        name = "b44" if self.b44 is not None else "critical_fraction"
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} = {v!r}: expected a finite number >= 0")

    def value(self, roll_inertia, roll_stiffness):
        """B44 [N m s/rad]; zeta is taken of 2 sqrt((I44 + A44) C44)."""
        if self.b44 is not None:
            return float(self.b44)
        return 2.0 * self.critical_fraction * math.sqrt(roll_inertia * roll_stiffness)


def critical_fraction(b44, roll_inertia, roll_stiffness):
    """zeta = B44 / (2 sqrt((I44 + A44) C44))."""
    return b44 / (2.0 * math.sqrt(roll_inertia * roll_stiffness))


def nondimensional_roll_damping(b44, mass, beam, g=9.81):
    """Ikeda's B44^ = B44 / (rho V B^2) sqrt(B / (2 g)) with rho V = the mass."""
    return b44 / (mass * beam**2) * math.sqrt(beam / (2 * g))
