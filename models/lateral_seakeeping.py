"""Frequency-domain sway-roll-yaw seakeeping at any heading, the roll natural period and roll decay.

For each wave frequency w at heading beta (encounter frequency w_e = w - k U cos beta > 0), in
flapfoil's e^{+iwt} convention, with q = (sway [m], roll [rad], yaw [rad]) about the rotation centre:

    [-w_e^2 (M + A(w_e)) + i w_e (B(w_e) + B_v) + C] q = F_exc(w, beta) + F_ext

M and C from :mod:`lateral_hydrodynamics` (C44 = m g GM, nothing restores sway or yaw), A and B
zero-speed BEM at w_e with the strip-theory speed terms, B_v the viscous roll damping
(:mod:`roll_damping`) on the roll-roll entry.  Roll is positive starboard down, yaw bow to port.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .constants import GRAVITY
from .lateral_hydrodynamics import LATERAL, LateralDatabase
from .waves import encounter_frequency

ROLL = 1  # index of roll in (Sway, Roll, Yaw)


def _viscous_matrix(viscous_roll_damping, n):
    bv = np.zeros((n, 3, 3))
    bv[:, ROLL, ROLL] = np.broadcast_to(np.asarray(viscous_roll_damping, dtype=float), (n,))
    return bv


def lateral_raos(db: LateralDatabase, speed, heading_deg, omega=None, *, viscous_roll_damping=0.0,
                 extra_damping=None, extra_stiffness=None, extra_excitation=None) -> xr.Dataset:
    """Coupled sway-roll-yaw RAOs per metre of wave amplitude at the origin.

    viscous_roll_damping: B44 [N m s/rad], a number or one per frequency; extra_*: what another part adds
    ((3, 3) or (n, 3, 3) damping and stiffness, (n, 3) excitation per metre of wave amplitude, e^{+iwt}).
    """
    w = db.omega if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    we = encounter_frequency(w, speed, heading_deg)
    A, B = db.radiation(speed, we)
    F = db.excitation(speed, heading_deg, w)
    if extra_excitation is not None:
        F = F + np.asarray(extra_excitation)
    M, C = db.mass_matrix(), db.restoring_matrix()
    Bx = _viscous_matrix(viscous_roll_damping, w.size) + (0.0 if extra_damping is None else np.asarray(extra_damping))
    Cx = C + (0.0 if extra_stiffness is None else np.asarray(extra_stiffness))
    e = we[:, None, None]
    Z = -(e**2) * (M + A) + 1j * e * (B + Bx) + Cx
    q = np.linalg.solve(Z, F[..., None])[..., 0]
    k = w**2 / GRAVITY
    coords = {"omega": ("omega", w, {"units": "rad/s", "long_name": "wave frequency"}),
              "encounter_omega": ("omega", we, {"units": "rad/s", "long_name": "encounter frequency w - kU cos(beta)"})}
    ds = xr.Dataset({
        "sway": ("omega", q[:, 0], {"units": "m/m", "long_name": "complex sway per unit wave amplitude (e^{+iwt})"}),
        "roll": ("omega", q[:, 1], {"units": "rad/m", "long_name": "complex roll per unit wave amplitude (starboard down +)"}),
        "yaw": ("omega", q[:, 2], {"units": "rad/m", "long_name": "complex yaw per unit wave amplitude (bow to port +)"}),
        "roll_rao": ("omega", np.abs(q[:, 1]) / k, {"units": "1", "long_name": "|xi4| / (k A)"}),
    }, coords=coords)
    ds.attrs.update(forward_speed_m_s=float(speed), heading_deg=float(heading_deg), hull=db.hull_name,
                    time_convention="e^{+i omega t}", dofs=", ".join(LATERAL))
    return ds


def roll_inertia(db: LateralDatabase, speed, omega_e, coupled=True):
    """Effective roll inertia [kg m^2] at w_e: I44 + A44, or with sway and yaw free (coupled) the Schur
    complement (M + A)44 - (M + A)4s (M + A)ss^-1 (M + A)s4 (sway and yaw have no restoring, so at w_e > 0
    they follow roll with q_s = -(M + A)ss^-1 (M + A)s4 xi4 when damping is neglected)."""
    A, _ = db.radiation(speed, [omega_e])
    MA = db.mass_matrix() + A[0]
    if not coupled:
        return float(MA[ROLL, ROLL])
    s = [0, 2]
    return float(MA[ROLL, ROLL] - MA[ROLL, s] @ np.linalg.solve(MA[np.ix_(s, s)], MA[s, ROLL]))


def roll_natural_frequency(db: LateralDatabase, speed=0.0, coupled=True, tol=1e-12):
    """w_n [rad/s] with w_n^2 = C44 / I_eff(w_n) (fixed point; A44 depends on frequency)."""
    c44 = float(db.restoring_matrix()[ROLL, ROLL])
    grid = db.dataset.radiation_omega.values
    w = math.sqrt(c44 / float(db.mass_matrix()[ROLL, ROLL]))
    for _ in range(200):
        w_new = math.sqrt(c44 / roll_inertia(db, speed, min(max(w, grid[0]), grid[-1]), coupled))
        if abs(w_new - w) < tol * w:
            return w_new
        w = w_new
    raise RuntimeError(f"roll natural frequency: the fixed point did not converge (last {w:.6g} rad/s)")


def roll_period_formula(db: LateralDatabase, omega_e, speed=0.0):
    """2 pi sqrt((I44 + A44(w_e)) / (rho g V GM)) [s] with the database's own I44, A44, V and GM."""
    i44 = roll_inertia(db, speed, omega_e, coupled=False)
    a = db.dataset.attrs
    c = a["rho"] * a["g"] * a["displacement_volume_m3"] * a["gm_m"]
    return 2 * math.pi * math.sqrt(i44 / c)


# --- roll decay ----------------------------------------------------------------------------------------

def roll_decay(inertia, stiffness, b_linear, b_quadratic=0.0, heel=math.radians(10.0), duration=None, dt=None):
    """Free roll from an initial heel [rad]: I phi'' + B1 phi' + B2 phi'|phi'| + C phi = 0.

    Integrated with scipy's DOP853 to tight tolerances.  Returns (t [s], phi [rad]).
    """
    from scipy.integrate import solve_ivp

    wn = math.sqrt(stiffness / inertia)
    period = 2 * math.pi / wn
    duration = 20 * period if duration is None else duration
    dt = period / 200 if dt is None else dt

    def rhs(_, y):
        phi, rate = y
        return [rate, -(b_linear * rate + b_quadratic * rate * abs(rate) + stiffness * phi) / inertia]

    t = np.arange(0.0, duration, dt)
    sol = solve_ivp(rhs, (0.0, t[-1]), [heel, 0.0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.t, sol.y[0]


def roll_extrema(t, phi):
    """Times and absolute values of the successive roll extrema (parabolic refinement of the samples)."""
    i = np.flatnonzero((np.abs(phi[1:-1]) >= np.abs(phi[:-2])) & (np.abs(phi[1:-1]) > np.abs(phi[2:])) &
                       (np.sign(phi[1:-1]) != 0)) + 1
    y0, y1, y2 = phi[i - 1], phi[i], phi[i + 1]
    denom = y0 - 2 * y1 + y2
    shift = np.where(denom != 0, 0.5 * (y0 - y2) / denom, 0.0)
    dt = t[1] - t[0]
    return t[i] + shift * dt, np.abs(y1 - 0.25 * (y0 - y2) * shift)


def damping_from_decay(t, phi, inertia, stiffness):
    """(B1, B2, damped period) from a roll decay record by Froude's extinction analysis.

    Per half cycle the amplitude falls by d = (pi w B1 / (2 C)) phi_m + (4 w^2 B2 / (3 C)) phi_m^2 (energy
    balance at the mean amplitude phi_m of the half cycle); a least-squares line of d / phi_m against phi_m
    gives B1 and B2.  w is the measured (damped) frequency; C the roll stiffness.
    """
    tt, amp = roll_extrema(t, phi)
    period = 2 * float(np.mean(np.diff(tt)))
    w = 2 * math.pi / period
    d = amp[:-1] - amp[1:]
    pm = 0.5 * (amp[:-1] + amp[1:])
    slope, intercept = np.polyfit(pm, d / pm, 1)
    b1 = intercept * 2 * stiffness / (math.pi * w)
    b2 = slope * 3 * stiffness / (4 * w * w)
    return b1, b2, period
