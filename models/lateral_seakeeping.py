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


def roll_mode(db: LateralDatabase, speed, viscous_roll_damping=0.0, extra_damping=None, extra_stiffness=None):
    """(damped frequency [rad/s], fraction of critical) of the coupled sway-roll-yaw roll mode.

    Eigenvalues of the free equations with the coefficients held at the coupled natural frequency: the
    complex pair lambda = -zeta w_n +- i w_n sqrt(1 - zeta^2) (sway and yaw, with no restoring, give the
    real eigenvalues).  This is the damping a roll decay of the free ship shows, which the roll-roll B44
    alone does not give: sway follows roll and takes part of the radiated energy off it.
    """
    wn = roll_natural_frequency(db, speed, coupled=True)
    A, B = db.radiation(speed, [wn])
    MA = db.mass_matrix() + A[0]
    Bt = B[0] + _viscous_matrix(viscous_roll_damping, 1)[0] + (0.0 if extra_damping is None else extra_damping)
    Ct = db.restoring_matrix() + (0.0 if extra_stiffness is None else extra_stiffness)
    inv = np.linalg.inv(MA)
    state = np.block([[np.zeros((3, 3)), np.eye(3)], [-inv @ Ct, -inv @ Bt]])
    lam = np.linalg.eigvals(state)
    lam = lam[np.argmax(np.abs(lam.imag))]
    return float(abs(lam.imag)), float(-lam.real / abs(lam))


def roll_period_formula(db: LateralDatabase, omega_e, speed=0.0):
    """2 pi sqrt((I44 + A44(w_e)) / (rho g V GM)) [s] with the database's own I44, A44, V and GM."""
    i44 = roll_inertia(db, speed, omega_e, coupled=False)
    a = db.dataset.attrs
    c = a["rho"] * a["g"] * a["displacement_volume_m3"] * a["gm_m"]
    return 2 * math.pi * math.sqrt(i44 / c)


def vertical_raos_at_heading(hp_db, db: LateralDatabase, speed, heading_deg, omega=None) -> xr.Dataset:
    """Heave-pitch RAOs in waves from any heading: the heave-pitch database's radiation (its coefficients at a
    stored speed are a table over the encounter frequency, which strip theory's speed terms depend on alone,
    so they are interpolated to w - kU cos beta) with the lateral database's heave and pitch excitation at that
    heading.  Per metre of wave amplitude at the origin, e^{+iwt}; the heave-pitch database's hull and mesh
    must be the lateral one's."""
    from .seakeeping import _interp as interpolate_rows

    w = db.omega if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    we = encounter_frequency(w, speed, heading_deg)
    table_we, A, B = hp_db.radiation(speed)
    if np.any(we < table_we[0]) or np.any(we > table_we[-1]):
        raise ValueError(f"encounter frequencies {we.min():.4g} to {we.max():.4g} rad/s: outside the heave-pitch "
                         f"database's {table_we[0]:.4g} to {table_we[-1]:.4g} rad/s at {speed:.4g} m/s")
    A_i, B_i = interpolate_rows(we, table_we, A), interpolate_rows(we, table_we, B)
    F = db.excitation(speed, heading_deg, w, dofs=("Heave", "Pitch"))
    e = we[:, None, None]
    Z = -(e**2) * (hp_db.mass_matrix() + A_i) + 1j * e * B_i + hp_db.restoring_matrix()
    xi = np.linalg.solve(Z, F[..., None])[..., 0]
    return xr.Dataset({"heave": ("omega", xi[:, 0], {"units": "m/m"}), "pitch": ("omega", xi[:, 1], {"units": "rad/m"})},
                      coords={"omega": ("omega", w, {"units": "rad/s"}),
                              "encounter_omega": ("omega", we, {"units": "rad/s"})},
                      attrs={"forward_speed_m_s": float(speed), "heading_deg": float(heading_deg),
                             "time_convention": "e^{+i omega t}"})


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


def lateral_sea_statistics(db: LateralDatabase, waves, speed, *, viscous_roll_damping=0.0, foil=None,
                           feathering=0.5):
    """Linear statistics of sway, roll and yaw in a long-crested sea given as components (the realisation the
    time domain uses), optionally with a linearised vertical foil under the paper's law.

    Significant values are 4 sqrt(m0); the foil's mean thrust is the second-order mean
    G sum_i a_i^2/2 Re(alpha_i conj(phi_i)) (as for the bow wing) and its roll moment RMS that of
    J_roll F_n with F_n = G alpha.  Components outside the database's wave frequencies, or whose encounter
    frequency leaves its radiation range, are left out; ``excluded_energy_fraction`` says how much of m0.
    """
    if not waves.long_crested:
        raise ValueError("lateral_sea_statistics: expected a long-crested sea (one heading)")
    heading = float(waves.heading_deg)
    w = waves.omega
    we = waves.encounter_frequency(speed)
    grid = db.dataset.radiation_omega.values
    ok = (w >= db.omega[0]) & (w <= db.omega[-1]) & (we >= grid[0]) & (we <= grid[-1])
    a2 = 0.5 * waves.amplitude[ok] ** 2
    extra = {}
    if foil is not None:
        d, c, f = vertical_foil_terms(db, foil, feathering, w[ok], speed, heading)
        extra = {"extra_damping": d, "extra_stiffness": c, "extra_excitation": f}
    rao = lateral_raos(db, speed, heading, w[ok], viscous_roll_damping=viscous_roll_damping, **extra)
    out = {f"{name}_significant_{unit}": 4 * float(np.sqrt(np.sum(a2 * np.abs(rao[name].values) ** 2)))
           for name, unit in (("sway", "m"), ("roll", "rad"), ("yaw", "rad"))}
    out["excluded_energy_fraction"] = float(1 - np.sum(a2) / np.sum(0.5 * waves.amplitude**2))
    if foil is not None:
        from .oriented_foil import MODES

        idx = [MODES.index(m) for m in LATERAL]
        q = np.stack([rao["sway"].values, rao["roll"].values, rao["yaw"].values], axis=-1)
        e = rao.encounter_omega.values
        zn = q @ foil.normal_row[idx]
        p = q @ foil.pitch_row[idx]
        zdot = 1j * e * zn
        phi = (incident_normal_velocity(foil, w[ok], heading) - zdot) / foil.speed
        alpha = feathering * zdot / foil.speed - p + phi
        G = foil.linear_gain()
        out["foil_mean_thrust_N"] = float(G * np.sum(a2 * np.real(alpha * np.conj(phi))))
        out["foil_roll_moment_rms_N_m"] = float(np.sqrt(np.sum(a2 * np.abs(foil.normal_row[2] * G * alpha) ** 2)))
        out["foil_angle_of_attack_rms_rad"] = float(np.sqrt(np.sum(a2 * np.abs(alpha) ** 2)))
    return out


# --- the paper's ship: the figures of docs/lateral_motions.md ----------------------------------------

def vertical_foil_terms(db: LateralDatabase, foil, feathering, omega, speed, heading_deg):
    """(damping, stiffness, excitation) a linearised :class:`~.oriented_foil.OrientedFoil` adds to sway-roll-yaw,
    its inflow the incident velocity along its normal at its centre per metre of wave amplitude."""
    from .oriented_foil import linear_foil_terms

    return linear_foil_terms(foil, feathering, incident_normal_velocity(foil, omega, heading_deg), modes=LATERAL)


def incident_normal_velocity(foil, omega, heading_deg):
    """Complex incident velocity along the foil's normal at its centre per metre of wave amplitude at the origin
    (e^{+i w_e t}), (n,)."""
    from .waves import WaveComponents

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    unit = WaveComponents(omega, np.ones_like(omega), np.zeros_like(omega), np.zeros_like(omega), 0.0, heading_deg)
    _, v_y, v_z = unit.velocity_coefficients(*foil.position)
    return foil.sin_g * v_y + foil.cos_g * v_z


def paper_ship_figures(db: LateralDatabase | None = None, speed_kn=10.6, roll_amplitude_deg=5.0):
    """The paper ship's roll figures at one speed (dict): natural periods, damping components, RAO peaks.

    Viscous damping: Ikeda's friction + eddy + lift at the coupled natural frequency and ``roll_amplitude_deg``,
    held constant over frequency in the RAOs; wave damping from the BEM.  The vertical foil: the paper's wing
    geometry, span vertical under midship, its centre 3.2 m below the keel line's 2.8 m (0.2 m clearance to the
    root), the paper's pitch law w = 0.5, linear lift.
    """
    from .constants import KNOT
    from .hull_geometry import PAPER_HYDROSTATICS as P
    from .hull_geometry import series60_like_form
    from .lateral_hydrodynamics import default_lateral_database_path, load_lateral_database
    from .oriented_foil import OrientedFoil
    from .roll_damping import IkedaRollDamping, critical_fraction, nondimensional_roll_damping

    db = db or load_lateral_database(default_lateral_database_path("paper_ship"))
    a = db.dataset.attrs
    U = speed_kn * KNOT
    c44 = float(db.restoring_matrix()[ROLL, ROLL])
    out = {"speed_kn": speed_kn, "gm_m": a["gm_m"], "gm_from_mesh_m": a["gm_from_mesh_m"]}
    for U_, tag in ((0.0, "zero_speed"), (U, "at_speed")):
        wu, wc = roll_natural_frequency(db, U_, coupled=False), roll_natural_frequency(db, U_, coupled=True)
        out[f"roll_period_roll_only_{tag}_s"] = 2 * math.pi / wu
        out[f"roll_period_formula_{tag}_s"] = roll_period_formula(db, wu, U_)
        out[f"roll_period_free_ship_{tag}_s"] = 2 * math.pi / wc
    wn = roll_natural_frequency(db, U, coupled=True)
    inertia = roll_inertia(db, U, wn, coupled=True)
    form = series60_like_form(P["length_m"], P["beam_m"], P["draught_m"])
    cb = a["displacement_volume_m3"] / (a["length_m"] * a["beam_m"] * a["draught_m"])
    ikeda = IkedaRollDamping.from_form(form, cb, -a["vcg_m"])
    phi_a = math.radians(roll_amplitude_deg)
    comps = ikeda.components(wn, phi_a, U)
    comps["wave (BEM)"] = float(db.radiation(U, [wn])[1][0, ROLL, ROLL])
    mass = a["rho"] * a["displacement_volume_m3"]
    out["natural_frequency_rad_s"] = wn
    out["damping_N_m_s"] = comps
    out["damping_critical_fraction"] = {k: critical_fraction(v, inertia, c44) for k, v in comps.items()}
    out["damping_nondimensional"] = {k: nondimensional_roll_damping(v, mass, a["beam_m"], a["g"]) for k, v in comps.items()}
    viscous = comps["friction"] + comps["eddy"] + comps["lift"]
    out["free_ship_roll_mode_critical_fraction"] = {"wave only": roll_mode(db, U)[1],
                                                    "wave + Ikeda": roll_mode(db, U, viscous)[1]}
    w = np.linspace(0.5 * wn, 1.5 * wn, 2001)
    foil = OrientedFoil(position=(0.0, 0.0, -(a["draught_m"] + 0.2 + 3.0)), dihedral_deg=90.0, speed=U,
                        rotation_centre=(a["rotation_centre_x_m"], a["rotation_centre_z_m"]))
    for heading in (90.0, 150.0):
        ok = encounter_frequency(w, U, heading) <= db.dataset.radiation_omega.values[-1]
        for label, extra in (("without_foil", {}), ("with_vertical_foil", None)):
            if extra is None:
                d, c, f = vertical_foil_terms(db, foil, 0.5, w[ok], U, heading)
                extra = {"extra_damping": d, "extra_stiffness": c, "extra_excitation": f}
            if heading == 90.0 and label == "with_vertical_foil":
                out["free_ship_roll_mode_critical_fraction"]["wave + Ikeda + vertical foil"] = roll_mode(
                    db, U, viscous, extra["extra_damping"], extra["extra_stiffness"])[1]
            rao = lateral_raos(db, U, heading, w[ok], viscous_roll_damping=viscous, **extra)
            r = np.abs(rao["roll"].values)
            i = int(np.argmax(r))
            out[f"roll_rao_peak_{heading:g}deg_{label}"] = {
                "omega_rad_s": float(w[ok][i]), "encounter_omega_rad_s": float(rao.encounter_omega.values[i]),
                "roll_deg_per_m": math.degrees(float(r[i]))}
    from .waves import SeaState

    for heading in (90.0, 150.0):
        sea = SeaState.from_parameters(hs=5.0, tp=11.0, heading_deg=heading).components()
        out[f"sea_state_5_{heading:g}deg"] = {
            "without_foil": lateral_sea_statistics(db, sea, U, viscous_roll_damping=viscous),
            "with_vertical_foil": lateral_sea_statistics(db, sea, U, viscous_roll_damping=viscous, foil=foil)}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(paper_ship_figures(), indent=2))


def paper_ship_ikeda(db: LateralDatabase):
    """Ikeda's roll damping of the paper ship's form (the database's particulars, roll axis at the centre of
    gravity): :class:`~.roll_damping.IkedaRollDamping`."""
    from .hull_geometry import PAPER_HYDROSTATICS as P
    from .hull_geometry import series60_like_form
    from .roll_damping import IkedaRollDamping

    a = db.dataset.attrs
    form = series60_like_form(P["length_m"], P["beam_m"], P["draught_m"])
    cb = a["displacement_volume_m3"] / (a["length_m"] * a["beam_m"] * a["draught_m"])
    return IkedaRollDamping.from_form(form, cb, -a["vcg_m"])


def lateral_hull_data_set(db: LateralDatabase, speeds):
    """What the Hull FMU embeds for its lateral modes (JSON-ready dict): at each speed [m/s] the sway-roll-yaw
    radiation fit (:func:`~.radiation_fit.fit_lateral`), the excitation of all five modes at every stored
    heading (e^{+iwt}, per metre of amplitude, speed terms included) and Ikeda's viscous roll damping split
    into B1 phi' + B2 phi'|phi'| at the free ship's roll natural frequency at that speed."""
    from .lateral_hydrodynamics import FIVE_DOFS
    from .radiation_fit import FIT_FORMAT, fit_lateral

    ikeda = paper_ship_ikeda(db) if db.hull_name == "paper_ship" else None
    fits = []
    for U in speeds:
        U = float(U)
        f = fit_lateral(db, U).to_dict()
        table = np.stack([db.excitation(U, h, dofs=FIVE_DOFS) for h in db.headings_deg])
        f["excitation_table"] = {"omega": db.omega.tolist(), "headings_deg": db.headings_deg.tolist(),
                                 "dofs": list(FIVE_DOFS), "re": table.real.tolist(), "im": table.imag.tolist()}
        wn = roll_natural_frequency(db, U, coupled=True)
        f["roll_natural_frequency_rad_s"] = wn
        if ikeda is not None:
            b1, b2 = ikeda.linear_and_quadratic(wn, U)
            f["ikeda_roll_damping"] = {"linear_N_m_s": float(b1), "quadratic_N_m_s2": float(b2),
                                       "at_omega_rad_s": wn}
        fits.append(f)
    return {"format": FIT_FORMAT, "hull": db.hull_name, "dofs": list(LATERAL), "fits": fits}


def anti_roll_lqr_gains(db: LateralDatabase, foil, feathering, speed, roll_weight=1.0, roll_rate_weight=1.0,
                        theta_weight=1.0, roll_amplitude=math.radians(5.0)):
    """(k_roll, k_roll_rate) of the vertical foil's anti-roll term by LQR (:func:`~.controllers.design_anti_roll_lqr`)
    on roll alone at the free ship's natural frequency: the free ship's effective inertia, the BEM roll damping
    plus Ikeda's equivalent linear damping at ``roll_amplitude`` (the paper ship) plus the foil's own
    (1 - w) G / U (z_f - z_r)^2, the roll restoring, and the foil's roll moment per radian of theta."""
    from .controllers import design_anti_roll_lqr

    wn = roll_natural_frequency(db, speed, coupled=True)
    inertia = roll_inertia(db, speed, wn, coupled=True)
    wave = float(db.radiation(speed, [wn])[1][0, ROLL, ROLL])
    viscous = paper_ship_ikeda(db).equivalent_linear(wn, roll_amplitude, speed) if db.hull_name == "paper_ship" else 0.0
    G, U = foil.linear_gain(), foil.speed
    arm = foil.normal_row[2]  # d z_n / d roll = -(z_f - z_r) for the vertical foil
    own = (1 - feathering) * G / U * arm**2
    c44 = float(db.restoring_matrix()[ROLL, ROLL])
    return design_anti_roll_lqr(inertia, wave + viscous + own, c44, arm * G, roll_weight, roll_rate_weight,
                                theta_weight)
