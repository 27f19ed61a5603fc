"""The time-domain hull: Cummins' equation with a state-space radiation memory.

    (M + A_inf) xi'' + B_U xi' + (C + C_U) xi + mu = F_exc(t) + F_ext(t)
    z' = A_k z + B_k xi',   mu = C_k z

with B_U and C_U the forward-speed damping and restoring terms split out of
A(w), B(w) by :mod:`radiation_fit`.  The linear system is discretised
exactly for the macro step: a first-order hold on the wave excitation (known
at both ends of the step) and a zero-order hold on the external force (the
master's input is held over the step), x_{k+1} = Phi x_k + G0 u_k + G1 du.

numpy only: embedded in the Hull FMU, which may run where scipy is absent,
so the matrix exponential is written here (scaling and squaring with a
degree-13 Pade approximant, Higham 2005) and tested against scipy's.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import GRAVITY
from .waves import WaveComponents, WaveSumsOnSteps

_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
           40840800.0, 960960.0, 16380.0, 182.0, 1.0)


def expm(a):
    """Matrix exponential (Higham 2005 scaling and squaring, Pade 13)."""
    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    norm = np.linalg.norm(a, 1)
    theta13 = 5.371920351148152
    s = max(0, int(math.ceil(math.log2(norm / theta13)))) if norm > theta13 else 0
    a = a / (2.0**s)
    b = _PADE13
    ident = np.eye(n)
    a2 = a @ a
    a4 = a2 @ a2
    a6 = a4 @ a2
    u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * ident)
    v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * ident
    r = np.linalg.solve(v - u, v + u)
    for _ in range(s):
        r = r @ r
    return r


class CumminsModel:
    """The continuous-time linear hull model at one speed, from a stored fit (dict from JSON).

    State x = [displacements, their rates, memory states] of the fit's modes (``dofs``: heave and pitch
    by default, or sway, roll and yaw); input u = force on the hull in those modes (heave force [N], pitch
    moment about the rotation centre [N m]; sway force, roll and yaw moments).
    ``extra_damping``, ``extra_stiffness``: (n_dofs, n_dofs) matrices added to the linear model (the
    viscous roll damping, a soft sway-yaw restoring); None adds nothing.
    """

    def __init__(self, fit: dict, extra_damping=None, extra_stiffness=None):
        self.speed = float(fit["speed_m_s"])
        self.hull = fit["hull"]
        self.mass = np.array(fit["mass_matrix"], dtype=float)
        self.added_mass_infinite = np.array(fit["added_mass_infinite"], dtype=float)
        self.restoring = np.array(fit["restoring"], dtype=float)
        entries = fit["entries"]
        names = tuple(fit.get("dofs", ("Heave", "Pitch")))
        self.dofs = names
        nd = self.n_dofs = len(names)
        self.speed_damping = np.array([[entries[f"{names[i]}-{names[j]}"]["damping"] for j in range(nd)] for i in range(nd)])
        self.speed_stiffness = np.array([[entries[f"{names[i]}-{names[j]}"]["stiffness"] for j in range(nd)] for i in range(nd)])
        if extra_damping is not None:
            self.speed_damping = self.speed_damping + np.asarray(extra_damping, dtype=float)
        if extra_stiffness is not None:
            self.speed_stiffness = self.speed_stiffness + np.asarray(extra_stiffness, dtype=float)
        ss = fit["memory_state_space"]
        n = len(ss["A"])
        self.memory_a = np.array(ss["A"], dtype=float).reshape(n, n)
        self.memory_b = np.array(ss["B"], dtype=float).reshape(n, nd)
        self.memory_c = np.array(ss["C"], dtype=float).reshape(nd, n)
        self.excitation_omega = np.array(fit["excitation_omega"], dtype=float)
        self.excitation = np.array(fit["excitation_re"], dtype=float) + 1j * np.array(fit["excitation_im"], dtype=float)
        self.rotation_centre = tuple(fit.get("rotation_centre", (0.0, 0.0)))

    @property
    def n_states(self):
        return 2 * self.n_dofs + self.memory_a.shape[0]

    def inertia(self):
        return self.mass + self.added_mass_infinite

    def stiffness(self):
        return self.restoring + self.speed_stiffness

    def input_limits(self, g=GRAVITY):
        """{mode: (limit on |external force or moment|, reason)}: far beyond anything a foil can put on the hull.

        A force: the ship's weight m g (as a static heave force it would lift a wall-sided hull by its whole
        draft).  A moment in a mode with hydrostatic restoring: the moment that would heel or trim the hull
        1 rad.  Yaw (no restoring): the weight at twice the yaw radius of gyration (about half the length).
        The first mode of either plane is a translation, so mass[0, 0] is the ship's mass."""
        weight = float(self.mass[0, 0]) * g
        out = {}
        for i, mode in enumerate(self.dofs):
            stiffness = float(self.restoring[i, i])
            if i == 0:
                out[mode] = (weight, f"the ship's weight {weight:.3g} N: as a static force it would lift the hull "
                                     "by its whole draft")
            elif stiffness > 0:
                out[mode] = (stiffness, f"{stiffness:.3g} N.m would statically "
                                        f"{'heel' if mode == 'Roll' else 'trim'} the hull 1 rad")
            else:
                arm = 2.0 * math.sqrt(float(self.mass[i, i]) / float(self.mass[0, 0]))
                out[mode] = (weight * arm, f"the ship's weight at twice the {mode.lower()} radius of gyration "
                                           f"({arm:.3g} m)")
        return out

    def continuous(self):
        """(A, B) with x' = A x + B u."""
        n, d = self.memory_a.shape[0], self.n_dofs
        minv = np.linalg.inv(self.inertia())
        A = np.zeros((2 * d + n, 2 * d + n))
        A[0:d, d:2 * d] = np.eye(d)
        A[d:2 * d, 0:d] = -minv @ self.stiffness()
        A[d:2 * d, d:2 * d] = -minv @ self.speed_damping
        if n:
            A[d:2 * d, 2 * d:] = -minv @ self.memory_c
            A[2 * d:, d:2 * d] = self.memory_b
            A[2 * d:, 2 * d:] = self.memory_a
        B = np.zeros((2 * d + n, d))
        B[d:2 * d, :] = minv
        return A, B

    def discretise(self, dt):
        """(Phi, G0, G1) for x_{k+1} = Phi x_k + G0 u_k + G1 (u_{k+1} - u_k), exact for piecewise-linear u."""
        A, B = self.continuous()
        n, m = B.shape
        big = np.zeros((n + 2 * m, n + 2 * m))
        big[:n, :n] = A * dt
        big[:n, n:n + m] = B * dt
        big[n:n + m, n + m:] = np.eye(m)
        e = expm(big)
        return e[:n, :n], e[:n, n:n + m], e[:n, n + m:]

    def excitation_coefficients(self, omega):
        """F_exc per metre of amplitude at wave frequencies ``omega`` (linear in omega; zero above the table)."""
        w = self.excitation_omega
        out = np.zeros((len(omega), self.n_dofs), dtype=complex)
        for j in range(self.n_dofs):
            out[:, j] = np.interp(omega, w, self.excitation[:, j].real) + 1j * np.interp(omega, w, self.excitation[:, j].imag)
        out[np.asarray(omega) > w[-1]] = 0.0
        return out

    def accelerations(self, x, u):
        """Accelerations from the state and the force input: the rate rows of A x + B u."""
        if not hasattr(self, "_acc_rows"):
            A, B = self.continuous()
            d = self.n_dofs
            self._acc_rows, self._acc_input = A[d:2 * d].copy(), B[d:2 * d].copy()
        return self._acc_rows @ x + self._acc_input @ u

    def raos(self, omega, heading_deg=180.0, excitation=None):
        """Complex RAOs of this time-domain model's modes at wave frequencies omega (e^{+iwt}), waves from
        ``heading_deg`` (w_e = w - k U cos beta); ``excitation`` (n, n_dofs) replaces the fit's own."""
        omega = np.asarray(omega, dtype=float)
        if heading_deg == 180.0:
            we = omega + omega**2 / GRAVITY * self.speed
        else:
            we = omega - omega**2 / GRAVITY * self.speed * math.cos(math.radians(heading_deg))
        A, B = self.continuous()
        F = self.excitation_coefficients(omega) if excitation is None else np.asarray(excitation)
        d = self.n_dofs
        out = np.zeros((len(omega), d), dtype=complex)
        for k, w in enumerate(we):
            x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B @ F[k])
            out[k] = x[:d]
        return out


def course_keeping(model: CumminsModel, sway_period=0.0, yaw_period=0.0, damping_ratio=0.7):
    """(damping, stiffness) (3, 3) of a soft sway restoring and an idealised autopilot for a sway-roll-yaw model.

    Sway alone and yaw alone get the natural periods given [s] (0: none) with the infinite-frequency inertia and
    the fraction of critical ``damping_ratio``; the yaw spring also cancels the model's own yaw stiffness (at
    speed, strip theory's -U^2 A22 / w^2 in A66: the Munk moment that makes the bare hull directionally unstable).
    """
    inertia = model.inertia()
    damping, stiffness = np.zeros((3, 3)), np.zeros((3, 3))
    for i, period in ((0, float(sway_period)), (2, float(yaw_period))):
        if period < 0:
            raise ValueError(f"{('sway', '', 'yaw')[i]}_restoring_period = {period}: expected >= 0 s (0: none)")
        if period > 0:
            w = 2 * math.pi / period
            stiffness[i, i] = inertia[i, i] * w**2 - model.speed_stiffness[i, i]
            damping[i, i] = 2 * float(damping_ratio) * inertia[i, i] * w
    return damping, stiffness


#: the format of a fit file at one speed (the Hull FMU's hull_fit_file; orchestrator/fmu_cache.py writes it):
#: {"format", "hull", "speed_m_s", "heave_pitch": a :func:`load_fits` payload, "lateral": one or absent}
HULL_FIT_FORMAT = "flapfoil-hull-fit-at-speed-1"


def load_fits(payload: dict):
    """{speed [m/s]: fit dict} from the JSON payload of :func:`radiation_fit.save_fits`."""
    return {float(f["speed_m_s"]): f for f in payload["fits"]}


def select_fit(fits: dict, speed: float):
    speeds = sorted(fits)
    best = min(speeds, key=lambda u: abs(u - speed))
    if abs(best - speed) > 1e-3:
        raise ValueError(f"speed = {speed:.4g} m/s: no hull fit at this speed; the hull data set has "
                         f"{', '.join(f'{u:.4g}' for u in speeds)} m/s")
    return fits[best]


class _OnWaveGrid:
    """The wave part of a step from the sums on the step grid (a block of steps at a time), for the hulls
    below: they give ``_sums``, ``_discretise(h)`` and ``_wave_parts(rows of sums)``."""

    def _wave_part(self, t, dt):
        """(w, eta): the step's wave part of the state update and the elevation at its end."""
        sums = self._sums
        h = sums.grid_step(dt)
        if h != self._dt:
            self._discretise(h)
        found = sums.on_grid(t, dt)
        if found is None:
            w, eta = self._wave_parts(np.vstack([sums.at(t), sums.at(t + dt)]))
            return w[0], eta[0]
        block, m = found
        if block is not self._block:
            self._block_w, self._block_eta = self._wave_parts(block)
            self._block = block
        return self._block_w[m], self._block_eta[m]


class TimeDomainHull(_OnWaveGrid):
    """Steps the Cummins model in a given sea with external forces held over each step.

    Each step is one matrix-vector product on the work vector (d modes: heave and pitch, or sway,
    roll and yaw)
    v = [displacements (d), rates (d), (u or acceleration) (d), memory states]:
    before the step its slots 2d..3d hold the external force u_k, after it the accelerations at
    t + h, so v[:3d] are the motion outputs side by side.  The product
    carries x_{k+1} = Phi x_k + G0 u_k + w_k and a_{k+1} = A_a x_{k+1} + B_a (F_{k+1} + u_k);
    the wave part w_k = (G0 - G1) F_k + G1 F_{k+1} (first-order hold of the excitation) is known
    in advance and computed a block of steps at a time (:class:`~.waves.WaveSumsOnSteps`).

    ``excitation``: complex excitation per metre of amplitude of each wave component, (n_components,
    d), in place of the fit's head-sea table (seas from other headings, :func:`excitation_at_headings`).
    ``quadratic_damping``: (d,) coefficients of a damping force -B2 q'|q'| (the viscous roll damping's
    eddy part), added to the external force from the rates at the start of each step (explicit).
    """

    def __init__(self, model: CumminsModel, waves: WaveComponents, excitation=None, quadratic_damping=None):
        self.model = model
        self.waves = waves
        self.speed = model.speed
        n = model.n_states
        d = self._d = model.n_dofs
        self._OUT = 3 * d
        # excitation forces and the elevation at the origin: Re sum c_i (...) e^{i w_e t}, ramped
        eta = waves.complex_amplitudes(0.0)
        table = model.excitation_coefficients(waves.omega) if excitation is None else np.asarray(excitation)
        coefficients = np.column_stack([eta[:, None] * table, eta])
        self._sums = WaveSumsOnSteps(waves.encounter_frequency(model.speed), coefficients, waves.ramp)
        self._x_slots = np.r_[0:2 * d, 3 * d:n + d]  # where the state x sits in v
        self._u_slots = np.arange(2 * d, 3 * d)
        A, B = model.continuous()
        self._acc_rows, self._acc_input = A[d:2 * d].copy(), B[d:2 * d].copy()
        self._quadratic = None
        if quadratic_damping is not None and np.any(np.asarray(quadratic_damping) != 0):
            self._quadratic = np.asarray(quadratic_damping, dtype=float)
            self._quadratic_terms = [(i, float(b)) for i, b in enumerate(self._quadratic) if b != 0.0]
        self._v = np.zeros(n + d)
        self._v_next = np.zeros(n + d)
        self.time = 0.0
        self.wave_elevation_now = 0.0  # at self.time [m]
        self._dt = None
        self._block = None

    @property
    def state(self):
        """x = [displacements, rates, memory states] at ``time`` (a copy)."""
        return self._v[self._x_slots]

    def excitation_force(self, t):
        """Wave excitation (heave force [N], pitch moment [N m], or the lateral modes') at time t [s], ramped."""
        return self._sums.at(t)[:self._d]

    def wave_elevation(self, t):
        """Incident elevation at the origin [m] at time t [s], ramped."""
        return float(self._sums.at(t)[self._d])

    def set_initial(self, heave=0.0, pitch=0.0, heave_rate=0.0, pitch_rate=0.0, external_force=(0.0, 0.0)):
        """Initial state of a heave-pitch hull (see :meth:`set_initial_state` for any modes)."""
        self.set_initial_state((heave, pitch), (heave_rate, pitch_rate), external_force)

    def set_initial_state(self, displacement, rate=None, external_force=None):
        d = self._d
        x = np.zeros(self.model.n_states)
        x[:d] = displacement
        x[d:2 * d] = (0.0,) * d if rate is None else rate
        self._v[self._x_slots] = x
        f = self.excitation_force(self.time) + np.asarray((0.0,) * d if external_force is None else external_force,
                                                          dtype=float)
        if self._quadratic is not None:
            f = f - self._quadratic * x[d:2 * d] * np.abs(x[d:2 * d])
        self._v[self._u_slots] = self._acc_rows @ x + self._acc_input @ f
        self.wave_elevation_now = self.wave_elevation(self.time)

    def _discretise(self, dt):
        """The step matrix S (v_{k+1} = S v_k + wave part) and the wave-part map, for step dt."""
        phi, g0, g1 = self.model.discretise(dt)
        xs, us = self._x_slots, self._u_slots
        ra, rb = self._acc_rows, self._acc_input
        s = np.zeros((xs.size + us.size, xs.size + us.size))
        s[np.ix_(xs, xs)] = phi
        s[np.ix_(xs, us)] = g0
        s[np.ix_(us, xs)] = ra @ phi
        s[np.ix_(us, us)] = ra @ g0 + rb
        self._step_matrix = s
        self._g0_minus_g1, self._g1 = g0 - g1, g1
        self._dt = dt
        self._block = None

    def _wave_parts(self, sums):
        """(wave part rows, elevation at each step's end) from the sums at consecutive step times (rows)."""
        d = self._d
        f, eta = sums[:, :d], sums[:, d]
        wx = f[:-1] @ self._g0_minus_g1.T + f[1:] @ self._g1.T
        w = np.zeros((wx.shape[0], self._v.size))
        w[:, self._x_slots] = wx
        w[:, self._u_slots] = wx @ self._acc_rows.T + f[1:] @ self._acc_input.T
        return w, eta[1:].tolist()

    def step(self, t, dt, external_force):
        """Advance from t to t + dt with the external force (one value per mode) held."""
        w, eta = self._wave_part(t, dt)
        v, out = self._v, self._v_next
        d = self._d
        if d == 2:
            v[4] = external_force[0]
            v[5] = external_force[1]
        else:
            for i in range(d):
                v[2 * d + i] = external_force[i]
        if self._quadratic is not None:
            for i, b in self._quadratic_terms:  # -B2 q'|q'| from the rates at the start of the step
                r = v[d + i]
                v[2 * d + i] -= b * r * abs(r)
        np.dot(self._step_matrix, v, out=out)
        out += w
        self._v, self._v_next = out, v
        self.time = t + dt
        self.wave_elevation_now = eta

    def motions(self):
        """[displacements, rates, accelerations] at ``time`` (floats): heave, pitch, their rates and
        accelerations for the heave-pitch hull."""
        return self._v[:self._OUT].tolist()

    def accelerations(self):
        """Accelerations at ``time`` [m/s2, rad/s2]."""
        d = self._d
        return self._v[2 * d:3 * d].copy()

    def snapshot(self):
        """Everything that determines the next steps, as JSON-ready data (floats round-trip exactly).

        The wave sums on the step grid depend only on the step index and the grid's step.
        """
        return {"v": self._v.tolist(), "t": self.time, "eta": self.wave_elevation_now, "waves": self._sums.snapshot()}

    def restore(self, snap):
        self._v = np.array(snap["v"], dtype=float)
        self._v_next = np.zeros_like(self._v)
        self.time = float(snap["t"])
        self.wave_elevation_now = float(snap["eta"])
        self._sums.restore(snap.get("waves"))
        self._block = None


class TwoPlaneHull(_OnWaveGrid):
    """The heave-pitch and the sway-roll-yaw :class:`TimeDomainHull` of one ship stepped as one unit.

    The hull's port-starboard symmetry uncouples the planes, so each keeps its own step matrix; what they
    share is per step, not physics: one lookup on the wave grid (one :class:`~.waves.WaveSumsOnSteps`
    holding both planes' sums as groups), one wave-part row, one state vector v = [v_vertical, v_lateral]
    and one add.  Each plane's product is the same BLAS call on the same numbers as when it steps alone,
    so heave and pitch are bit for bit those of the heave-pitch hull alone (head seas, tested).

    Built from the two planes after their initial states are set; they are not stepped on their own after.
    """

    def __init__(self, vertical: TimeDomainHull, lateral: TimeDomainHull):
        if vertical.speed != lateral.speed or vertical.waves is not lateral.waves:
            raise ValueError("the two planes of a hull must have the same speed and the same sea")
        if vertical._quadratic is not None:
            raise ValueError("the heave-pitch plane has a quadratic damping: TwoPlaneHull steps only the lateral "
                             "plane's (the roll eddy damping)")
        self.vertical, self.lateral = vertical, lateral
        self.speed = vertical.speed
        self._nv = vertical._v.size
        self._dv, self._dl = vertical._d, lateral._d
        # groups: each plane's (forces, elevation at the origin), as each computes them alone (the lateral
        # elevation column repeats the vertical's; dropping it would change the lateral sums' rounding)
        s_v, s_l = vertical._sums, lateral._sums
        self._sums = WaveSumsOnSteps.of_groups(s_v.omega_e, [s_v.coefficients, s_l.coefficients], s_v.ramp,
                                               s_v.block_length)
        self._v = np.concatenate([vertical._v, lateral._v])
        self._v_next = np.zeros_like(self._v)
        self._out_idx = np.r_[0:3 * self._dv, self._nv:self._nv + 3 * self._dl]
        self._quadratic_terms = [(self._nv + self._dl + i, self._nv + 2 * self._dl + i, b)
                                 for i, b in (lateral._quadratic_terms if lateral._quadratic is not None else ())]
        self.time = vertical.time
        self.wave_elevation_now = vertical.wave_elevation_now
        self._dt = None
        self._block = None

    def _discretise(self, dt):
        for plane in (self.vertical, self.lateral):
            plane._discretise(dt)
        self._s_v, self._s_l = self.vertical._step_matrix, self.lateral._step_matrix
        self._dt = dt
        self._block = None

    def _wave_parts(self, sums):
        dv, nv = self._dv, self._nv
        w_v, eta = self.vertical._wave_parts(sums[:, :dv + 1])
        w_l, _ = self.lateral._wave_parts(sums[:, dv + 1:])
        w = np.empty((w_v.shape[0], self._v.size))
        w[:, :nv], w[:, nv:] = w_v, w_l
        return w, eta

    def step(self, t, dt, external_force):
        """Advance from t to t + dt with the external forces held: (heave, pitch, sway, roll, yaw) [N, N m]."""
        w, eta = self._wave_part(t, dt)
        v, out, nv = self._v, self._v_next, self._nv
        dv, dl = self._dv, self._dl
        for i in range(dv):
            v[2 * dv + i] = external_force[i]
        for i in range(dl):
            v[nv + 2 * dl + i] = external_force[dv + i]
        for rate, force, b in self._quadratic_terms:  # -B2 q'|q'| from the rates at the start of the step
            r = v[rate]
            v[force] -= b * r * abs(r)
        np.dot(self._s_v, v[:nv], out=out[:nv])
        np.dot(self._s_l, v[nv:], out=out[nv:])
        out += w
        self._v, self._v_next = out, v
        self.time = t + dt
        self.wave_elevation_now = eta

    def motions(self):
        """[heave, pitch, their rates, their accelerations, sway, roll, yaw, their rates, their accelerations]
        at ``time`` (floats)."""
        return self._v.take(self._out_idx).tolist()

    def snapshot(self):
        nv = self._nv
        return {"v": self._v[:nv].tolist(), "t": self.time, "eta": self.wave_elevation_now,
                "waves": self._sums.snapshot(), "lateral": {"v": self._v[nv:].tolist()}}

    def restore(self, snap):
        self._v = np.array(snap["v"] + snap["lateral"]["v"], dtype=float)
        self._v_next = np.zeros_like(self._v)
        self.time = float(snap["t"])
        self.wave_elevation_now = float(snap["eta"])
        self._sums.restore(snap.get("waves"))
        self._block = None


#: lateral modes that change sign under the port-starboard mirror (heading beta -> 360 - beta)
_ODD_UNDER_MIRROR = ("Sway", "Roll", "Yaw")


def excitation_at_headings(table: dict, omega, heading_deg, dofs):
    """Complex excitation per metre of amplitude (e^{+iwt}) of wave components at frequencies ``omega``
    from headings ``heading_deg`` (one value, or one per component), for modes ``dofs``, from a stored
    table {"omega", "headings_deg" (0..180), "dofs", "re", "im" (headings x omega x dofs)}.

    Linear in frequency (the first value below the table, zero above it, as the head-sea fits) and linear
    in heading between stored headings; headings above 180 deg are the port-starboard mirror (sway, roll
    and yaw change sign).  numpy only (embedded in the Hull FMU).
    """
    w = np.asarray(table["omega"], dtype=float)
    stored = np.asarray(table["headings_deg"], dtype=float)
    names = list(table["dofs"])
    values = np.asarray(table["re"], dtype=float) + 1j * np.asarray(table["im"], dtype=float)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    h = np.mod(np.broadcast_to(np.asarray(heading_deg, dtype=float), omega.shape), 360.0)
    mirrored = h > 180.0
    h = np.where(mirrored, 360.0 - h, h)
    if h.min() < stored[0] - 1e-9 or h.max() > stored[-1] + 1e-9:
        raise ValueError(f"wave headings from {h.min():g} to {h.max():g} deg: outside the hull data set's "
                         f"{stored[0]:g} to {stored[-1]:g} deg")
    j = np.clip(np.searchsorted(stored, h, side="right") - 1, 0, max(stored.size - 2, 0))
    if stored.size > 1:
        lam = np.clip((h - stored[j]) / (stored[j + 1] - stored[j]), 0.0, 1.0)
    else:
        lam = np.zeros_like(h)
    out = np.zeros((omega.size, len(dofs)), dtype=complex)
    for m, name in enumerate(dofs):
        k = names.index(name)
        at = np.array([np.interp(omega, w, values[i, :, k].real) + 1j * np.interp(omega, w, values[i, :, k].imag)
                       for i in range(stored.size)])  # (headings, components)
        cols = np.arange(omega.size)
        lo = at[j, cols]
        hi = at[np.minimum(j + 1, stored.size - 1), cols]
        f = (1.0 - lam) * lo + lam * hi
        if name in _ODD_UNDER_MIRROR:
            f = np.where(mirrored, -f, f)
        out[:, m] = f
    out[omega > w[-1]] = 0.0
    return out
