"""The ship's propeller: Wageningen B-series open water, behind the hull, in waves and near the surface.

Open water (Oosterveld & van Oossanen 1975, "Further computer-analyzed data of the Wageningen B-screw
series", ISP 22(251); the tables as in Bernitsas, Ray & Kinley 1981, UMich NAME report 237):

    K_T = sum_39 C (J)^s (P/D)^t (A_E/A_0)^u Z^v,   K_Q = sum_47 (same form),   Rn = 2e6,
    J = V_A / (n D),  T = rho n^2 D^4 K_T,  Q = rho n^2 D^5 K_Q,  eta_0 = J K_T / (2 pi K_Q),

plus the Reynolds-number correction Delta K_T(J, P/D, A_E/A_0, Z, log10 Rn - 0.301) (9 terms) and
Delta K_Q (13 terms) above Rn = 2e6, Rn = c_0.75R sqrt(V_A^2 + (0.75 pi n D)^2) / nu with the B-series
chord c_0.75R = 2.073 (A_E/A_0) D / Z.  The tables are in models/data/published/ (their README.md says
where each came from).  The polynomials hold for 2 <= Z <= 7, 0.30 <= A_E/A_0 <= 1.05,
0.5 <= P/D <= 1.4: a propeller outside is refused.

Behind the hull (Holtrop-Mennen's or given w, t, eta_R; calm_water_resistance.propulsion_factors):
V_A = (1 - w) U - u_wave, the thrust T as in open water at that J, the torque the shaft feels Q / eta_R.
u_wave is the incident wave's axial (forward) orbital velocity at the propeller, from the run's one
realisation of the sea (waves.WaveComponents.velocity_coefficients): water moving aft raises the inflow.

Near the surface: the shaft's immersion h (depth of the shaft axis under the local wave surface: its
depth at rest, minus its own vertical motion xi3 - (x_p - x_r) xi5, plus the incident elevation above it)
sets the submerged fraction of the disc, beta = 1 - (acos(h/R) - (h/R) sqrt(1 - (h/R)^2)) / pi for
|h| < R (1 below, 0 clear of the water).  Thrust and torque are scaled by beta: the loss of effective
disc area of a propeller that breaks the surface without ventilating (Minsaas, Thon & Faltinsen 1983,
"Estimation of required thruster capacity for operation of offshore vessels under severe weather
conditions", BOSS'83; Faltinsen 1990, Sea Loads, ch. on thrust loss).  The further loss of a ventilating
propeller (their empirical factors against h/R and K_T) is not modelled: the figure here is the upper
bound of the thrust left (docs/propulsion.md).

numpy only: the propeller FMU embeds it.
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .constants import KINEMATIC_VISCOSITY_SEA_WATER, RHO_SEA_WATER, vertical_displacement

PUBLISHED = Path(__file__).resolve().parent / "data" / "published"
OPEN_WATER_TABLE = "wageningen_b_series_kt_kq.csv"
REYNOLDS_TABLE = "wageningen_b_series_reynolds_correction.csv"

#: the B-series polynomials' range (Oosterveld & van Oossanen 1975)
BLADES_RANGE = (2, 7)
AREA_RATIO_RANGE = (0.30, 1.05)
PITCH_RATIO_RANGE = (0.5, 1.4)
#: the Reynolds number the polynomials are faired to
REFERENCE_REYNOLDS = 2.0e6
#: B-series chord at 0.75 R: c = 2.073 (A_E/A_0) D / Z (Bernitsas et al. 1981)
CHORD_075_FACTOR = 2.073


def _rows(name):
    with open(PUBLISHED / name, newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))


@functools.lru_cache(maxsize=1)
def open_water_terms():
    """{'K_T': (C, s, t, u, v), 'K_Q': ...} arrays of the B-series polynomials at Rn = 2e6."""
    out = {}
    for q in ("K_T", "K_Q"):
        rows = [r for r in _rows(OPEN_WATER_TABLE) if r["quantity"] == q]
        out[q] = tuple(np.array([float(r[k]) for r in rows]) for k in ("coefficient", "s_J", "t_PD", "u_AEA0", "v_Z"))
    return out


@functools.lru_cache(maxsize=1)
def reynolds_terms():
    """{'K_T': (C, r, s, t, u, v), 'K_Q': ...}: the corrections' terms, r the power of log10 Rn - 0.301."""
    out = {}
    for q in ("K_T", "K_Q"):
        rows = [r for r in _rows(REYNOLDS_TABLE) if r["quantity"] == q]
        out[q] = tuple(np.array([float(r[k]) for r in rows])
                       for k in ("coefficient", "r_logRn", "s_J", "t_PD", "u_AEA0", "v_Z"))
    return out


def _check_range(name, value, lo, hi, what):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{name} = {value!r}: expected {lo:g} <= {what} <= {hi:g} (the Wageningen B-series "
                         "polynomials' range)")


@dataclass(frozen=True)
class BSeriesPropeller:
    """A Wageningen B-series propeller: Z blades, expanded area ratio A_E/A_0, pitch ratio P/D, diameter D [m]."""

    blades: int = 4
    area_ratio: float = 0.55
    pitch_ratio: float = 1.0
    diameter: float = 1.8

    def __post_init__(self):
        z = self.blades
        if isinstance(z, bool) or not isinstance(z, (int, np.integer)) or not BLADES_RANGE[0] <= z <= BLADES_RANGE[1]:
            raise ValueError(f"blades = {z!r}: expected an integer number of blades Z, "
                             f"{BLADES_RANGE[0]} <= Z <= {BLADES_RANGE[1]} (the Wageningen B-series polynomials' range)")
        _check_range("area_ratio", self.area_ratio, *AREA_RATIO_RANGE, "A_E/A_0")
        _check_range("pitch_ratio", self.pitch_ratio, *PITCH_RATIO_RANGE, "P/D")
        if not (isinstance(self.diameter, (int, float)) and math.isfinite(self.diameter) and self.diameter > 0):
            raise ValueError(f"diameter = {self.diameter!r}: expected a propeller diameter D > 0 m")

    @property
    def radius(self):
        return 0.5 * self.diameter

    @property
    def chord_075(self):
        """Blade chord at 0.75 R [m]."""
        return CHORD_075_FACTOR * self.area_ratio * self.diameter / self.blades

    def _coefficients_in_j(self, terms, with_log=False):
        """The polynomial's coefficients in powers of J (and of log10 Rn - 0.301): the geometry summed once."""
        if with_log:
            c, r, s, t, u, v = terms
        else:
            (c, s, t, u, v), r = terms, np.zeros_like(terms[0])
        geometry = c * self.pitch_ratio**t * self.area_ratio**u * float(self.blades) ** v
        out = np.zeros((int(r.max()) + 1, int(s.max()) + 1))
        np.add.at(out, (r.astype(int), s.astype(int)), geometry)
        return out

    def _polynomials(self):
        cached = self.__dict__.get("_cached_polynomials")
        if cached is None:
            ow, rc = open_water_terms(), reynolds_terms()
            cached = {q: (self._coefficients_in_j(ow[q])[0], self._coefficients_in_j(rc[q], True)) for q in ("K_T", "K_Q")}
            cached["lists"] = {q: (cached[q][0].tolist(), cached[q][1].tolist()) for q in ("K_T", "K_Q")}
            object.__setattr__(self, "_cached_polynomials", cached)
        return cached

    def _evaluate(self, quantity, j, reynolds):
        polynomials = self._polynomials()
        if np.ndim(j) == 0:
            base, delta = polynomials["lists"][quantity]
            j = float(j)
            coefficients = base
            if reynolds is not None and reynolds > REFERENCE_REYNOLDS:
                # the correction's coefficients in J at this Rn, added to the base polynomial's (one Horner pass)
                x = math.log10(reynolds) - 0.301
                coefficients = list(base) + [0.0] * max(0, len(delta[0]) - len(base))
                for row_power, row in enumerate(delta):
                    xr = x**row_power
                    for k, a in enumerate(row):
                        coefficients[k] += a * xr
            value = 0.0
            for a in coefficients[::-1]:
                value = value * j + a
            return value
        base, delta = polynomials[quantity]
        j = np.asarray(j, dtype=float)
        value = np.polynomial.polynomial.polyval(j, base)
        if reynolds is not None and reynolds > REFERENCE_REYNOLDS:
            x = math.log10(reynolds) - 0.301
            value = value + sum(np.polynomial.polynomial.polyval(j, row) * x**k for k, row in enumerate(delta))
        return value

    def thrust_coefficient(self, j, reynolds=None):
        """K_T at advance ratio J (Rn = 2e6, or corrected to ``reynolds`` when above it)."""
        return self._evaluate("K_T", j, reynolds)

    def torque_coefficient(self, j, reynolds=None):
        """K_Q at advance ratio J (as :meth:`thrust_coefficient`)."""
        return self._evaluate("K_Q", j, reynolds)

    def open_water_efficiency(self, j, reynolds=None):
        """eta_0 = J K_T / (2 pi K_Q)."""
        return np.asarray(j) * self.thrust_coefficient(j, reynolds) / (2 * math.pi * self.torque_coefficient(j, reynolds))

    def reynolds_number(self, advance_speed, revolutions, kinematic_viscosity=KINEMATIC_VISCOSITY_SEA_WATER):
        """Rn at 0.75 R: c_0.75R sqrt(V_A^2 + (0.75 pi n D)^2) / nu (n in rev/s)."""
        return self.chord_075 * math.hypot(advance_speed, 0.75 * math.pi * revolutions * self.diameter) \
            / kinematic_viscosity

    def zero_thrust_advance_ratio(self, reynolds=None):
        """The J where K_T = 0 (bisection on the polynomial between 0 and 2 P/D)."""
        lo, hi = 0.0, 2.0 * self.pitch_ratio
        if self.thrust_coefficient(hi, reynolds) > 0:
            return hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.thrust_coefficient(mid, reynolds) > 0:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


def section_drag_scale_effect(propeller: BSeriesPropeller, reynolds_model, reynolds_ship, thickness_to_chord=0.04):
    """(Delta K_T, Delta K_Q) between two Reynolds numbers by the ITTC 1978 performance prediction method's
    blade-section drag argument (ITTC 7.5-02-03-01.4): Delta K_T = 0.3 Delta C_D (P/D) c Z / D,
    Delta K_Q = -0.25 Delta C_D c Z / D, Delta C_D on the method's smooth-section drag line
    C_D = 2 (1 + 2 t/c)(0.044 Rn^-1/6 - 5 Rn^-2/3) (no roughness allowance: the B-series correction is for
    smooth blades).  An independent estimate of the size of the B-series Reynolds correction, for its check."""
    def cd(rn):
        return 2 * (1 + 2 * thickness_to_chord) * (0.044 / rn ** (1 / 6) - 5 / rn ** (2 / 3))
    dcd = cd(reynolds_model) - cd(reynolds_ship)
    p = propeller
    czd = p.chord_075 * p.blades / p.diameter
    return 0.3 * dcd * p.pitch_ratio * czd, -0.25 * dcd * czd


def submerged_disc_fraction(immersion, radius):
    """beta: the fraction of the disc under the surface, the shaft axis ``immersion`` [m] below it."""
    x = float(immersion) / float(radius)
    if x >= 1.0:
        return 1.0
    if x <= -1.0:
        return 0.0
    return 1.0 - (math.acos(x) - x * math.sqrt(1.0 - x * x)) / math.pi


@dataclass(frozen=True)
class PropellerLoad:
    """The propeller's state at one instant (SI; revolutions in rev/s)."""

    thrust: float  # N, along +x
    torque: float  # N m, the torque the shaft delivers (behind the hull: open-water torque / eta_R)
    advance_ratio: float
    advance_speed: float  # m/s
    immersion: float  # m, shaft axis under the local surface
    disc_fraction: float  # beta, submerged fraction of the disc
    reynolds_number: float

    @property
    def emerged(self):
        """True when the blade tips break the surface (immersion below one radius)."""
        return self.disc_fraction < 1.0


@dataclass(frozen=True)
class ShipPropeller:
    """A B-series propeller behind the hull: wake fraction w, relative rotative efficiency eta_R, the shaft
    axis at (x, z) [m] in ship axes (z < 0 below the calm waterline), and the water's density and viscosity.
    The thrust deduction t belongs to the hull's balance (surge.py), not here."""

    propeller: BSeriesPropeller
    wake_fraction: float
    relative_rotative_efficiency: float = 1.0
    x: float = -24.0
    z: float = -1.6
    rho: float = RHO_SEA_WATER
    kinematic_viscosity: float = KINEMATIC_VISCOSITY_SEA_WATER
    reynolds_correction: bool = True

    def __post_init__(self):
        if not isinstance(self.propeller, BSeriesPropeller):
            raise ValueError(f"propeller = {self.propeller!r}: expected a BSeriesPropeller")
        if not (isinstance(self.wake_fraction, (int, float)) and 0.0 <= self.wake_fraction < 1.0):
            raise ValueError(f"wake_fraction = {self.wake_fraction!r}: expected 0 <= w < 1")
        if not (isinstance(self.relative_rotative_efficiency, (int, float))
                and 0.8 <= self.relative_rotative_efficiency <= 1.2):
            raise ValueError(f"relative_rotative_efficiency = {self.relative_rotative_efficiency!r}: expected "
                             "0.8 <= eta_R <= 1.2 (Holtrop-Mennen's regression gives 0.95-1.05)")
        if not (isinstance(self.z, (int, float)) and self.z < 0):
            raise ValueError(f"z = {self.z!r}: expected the shaft axis below the calm waterline, z < 0 m")
        for key in ("rho", "kinematic_viscosity"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{key} = {v!r}: expected a finite number > 0")

    def advance_speed(self, ship_speed, axial_wave_velocity=0.0):
        """V_A = (1 - w) U - u_wave [m/s]."""
        return (1.0 - self.wake_fraction) * ship_speed - axial_wave_velocity

    def immersion(self, heave=0.0, pitch=0.0, wave_elevation=0.0, x_rotation_centre=0.0):
        """Shaft axis depth under the local surface [m]: at rest -z, less the hull's rise at the propeller
        xi3 - (x_p - x_r) xi5, plus the incident elevation above it."""
        return -self.z - vertical_displacement(heave, pitch, self.x, x_rotation_centre) + wave_elevation

    def load(self, shaft_speed, ship_speed, axial_wave_velocity=0.0, immersion=None):
        """Thrust and torque at shaft speed [rad/s] and ship speed [m/s].

        The polynomials cover the first quadrant: an inflow reversed by the sea (V_A < 0) is taken at
        J = 0 (bollard), and a shaft at rest or turning astern gives no load (the propulsion runs ahead)."""
        p = self.propeller
        h = -self.z if immersion is None else float(immersion)
        beta = submerged_disc_fraction(h, p.radius)
        va = self.advance_speed(ship_speed, axial_wave_velocity)
        n = shaft_speed / (2.0 * math.pi)
        if n <= 0.0:
            return PropellerLoad(0.0, 0.0, 0.0, va, h, beta, 0.0)
        j = max(va, 0.0) / (n * p.diameter)
        rn = p.reynolds_number(max(va, 0.0), n, self.kinematic_viscosity)
        re = rn if self.reynolds_correction else None
        kt = p.thrust_coefficient(j, re)
        kq = p.torque_coefficient(j, re)
        scale = self.rho * n * n * beta
        return PropellerLoad(scale * p.diameter**4 * kt,
                             scale * p.diameter**5 * kq / self.relative_rotative_efficiency,
                             j, va, h, beta, rn)


class AxialWaveVelocity:
    """The incident wave's forward orbital velocity at the propeller [m/s], and the elevation above it, from
    the run's realisation (waves.WaveComponents), phasors computed once for per-step use."""

    def __init__(self, components, x, z, speed):
        from .waves import WaveSumsOnSteps

        u, _, _ = components.velocity_coefficients(x, 0.0, z)
        self._sums = WaveSumsOnSteps(components.encounter_frequency(speed),
                                     np.stack([u, components.complex_amplitudes(x)], axis=1), components.ramp)

    def at(self, t, step=0.0):
        """(axial velocity [m/s], elevation [m]) at time t [s] (``step``: the macro step, for the grid path)."""
        found = self._sums.on_grid(t, step)
        if found is None:
            u, eta = self._sums.at(t)
        else:
            block, m = found
            u, eta = block[m]
        return float(u), float(eta)

    def snapshot(self):
        return self._sums.snapshot()

    def restore(self, snap):
        self._sums.restore(snap)


#: Fossen's MSS publishes these for the REMUS 100's propeller (cybergalactic/MSS, CRAFT/AUV/models/remus100.m,
#: computed with his wageningen.m): (Z, A_E/A_0, P/D, J, K_T, K_Q), to the 4 decimals printed
MSS_PUBLISHED_VALUES = ((3, 0.718, 1.0, 0.0, 0.4566, 0.0700), (3, 0.718, 1.0, 0.6632, 0.1798, 0.0312))


def _main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m flapfoil.models.propeller",
                                 description="The B-series checks of docs/propulsion.md (Markdown)")
    ap.parse_args(argv)
    print("| propeller | J | K_T published | K_T here | K_Q published | K_Q here |\n|---|---|---|---|---|---|")
    for z, a, pd, j, kt, kq in MSS_PUBLISHED_VALUES:
        p = BSeriesPropeller(z, a, pd, 1.0)
        print(f"| B{z}-{100 * a:.1f}, P/D {pd:g} | {j:g} | {kt:.4f} | {p.thrust_coefficient(j):.6f} | {kq:.4f} | "
              f"{p.torque_coefficient(j):.6f} |")
    print()
    print("| propeller | J | K_T (Rn 2e6) | Delta K_T to Rn 5e7 | 10 K_Q (Rn 2e6) | Delta K_Q / K_Q | "
          "Delta K_Q / section-drag estimate |\n|---|---|---|---|---|---|---|")
    for z, a, pd in ((4, 0.70, 1.0), (4, 0.40, 1.4), (3, 0.50, 0.8)):
        p = BSeriesPropeller(z, a, pd, 2.0)
        _, dkq_ittc = section_drag_scale_effect(p, 2e6, 5e7)
        for j in np.linspace(0.2, 0.8 * p.zero_thrust_advance_ratio(), 3):
            kt, kq = p.thrust_coefficient(j), p.torque_coefficient(j)
            dkt, dkq = p.thrust_coefficient(j, 5e7) - kt, p.torque_coefficient(j, 5e7) - kq
            print(f"| B{z}-{100 * a:.0f}, P/D {pd:g} | {j:.3f} | {kt:.4f} | {dkt:+.5f} | {10 * kq:.4f} | "
                  f"{100 * dkq / kq:+.2f} % | {dkq / dkq_ittc:.2f} |")


if __name__ == "__main__":
    _main()
