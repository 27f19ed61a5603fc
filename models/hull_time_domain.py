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

    State x = [heave, pitch, heave rate, pitch rate, memory states];
    input u = force on the hull (heave force [N], pitch moment about the rotation centre [N m]).
    """

    def __init__(self, fit: dict):
        self.speed = float(fit["speed_m_s"])
        self.hull = fit["hull"]
        self.mass = np.array(fit["mass_matrix"], dtype=float)
        self.added_mass_infinite = np.array(fit["added_mass_infinite"], dtype=float)
        self.restoring = np.array(fit["restoring"], dtype=float)
        entries = fit["entries"]
        names = ("Heave", "Pitch")
        self.speed_damping = np.array([[entries[f"{names[i]}-{names[j]}"]["damping"] for j in range(2)] for i in range(2)])
        self.speed_stiffness = np.array([[entries[f"{names[i]}-{names[j]}"]["stiffness"] for j in range(2)] for i in range(2)])
        ss = fit["memory_state_space"]
        n = len(ss["A"])
        self.memory_a = np.array(ss["A"], dtype=float).reshape(n, n)
        self.memory_b = np.array(ss["B"], dtype=float).reshape(n, 2)
        self.memory_c = np.array(ss["C"], dtype=float).reshape(2, n)
        self.excitation_omega = np.array(fit["excitation_omega"], dtype=float)
        self.excitation = np.array(fit["excitation_re"], dtype=float) + 1j * np.array(fit["excitation_im"], dtype=float)
        self.rotation_centre = tuple(fit.get("rotation_centre", (0.0, 0.0)))

    @property
    def n_states(self):
        return 4 + self.memory_a.shape[0]

    def inertia(self):
        return self.mass + self.added_mass_infinite

    def stiffness(self):
        return self.restoring + self.speed_stiffness

    def continuous(self):
        """(A, B) with x' = A x + B u."""
        n = self.memory_a.shape[0]
        minv = np.linalg.inv(self.inertia())
        A = np.zeros((4 + n, 4 + n))
        A[0:2, 2:4] = np.eye(2)
        A[2:4, 0:2] = -minv @ self.stiffness()
        A[2:4, 2:4] = -minv @ self.speed_damping
        if n:
            A[2:4, 4:] = -minv @ self.memory_c
            A[4:, 2:4] = self.memory_b
            A[4:, 4:] = self.memory_a
        B = np.zeros((4 + n, 2))
        B[2:4, :] = minv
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
        out = np.zeros((len(omega), 2), dtype=complex)
        for j in range(2):
            out[:, j] = np.interp(omega, w, self.excitation[:, j].real) + 1j * np.interp(omega, w, self.excitation[:, j].imag)
        out[np.asarray(omega) > w[-1]] = 0.0
        return out

    def accelerations(self, x, u):
        """Heave and pitch accelerations from the state and the force input: rows 2-3 of A x + B u."""
        if not hasattr(self, "_acc_rows"):
            A, B = self.continuous()
            self._acc_rows, self._acc_input = A[2:4].copy(), B[2:4].copy()
        return self._acc_rows @ x + self._acc_input @ u

    def raos(self, omega):
        """Complex RAOs (heave, pitch) of this time-domain model at wave frequencies omega (e^{+iwt})."""
        omega = np.asarray(omega, dtype=float)
        we = omega + omega**2 / GRAVITY * self.speed
        A, B = self.continuous()
        F = self.excitation_coefficients(omega)
        out = np.zeros((len(omega), 2), dtype=complex)
        for k, w in enumerate(we):
            x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B @ F[k])
            out[k] = x[:2]
        return out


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


class TimeDomainHull:
    """Steps the Cummins model in a given sea with external forces held over each step.

    Each step is one matrix-vector product on the work vector
    v = [heave, pitch, heave rate, pitch rate, (u or acceleration) x 2, memory states]:
    before the step its slots 4-5 hold the external force u_k, after it the heave and pitch
    accelerations at t + h, so v[:6] are the six motion outputs side by side.  The product
    carries x_{k+1} = Phi x_k + G0 u_k + w_k and a_{k+1} = A_a x_{k+1} + B_a (F_{k+1} + u_k);
    the wave part w_k = (G0 - G1) F_k + G1 F_{k+1} (first-order hold of the excitation) is known
    in advance and computed a block of steps at a time (:class:`~.waves.WaveSumsOnSteps`).
    """

    _OUT = 6  # heave, pitch, their rates, their accelerations: v[:6]

    def __init__(self, model: CumminsModel, waves: WaveComponents):
        self.model = model
        self.waves = waves
        self.speed = model.speed
        n = model.n_states
        # excitation heave force, pitch moment and the elevation at the origin: Re sum c_i (...) e^{i w_e t}, ramped
        eta = waves.complex_amplitudes(0.0)
        coefficients = np.column_stack([eta[:, None] * model.excitation_coefficients(waves.omega), eta])
        self._sums = WaveSumsOnSteps(waves.encounter_frequency(model.speed), coefficients, waves.ramp)
        self._x_slots = np.r_[0:4, 6:n + 2]  # where the state x sits in v
        A, B = model.continuous()
        self._acc_rows, self._acc_input = A[2:4].copy(), B[2:4].copy()
        self._v = np.zeros(n + 2)
        self._v_next = np.zeros(n + 2)
        self.time = 0.0
        self.wave_elevation_now = 0.0  # at self.time [m]
        self._dt = None
        self._block = None

    @property
    def state(self):
        """x = [heave, pitch, heave rate, pitch rate, memory states] at ``time`` (a copy)."""
        return self._v[self._x_slots]

    def excitation_force(self, t):
        """Wave excitation (heave force [N], pitch moment [N m]) at time t [s], ramped."""
        return self._sums.at(t)[:2]

    def wave_elevation(self, t):
        """Incident elevation at the origin [m] at time t [s], ramped."""
        return float(self._sums.at(t)[2])

    def set_initial(self, heave=0.0, pitch=0.0, heave_rate=0.0, pitch_rate=0.0, external_force=(0.0, 0.0)):
        x = np.zeros(self.model.n_states)
        x[:4] = (heave, pitch, heave_rate, pitch_rate)
        self._v[self._x_slots] = x
        f = self.excitation_force(self.time) + np.asarray(external_force, dtype=float)
        self._v[4:6] = self._acc_rows @ x + self._acc_input @ f
        self.wave_elevation_now = self.wave_elevation(self.time)

    def _discretise(self, dt):
        """The step matrix S (v_{k+1} = S v_k + wave part) and the wave-part map, for step dt."""
        phi, g0, g1 = self.model.discretise(dt)
        xs, us = self._x_slots, np.array([4, 5])
        ra, rb = self._acc_rows, self._acc_input
        s = np.zeros((xs.size + 2, xs.size + 2))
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
        f, eta = sums[:, :2], sums[:, 2]
        wx = f[:-1] @ self._g0_minus_g1.T + f[1:] @ self._g1.T
        w = np.zeros((wx.shape[0], self._v.size))
        w[:, self._x_slots] = wx
        w[:, 4:6] = wx @ self._acc_rows.T + f[1:] @ self._acc_input.T
        return w, eta[1:].tolist()

    def step(self, t, dt, external_force):
        """Advance from t to t + dt with the external (heave force [N], pitch moment [N m]) held."""
        sums = self._sums
        h = sums.grid_step(dt)
        if h != self._dt:
            self._discretise(h)
        found = sums.on_grid(t, dt)
        if found is None:
            w, eta = self._wave_parts(np.vstack([sums.at(t), sums.at(t + dt)]))
            w, eta = w[0], eta[0]
        else:
            block, m = found
            if block is not self._block:
                self._block_w, self._block_eta = self._wave_parts(block)
                self._block = block
            w, eta = self._block_w[m], self._block_eta[m]
        v, out = self._v, self._v_next
        v[4] = external_force[0]
        v[5] = external_force[1]
        np.dot(self._step_matrix, v, out=out)
        out += w
        self._v, self._v_next = out, v
        self.time = t + dt
        self.wave_elevation_now = eta

    def motions(self):
        """[heave, pitch, heave rate, pitch rate, heave acceleration, pitch acceleration] at ``time`` (floats)."""
        return self._v[:6].tolist()

    def accelerations(self):
        """Heave and pitch accelerations at ``time`` [m/s2, rad/s2]."""
        return self._v[4:6].copy()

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
