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
from .waves import PhasorClock, WaveComponents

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
    """Steps the Cummins model in a given sea with external forces held over each step."""

    def __init__(self, model: CumminsModel, waves: WaveComponents):
        self.model = model
        self.waves = waves
        self.speed = model.speed
        self._omega_e = waves.encounter_frequency(model.speed)
        # excitation phasors relative to the elevation at the origin: F(t) = Re sum c_i F_i e^{i w_e t} * ramp
        self._exc = waves.complex_amplitudes(0.0)[:, None] * model.excitation_coefficients(waves.omega)
        self._eta = waves.complex_amplitudes(0.0)
        self.state = np.zeros(model.n_states)
        self.time = 0.0
        self._dt = None
        self._external = np.zeros(2)
        self._cache_t = None
        self._cache = None
        self._clock = PhasorClock(self._omega_e)

    def _wave_terms(self, t):
        """(excitation force (2,), elevation at the origin) at time t, one phasor evaluation, cached.

        The master passes k h for the start of step k, while the previous step ended at
        (k - 1) h + h: the same instant up to rounding, so the cache matches within 1e-9 s.
        """
        if self._cache_t is None or abs(t - self._cache_t) > 1e-9:
            e = self._clock.at(t)
            r = self.waves.ramp(float(t))
            self._cache = (np.real(e @ self._exc) * r, float(np.real(e @ self._eta)) * r)
            self._cache_t = t
        return self._cache

    def excitation_force(self, t):
        return self._wave_terms(t)[0]

    def wave_elevation(self, t):
        return self._wave_terms(t)[1]

    def set_initial(self, heave=0.0, pitch=0.0, heave_rate=0.0, pitch_rate=0.0):
        self.state[:] = 0.0
        self.state[:4] = (heave, pitch, heave_rate, pitch_rate)

    def step(self, t, dt, external_force):
        """Advance from t to t + dt with the external (heave force, pitch moment) held."""
        if self._dt is None or abs(dt - self._dt) > 1e-12 * max(dt, 1.0):
            self._phi, self._g0, self._g1 = self.model.discretise(dt)
            self._dt = dt
        f0 = self.excitation_force(t)
        f1 = self.excitation_force(t + dt)
        external = np.array(external_force, dtype=float)
        self.state = self._phi @ self.state + self._g0 @ (f0 + external) + self._g1 @ (f1 - f0)
        self.time = t + dt
        self._external = external
        return self.state

    def accelerations(self):
        return self.model.accelerations(self.state, self.excitation_force(self.time) + self._external)

    def snapshot(self):
        """Everything that determines the next steps, as JSON-ready data (floats round-trip exactly).

        The cached wave terms are included: they set the next step's start values bit for bit.
        """
        cache = None if self._cache_t is None else [self._cache_t, list(map(float, self._cache[0])), self._cache[1]]
        return {"x": self.state.tolist(), "t": self.time, "f": list(map(float, self._external)), "cache": cache,
                "clock": self._clock.snapshot()}

    def restore(self, snap):
        self.state = np.array(snap["x"], dtype=float)
        self.time = float(snap["t"])
        self._external = np.array(snap["f"], dtype=float)
        cache = snap.get("cache")
        if cache is None:
            self._cache_t, self._cache = None, None
        else:
            self._cache_t, self._cache = float(cache[0]), (np.array(cache[1], dtype=float), float(cache[2]))
        self._clock.restore(snap.get("clock"))
