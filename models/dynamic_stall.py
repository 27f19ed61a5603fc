"""Leishman-Beddoes dynamic stall of the wing section (Leishman & Beddoes 1989, JAHS 34(3)).

The model in water (Mach ~ 0), in semichord time s = U t / b:

* attached flow: the circulatory angle alpha_E is the wing's own Wagner-lagged
  three-quarter-chord angle (:mod:`wing`; quasi-steady when ``unsteady`` is
  off) and the impulsive loads are its Theodorsen added mass: the
  incompressible limit of L-B's indicial functions, so the model reduces to
  the attached Wagner model wherever the flow is attached;
* leading-edge pressure lag: alpha_f follows alpha_E with time constant T_P
  (C_N' = C_N_alpha alpha_f);
* trailing-edge separation (Kirchhoff): C_N = C_N_alpha alpha ((1 + sqrt f)/2)^2
  with f(alpha) obtained by inverting Kirchhoff's law on the static section data
  at the wing's Reynolds number (not L-B's exponential fit with alpha_1, S1, S2,
  which belongs to the helicopter section at Re ~ 4e6); the separation point
  f' = f(alpha_f) lags into f'' with T_f.  The loads are the static ones plus
  Kirchhoff's change from f(alpha_E) to f'' (normal force, and chord force
  with recovery factor eta_e = 0.95), so that at k -> 0 the static curve is
  returned exactly, post-stall included;
* leading-edge vortex: when C_N' exceeds the critical C_N1 the vortex forms;
  its lift builds from the increments of C_v = C_N^C (1 - K(f'')) with time
  constant T_v while it lies on the chord (vortex time tau_v <= T_vl) and |alpha|
  grows, and decays otherwise (with T_v/2 once shed).  The pitch-up condition is
  the variant many implementations use; without it (``vortex_pitch_up_only=False``,
  the 1989 recursion) the increments also count on the downstroke, where the
  recovering f'' makes them negative: the vortex lift then changes sign and gives a
  spurious nose-up moment (+0.14 at k = 0.1), which is why it is not the default.
  Its centre of pressure moves aft of c/4 as 0.2 (1 - cos(pi tau_v / T_vl)) and stays
  at 0.4 for what is left of a shed vortex (no jump when tau_v resets);
  a new vortex starts after 2 T_vl if C_N' is still above C_N1;
* pitching moment about c/4: [K0 + K1 (1 - f'') + K2 sin(pi f''^2)] C_N^f plus the vortex's.

Constants (``naca0012_leishman_beddoes_params.csv``, row M = 0.3, the lowest Mach
tabulated and so the nearest to water): T_P, T_f, T_v, T_vl, K0, K1, K2.  Not used:
alpha_1, S1, S2 (replaced by the f(alpha) of the section data at the wing's Re),
C_N_alpha (0.113/deg is compressible at M 0.3; the section data's slope is used),
alpha_0 and C_M0 (a symmetric section: zero), C_N1 (1.45 at M 0.3 is the helicopter
section's; C_N1 here is the static normal force at the data's stall angle, which is
what C_N1 stands for) and D_f (its meaning differs between L-B variants).

The per-step path (:meth:`LeishmanBeddoes.advance`, :meth:`LeishmanBeddoes.coefficients`)
works on floats.  numpy only: embedded in the Wing FMU.
"""

from __future__ import annotations

import bisect
import math
import os

from .lift_curves import AIRFOIL_DIR

LEISHMAN_BEDDOES = "naca0012_leishman_beddoes_params.csv"
#: the constants used, from the file's M = 0.3 row
USED = ("T_P", "T_f", "T_v", "T_vl", "K0", "K1", "K2")
#: chord-force recovery factor (Leishman & Beddoes 1989)
RECOVERY_FACTOR = 0.95


def read_constants(mach=0.3, airfoil_dir=AIRFOIL_DIR):
    """The row of the Leishman-Beddoes constants file at ``mach`` as a dict of floats."""
    lines = [ln for ln in open(os.path.join(airfoil_dir, LEISHMAN_BEDDOES)).read().splitlines()
             if ln.strip() and not ln.startswith("#")]
    names = lines[0].split(",")
    for ln in lines[1:]:
        row = dict(zip(names, (float(v) for v in ln.split(","))))
        if abs(row["M"] - mach) < 1e-9:
            return row
    raise ValueError(f"mach = {mach!r}: not a row of {LEISHMAN_BEDDOES}")


def _kirchhoff(f):
    r = 0.5 * (1.0 + math.sqrt(f))
    return r * r


def _interp(xs, ys, x):
    """np.interp on float lists for one float (clamped at the ends)."""
    if x >= xs[-1]:
        return ys[-1]
    j = min(max(bisect.bisect_right(xs, x) - 1, 0), len(xs) - 2)
    return ys[j] + (ys[j + 1] - ys[j]) * (x - xs[j]) / (xs[j + 1] - xs[j])


class LeishmanBeddoes:
    """Dynamic-stall states of one section; the section curve of ``lift_curve`` (a NACA 0012 LiftCurve).

    Angles are section angles (the finite wing's alpha times the span factor, as the static curve
    sees them).  States: alpha_f, f'', C_N^v, tau_v, C_v of the previous step.
    """

    N_STATES = 5

    def __init__(self, lift_curve, constants=None, critical_normal_force=None, vortex_pitch_up_only=True):
        c = constants or read_constants()
        self.vortex_pitch_up_only = bool(vortex_pitch_up_only)
        self.T_P, self.T_f, self.T_v, self.T_vl = c["T_P"], c["T_f"], c["T_v"], c["T_vl"]
        self.K0, self.K1, self.K2 = c["K0"], c["K1"], c["K2"]
        alpha, cl, cd = lift_curve._alpha_list, lift_curve._cl_list, lift_curve._cd_list
        stall = lift_curve.section_stall_angle
        # static normal and chord force of the section
        cn = [l * math.cos(a) + d * math.sin(a) for a, l, d in zip(alpha, cl, cd)]
        cc = [l * math.sin(a) - d * math.cos(a) for a, l, d in zip(alpha, cl, cd)]
        # C_N_alpha: the largest secant C_N/alpha up to stall, so that f <= 1 from the inversion
        self.normal_slope = max(n / a for a, n in zip(alpha, cn) if 0 < a <= stall + 1e-12)
        # f(alpha) by inverting Kirchhoff's law on the static data, sqrt(f) clamped to [0, 1]
        f = [1.0]
        for a, n in zip(alpha[1:], cn[1:]):
            r = 2.0 * math.sqrt(max(n, 0.0) / (self.normal_slope * a)) - 1.0
            f.append(min(max(r, 0.0), 1.0) ** 2)
        self._alpha, self._cn, self._cc, self._f = alpha, cn, cc, f
        self.stall_angle = stall
        self.critical_normal_force = (float(critical_normal_force) if critical_normal_force is not None
                                      else _interp(alpha, cn, stall))
        self._ds = None
        self.reset()

    # --- static section data ---------------------------------------------------
    def static_separation(self, alpha):
        """f(alpha) of the static data (even in alpha)."""
        return _interp(self._alpha, self._f, abs(alpha))

    def _static(self, alpha):
        """(C_N, C_C, f) of the static data at alpha: one table search for the three."""
        mag = abs(alpha)
        xs = self._alpha
        if mag >= xs[-1]:
            cn, cc, f = self._cn[-1], self._cc[-1], self._f[-1]
        else:
            j = min(max(bisect.bisect_right(xs, mag) - 1, 0), len(xs) - 2)
            w = (mag - xs[j]) / (xs[j + 1] - xs[j])
            cn = self._cn[j] + (self._cn[j + 1] - self._cn[j]) * w
            cc = self._cc[j] + (self._cc[j + 1] - self._cc[j]) * w
            f = self._f[j] + (self._f[j + 1] - self._f[j]) * w
        return (cn if alpha >= 0 else -cn), cc, f

    # --- states -------------------------------------------------------------------
    def reset(self):
        self.alpha_f, self.f2, self.cn_vortex, self.tau_v, self.cv_prev = 0.0, 1.0, 0.0, 0.0, 0.0

    @property
    def state(self):
        return [self.alpha_f, self.f2, self.cn_vortex, self.tau_v, self.cv_prev]

    @state.setter
    def state(self, values):
        self.alpha_f, self.f2, self.cn_vortex, self.tau_v, self.cv_prev = (float(v) for v in values)

    def _decays(self, ds):
        if ds != self._ds:
            self._ds = ds
            self._e_p = math.exp(-ds / self.T_P)
            self._e_f = math.exp(-ds / self.T_f)
            self._e_v = math.exp(-ds / self.T_v)
            self._e_v_half = math.exp(-0.5 * ds / self.T_v)  # L-B's increment weight E_v^(1/2)
            self._e_v_shed = math.exp(-2.0 * ds / self.T_v)  # after the vortex left the chord: T_v/2
        return self

    def advance(self, alpha_e, ds):
        """Advance the states over ds semichords with the circulatory section angle alpha_e [rad] at the
        step's end (first-order lags exact for a held input, as the Wagner states)."""
        self._decays(ds)
        e_p = self._e_p
        self.alpha_f = e_p * self.alpha_f + (1.0 - e_p) * alpha_e
        f_lagged = self.static_separation(self.alpha_f)
        e_f = self._e_f
        self.f2 = e_f * self.f2 + (1.0 - e_f) * f_lagged
        # leading-edge separation: the lagged normal force C_N' past C_N1
        separated = self.normal_slope * abs(self.alpha_f) > self.critical_normal_force
        tau = self.tau_v
        if tau > 0.0:
            tau += ds
            if tau > self.T_vl and not separated:
                tau = 0.0  # the vortex has left the chord and the leading edge is attached again
            elif tau > 2.0 * self.T_vl and separated:
                tau = ds  # a new vortex forms
        elif separated:
            tau = ds
        self.tau_v = tau
        cv = self.normal_slope * alpha_e * (1.0 - _kirchhoff(self.f2))
        # the vortex gathers lift while it lies on the chord (L-B 1989; with vortex_pitch_up_only, only while
        # |alpha| grows: alpha_f lags alpha_e, so alpha_e beyond alpha_f means a rising |alpha|); else it decays
        if 0.0 < tau <= self.T_vl and (not self.vortex_pitch_up_only or alpha_e * (alpha_e - self.alpha_f) > 0.0):
            self.cn_vortex = self._e_v * self.cn_vortex + (cv - self.cv_prev) * self._e_v_half
        else:
            self.cn_vortex = self._e_v_shed * self.cn_vortex
        self.cv_prev = cv

    def coefficients(self, alpha_e):
        """Section (C_l, C_d, C_m about c/4, stalled) at the circulatory angle alpha_e with the present states."""
        cn_st, cc_st, f_st = self._static(alpha_e)
        f2 = self.f2
        slope_a = self.normal_slope * alpha_e
        r2, r_st = math.sqrt(f2), math.sqrt(f_st)
        # Kirchhoff: C_N = C_N_alpha alpha ((1 + sqrt f)/2)^2; the change from f(alpha_e) to f''
        cn_f = cn_st + slope_a * 0.25 * (r2 - r_st) * (2.0 + r2 + r_st)
        cc = cc_st + RECOVERY_FACTOR * slope_a * alpha_e * (r2 - r_st)
        cn = cn_f + self.cn_vortex
        s, c = math.sin(alpha_e), math.cos(alpha_e)
        cl = cn * c + cc * s
        cd = cn * s - cc * c
        tau = self.tau_v
        # centre of pressure of the vortex lift aft of c/4: travelling over the chord, then at its end for
        # what is left of a shed vortex
        x_vortex = 0.2 * (1.0 - math.cos(math.pi * tau / self.T_vl)) if 0.0 < tau <= self.T_vl else 0.4
        cm = (self.K0 + self.K1 * (1.0 - f2) + self.K2 * math.sin(math.pi * f2 * f2)) * cn_f - x_vortex * self.cn_vortex
        stalled = self.tau_v > 0.0 or abs(self.alpha_f) > self.stall_angle
        return cl, cd, cm, stalled


def pitching_loop(lift_curve, reduced_frequency, mean, amplitude, steps_per_cycle=400, cycles=4, **options):
    """The section pitching as alpha = mean + amplitude sin(k s) [rad], s in semichords, from rest: the last
    cycle's rows (alpha, C_l, C_d, C_m about c/4) and the model (its states at the end)."""
    model = LeishmanBeddoes(lift_curve, **options)
    k = reduced_frequency
    ds = 2 * math.pi / k / steps_per_cycle
    rows = []
    for i in range(cycles * steps_per_cycle):
        a = mean + amplitude * math.sin(k * (i + 1) * ds)
        model.advance(a, ds)
        rows.append((a,) + model.coefficients(a)[:3])
    return rows[-steps_per_cycle:], model
