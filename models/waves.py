"""Irregular seas from any heading: spectra, sea states and realisations.

One sea, one place: every unit that needs the waves (hull excitation, wing
inflow, plots, statistics) builds its :class:`WaveComponents` from the same
few parameters through :meth:`SeaState.components`, so they all see one sea.

Conventions (see :mod:`constants`): deep water; a component travels in the
direction beta (the wave heading, Capytaine's ``wave_direction``) measured
from +x toward +y (port): beta = 180 deg travels toward -x (head seas for a
ship advancing along +x), 90 deg toward +y (beam seas from starboard), 0 deg
with the ship (following seas).  In earth-fixed coordinates (X, Y)
    eta(X, Y, t) = sum_i a_i cos(w_i t - k_i (X cos beta + Y sin beta) + phi_i);
a ship-fixed point (x, y) sits at X = x + U t, so there
    eta(x, y, t) = sum_i a_i cos(w_e,i t - k_i (x cos beta + y sin beta) + phi_i),
    w_e = w - k U cos beta          (head seas: w + k U, beam seas: w).
In following seas w_e may be negative: the sums stay right as written (cos is
even), a frequency-domain use takes |w_e| and the conjugate amplitude.
Head seas keep the original head-sea expressions exactly (same numbers, bit
for bit); other headings take the general ones.

numpy only: embedded in the FMUs.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from .constants import GRAVITY

SPECTRA = ("jonswap", "pierson-moskowitz")

# JONSWAP peak-width parameters (Hasselmann et al. 1973)
SIGMA_BELOW_PEAK = 0.07
SIGMA_ABOVE_PEAK = 0.09


def deep_water_wavenumber(omega):
    """k = w^2 / g [rad/m]."""
    return np.asarray(omega, dtype=float) ** 2 / GRAVITY


def direction_cosines(heading_deg):
    """(cos beta, sin beta) of a wave heading [deg], exact (0, +-1) at multiples of 90 deg.

    Scalar or array.  Exact values keep beam seas free of a 6e-17 k U term and head seas on the
    head-sea expressions.
    """
    h = np.mod(np.asarray(heading_deg, dtype=float), 360.0)
    c, s = np.cos(np.radians(h)), np.sin(np.radians(h))
    quarter = np.isclose(np.mod(h, 90.0), 0.0, rtol=0.0, atol=1e-12)
    c = np.where(quarter, np.round(c), c)
    s = np.where(quarter, np.round(s), s)
    if c.ndim == 0:
        return float(c), float(s)
    return c, s


def check_heading(name, value):
    """A wave heading [deg] as a float in [0, 360); one clear error otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: expected a wave heading in degrees (180 head seas, 90 beam seas from"
                         " starboard, 0 following seas)")
    return float(value) % 360.0


def encounter_frequency(omega, speed, heading_deg=180.0):
    """Encounter frequency w_e = w - k U cos(beta) [rad/s]; head seas beta = 180 deg give w + kU."""
    omega = np.asarray(omega, dtype=float)
    return omega - deep_water_wavenumber(omega) * speed * direction_cosines(heading_deg)[0]


def wave_frequency_from_encounter(omega_e, speed):
    """Inverse of :func:`encounter_frequency` in head seas (unique since w_e grows with w)."""
    omega_e = np.asarray(omega_e, dtype=float)
    if speed == 0.0:
        return omega_e
    # k U = w^2 U/g ; solve (U/g) w^2 + w - w_e = 0 for the positive root
    a = speed / GRAVITY
    return (-1.0 + np.sqrt(1.0 + 4.0 * a * omega_e)) / (2.0 * a)


def _check_positive(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: expected a finite number > 0")


def _spectrum_shape(kind, omega, tp, gamma):
    """Unnormalised one-sided spectral shape in w [arbitrary units]."""
    omega = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        base = omega ** -5.0 * np.exp(-1.25 * (wp / omega) ** 4)
        if kind == "jonswap" and gamma != 1.0:
            sigma = np.where(omega <= wp, SIGMA_BELOW_PEAK, SIGMA_ABOVE_PEAK)
            r = np.exp(-((omega - wp) ** 2) / (2.0 * sigma**2 * wp**2))
            base = base * gamma**r
    return np.where(omega > 0, np.nan_to_num(base), 0.0)


@dataclass(frozen=True)
class WaveSpectrum:
    """A one-sided wave spectrum S(w) [m^2 s/rad].

    kind: 'jonswap' (peak enhancement ``gamma``, sigma = 0.07 / 0.09) or
    'pierson-moskowitz' (ITTC two-parameter / Bretschneider form with peak
    period Tp; equal to JONSWAP with gamma = 1).  The level is normalised
    numerically so that 4 sqrt(m0) = Hs: the closed-form JONSWAP factor
    (1 - 0.287 ln gamma) is only approximate.
    """

    kind: str = "jonswap"
    significant_wave_height: float = 5.0  # Hs [m]
    peak_period: float = 11.0  # Tp [s]
    gamma: float = 3.3

    def __post_init__(self):
        if self.kind not in SPECTRA:
            raise ValueError(f"spectrum = {self.kind!r}: expected one of {', '.join(SPECTRA)}")
        _check_positive("significant_wave_height", self.significant_wave_height)
        _check_positive("peak_period", self.peak_period)
        if self.kind == "jonswap" and not (1.0 <= self.gamma <= 10.0):
            raise ValueError(f"gamma = {self.gamma!r}: expected a peak enhancement factor between 1 and 10")
        # numerical normalisation on a fine grid covering all the energy
        wp = self.peak_frequency
        grid = np.linspace(0.2 * wp, 20.0 * wp, 20001)
        shape = _spectrum_shape(self.kind, grid, self.peak_period, self._gamma)
        m0_shape = np.trapezoid(shape, grid)
        object.__setattr__(self, "_level", (self.significant_wave_height**2 / 16.0) / m0_shape)

    @property
    def _gamma(self):
        return self.gamma if self.kind == "jonswap" else 1.0

    @property
    def peak_frequency(self):
        """w_p = 2 pi / Tp [rad/s]."""
        return 2.0 * math.pi / self.peak_period

    def density(self, omega):
        """S(w) [m^2 s/rad] at wave frequencies ``omega`` [rad/s]."""
        return self._level * _spectrum_shape(self.kind, omega, self.peak_period, self._gamma)


@dataclass(frozen=True)
class WaveComponents:
    """A finite sum of regular components: the one realisation of a sea.

    Arrays of equal length: absolute frequency ``omega`` [rad/s], amplitude
    [m], phase [rad], bin width ``delta_omega`` [rad/s] (zero for regular
    waves).  ``ramp_duration`` [s]: a cosine ramp 0 -> 1 on every wave
    quantity over the first seconds avoids start-up transients.
    ``heading_deg``: the wave heading beta [deg] (180 head seas, 90 beam seas,
    0 following; module docstring), one value (long-crested) or one per
    component (short-crested).
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    delta_omega: np.ndarray
    ramp_duration: float = 0.0
    heading_deg: float | np.ndarray = 180.0
    wavenumber: np.ndarray = field(init=False)

    def __post_init__(self):
        for name in ("omega", "amplitude", "phase", "delta_omega"):
            object.__setattr__(self, name, np.atleast_1d(np.asarray(getattr(self, name), dtype=float)))
        n = self.omega.size
        if not all(getattr(self, a).size == n for a in ("amplitude", "phase", "delta_omega")):
            raise ValueError("omega, amplitude, phase and delta_omega must have the same length")
        if np.any(self.omega <= 0):
            raise ValueError("wave frequencies must be > 0")
        if self.ramp_duration < 0:
            raise ValueError(f"ramp_duration = {self.ramp_duration!r}: expected >= 0 s")
        object.__setattr__(self, "wavenumber", deep_water_wavenumber(self.omega))
        if np.ndim(self.heading_deg) == 0:
            heading = check_heading("heading_deg", float(self.heading_deg))
        else:
            heading = np.mod(np.asarray(self.heading_deg, dtype=float), 360.0)
            if heading.shape != (n,) or not np.all(np.isfinite(heading)):
                raise ValueError(f"heading_deg: expected one finite heading or {n} (one per component), "
                                 f"got shape {heading.shape}")
        object.__setattr__(self, "heading_deg", heading)
        # head seas keep the head-sea expressions (the numbers of every existing scenario, bit for bit)
        object.__setattr__(self, "_head_seas", np.ndim(heading) == 0 and heading == 180.0)
        object.__setattr__(self, "_direction", direction_cosines(heading))

    def __len__(self):
        return self.omega.size

    @property
    def long_crested(self):
        return np.ndim(self.heading_deg) == 0

    def encounter_frequency(self, speed):
        """w_e,i = w_i - k_i U cos(beta_i) [rad/s] (head seas: w_i + k_i U; may be < 0 in following seas)."""
        if self._head_seas:
            return self.omega + self.wavenumber * speed
        return self.omega - self.wavenumber * speed * self._direction[0]

    def ramp(self, t):
        """Cosine ramp factor in [0, 1] at time(s) t [s]."""
        if isinstance(t, float):  # the per-step path of the FMUs: no array work
            if t >= self.ramp_duration:
                return 1.0
            return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / self.ramp_duration))
        t = np.asarray(t, dtype=float)
        if self.ramp_duration <= 0:
            return np.ones_like(t)
        s = np.clip(t / self.ramp_duration, 0.0, 1.0)
        return 0.5 * (1.0 - np.cos(math.pi * s))

    def complex_amplitudes(self, x=0.0, y=0.0):
        """c_i such that eta(x, y, t) = Re sum_i c_i exp(i w_e,i t) at ship-fixed (x, y) [m] (e^{+iwt})."""
        if self._head_seas:
            return self.amplitude * np.exp(1j * (self.wavenumber * float(x) + self.phase))
        cos_b, sin_b = self._direction
        return self.amplitude * np.exp(1j * (self.phase - self.wavenumber * (float(x) * cos_b + float(y) * sin_b)))

    def velocity_coefficients(self, x=0.0, y=0.0, z=0.0):
        """Complex amplitudes (u, v, w) of the incident orbital velocity at ship-fixed (x, y, z), z <= 0 [m/s per
        component, e^{+i w_e t}]: arrays (n,) each.

        Deep-water potential of each component: the velocity is w a e^{kz} along the direction of travel
        (cos beta, sin beta) in phase with the elevation above the point, and vertically the earth-frame
        time derivative of that elevation (i w c e^{kz}); the absolute frequency w sets the amplitudes, the
        encounter frequency the phase advance at a ship-fixed point.  The axes only translate, so these are
        the velocities in ship axes too.
        """
        if np.any(np.asarray(z) > 0):
            raise ValueError(f"z = {z!r}: the orbital velocity is defined below the calm waterline (z <= 0)")
        c = self.complex_amplitudes(x, y)
        horizontal = c * (self.omega * np.exp(self.wavenumber * z))
        cos_b, sin_b = self._direction
        return horizontal * cos_b, horizontal * sin_b, c * (1j * self.omega * np.exp(self.wavenumber * z))

    def _sum(self, t, c, speed):
        t = np.asarray(t, dtype=float)
        return np.real(np.exp(1j * t[..., None] * self.encounter_frequency(speed)) @ c)

    def elevation(self, t, x=0.0, speed=0.0, ramped=True, y=0.0):
        """Incident wave elevation [m] at ship-fixed (x, y) [m] and time(s) t [s]."""
        eta = self._sum(t, self.complex_amplitudes(x, y), speed)
        return eta * self.ramp(t) if ramped else eta

    def vertical_velocity(self, t, x=0.0, z=0.0, speed=0.0, ramped=True, y=0.0):
        """Incident vertical orbital velocity [m/s] at ship-fixed (x, y, z), z <= 0.

        Component by component the earth-frame time derivative of the
        elevation above the point times e^{kz}: amplitude w a e^{kz} with the
        absolute frequency w, phase advancing at the encounter frequency.
        """
        if np.any(np.asarray(z) > 0):
            raise ValueError(f"z = {z!r}: the orbital velocity is defined below the calm waterline (z <= 0)")
        c = self.complex_amplitudes(x, y) * (1j * self.omega * np.exp(self.wavenumber * z))
        w = self._sum(t, c, speed)
        return w * self.ramp(t) if ramped else w

    def orbital_velocity(self, t, x=0.0, y=0.0, z=0.0, speed=0.0, ramped=True):
        """Incident orbital velocity (u, v, w) [m/s] at ship-fixed (x, y, z), z <= 0, time(s) t [s]:
        u forward, v to port (the transverse velocity a vertical foil sees), w up."""
        out = tuple(self._sum(t, c, speed) for c in self.velocity_coefficients(x, y, z))
        return tuple(q * self.ramp(t) for q in out) if ramped else out

    def transverse_velocity(self, t, x=0.0, y=0.0, z=0.0, speed=0.0, ramped=True):
        """Incident transverse (+y, to port) orbital velocity [m/s] at ship-fixed (x, y, z), z <= 0."""
        v = self._sum(t, self.velocity_coefficients(x, y, z)[1], speed)
        return v * self.ramp(t) if ramped else v

    def probe(self, x=0.0, z=0.0, speed=0.0, y=0.0):
        """A :class:`WaveProbe` at ship-fixed (x, y, z) for fast per-step evaluation."""
        return WaveProbe(self, x, z, speed, y)

    def spectral_moment(self, order, speed=None):
        """Discrete spectral moment m_n = sum_i a_i^2/2 w^n (w_e^n when ``speed`` is given)."""
        freq = self.omega if speed is None else self.encounter_frequency(speed)
        return float(np.sum(0.5 * self.amplitude**2 * freq**order))

    def repeat_period(self):
        """Time after which the realisation repeats exactly [s]; inf when the frequencies are incommensurate.

        A grid of multiples of dw repeats after 2 pi / dw (and an equally
        spaced grid with an offset repeats its envelope after the same time).
        """
        if self.omega.size < 2:
            return 2 * math.pi / self.omega[0]
        d = np.min(np.diff(np.sort(self.omega)))
        ratio = self.omega / d
        if np.allclose(ratio, np.round(ratio), rtol=0, atol=1e-9 * ratio.max()):
            return 2 * math.pi / d
        return math.inf


class WaveSumsOnSteps:
    """Ramped wave sums s_j(t) = r(t) Re sum_i c_ij exp(i w_e,i t) for the per-step use of the FMUs.

    A co-simulation asks for them at t = k h, k = 0, 1, 2, ...  There they are computed
    ``block`` steps at a time as one matrix product, with the phasor steps
    exp(i w_e m h), m = 0..block, evaluated once per step size h and each block starting from
    the exact phasors exp(i w_e t_b): exact to rounding, nothing accumulates over a long run,
    and a fraction of a microsecond per step instead of one exp() or rotation per component.
    The sums at k h depend only on k and h (block k // block), so a run restored from a saved
    state repeats the same numbers bit for bit once h is restored (:meth:`snapshot`).  A time off
    the grid is evaluated directly.

    coefficients: complex (n_components, m); ramp: the realisation's ramp factor r(t).
    :meth:`of_groups` makes one from several such arrays.
    """

    def __init__(self, omega_e, coefficients, ramp, block=256):
        self.omega_e = np.asarray(omega_e, dtype=float)
        self._groups = [np.asarray(coefficients, dtype=complex).reshape(self.omega_e.size, -1)]
        self.coefficients = self._groups[0]
        self.ramp = ramp
        self.block_length = int(block)
        self._step = None  # the grid's step h [s]
        self._phasor_steps = None
        self._block_key = None
        self._block = None

    @classmethod
    def of_groups(cls, omega_e, groups, ramp, block=256):
        """The sums of several coefficient arrays side by side, each group's computed by its own product: one
        grid lookup per step for several users (the hull's two planes), and each group's values the same
        floating-point operations as a :class:`WaveSumsOnSteps` of that group alone."""
        sums = cls(omega_e, groups[0], ramp, block)
        sums._groups = [np.asarray(c, dtype=complex).reshape(sums.omega_e.size, -1) for c in groups]
        sums.coefficients = np.hstack(sums._groups)
        return sums

    def at(self, t):
        """The m sums at time t [s] (direct evaluation)."""
        t = float(t)
        e = np.exp(1j * self.omega_e * t)
        if len(self._groups) == 1:
            return np.real(e @ self.coefficients) * self.ramp(t)
        return np.concatenate([np.real(e @ c) for c in self._groups]) * self.ramp(t)

    def grid_step(self, step):
        """The grid's step h for a step the master passes: the first one seen, for as long as later ones
        are within a nanosecond of it.  Masters that count integer nanoseconds (libcosim) pass steps
        as differences of large doubles, 0.05 +- 2e-12 s after three hours: one grid (and one
        discretisation of the hull), not a new one every step."""
        if self._step is None or abs(step - self._step) > 1e-9:
            self._step = float(step)
            m = np.arange(self.block_length + 1) * self._step
            self._phasor_steps = np.exp(1j * m[:, None] * self.omega_e[None, :])
            self._block_key = None
        return self._step

    def on_grid(self, t, step):
        """(block, m) with the sums at t in row m of ``block`` (the next step's in row m + 1) when t is
        on the grid k h (to 1e-9 s: the master passes k h or an accumulated sum); None otherwise.

        ``block`` is the same array object for every step of one block, a new one for the next.
        """
        if step <= 0:
            return None
        h = self.grid_step(step)
        k = round(t / h)
        if k < 0 or abs(t - k * h) > 1e-9 * max(1.0, abs(t)):
            return None
        b, m = divmod(k, self.block_length)
        if self._block_key != b:
            self._block = self._sums_of_block(b)
            self._block_key = b
        return self._block, m

    def _sums_of_block(self, b):
        """The sums at (b block + m) h, m = 0..block: array (block + 1, m) (the last row starts block b + 1)."""
        t_b = b * self.block_length * self._step
        times = t_b + np.arange(self.block_length + 1) * self._step
        ramp = np.asarray(self.ramp(times))[:, None]
        phasors = np.exp(1j * self.omega_e * t_b)[:, None]
        if len(self._groups) == 1:
            return np.real(self._phasor_steps @ (phasors * self.coefficients)) * ramp
        return np.hstack([np.real(self._phasor_steps @ (phasors * c)) * ramp for c in self._groups])

    def snapshot(self):
        return {"step": self._step}

    def restore(self, snap):
        step = (snap or {}).get("step")
        self._step = None
        if step is not None:
            self.grid_step(step)


class WaveProbe:
    """Elevation and vertical orbital velocity at one ship-fixed point, phasors computed once.

    The same sums as :meth:`WaveComponents.elevation` and
    :meth:`WaveComponents.vertical_velocity`, for the FMUs' per-step use.
    """

    def __init__(self, components: WaveComponents, x=0.0, z=0.0, speed=0.0, y=0.0):
        if z > 0:
            raise ValueError(f"z = {z!r}: the probe must be at or below the calm waterline")
        self.components = components
        self.omega_e = components.encounter_frequency(speed)
        c = components.complex_amplitudes(x, y)
        self._eta = c
        self._w = c * (1j * components.omega * np.exp(components.wavenumber * z))
        self._w_sums = WaveSumsOnSteps(self.omega_e, self._w, components.ramp)
        self._w_series = _SeriesOnSteps(self._w_sums)
        # the elevation's sums, made on first use (a product of their own: the velocity's values do not
        # depend on whether the elevation is asked for)
        self._eta_series = None
        # the transverse velocity (a vertical foil's inflow) has its own sums: the vertical path stays as it was
        self._v_series = _SeriesOnSteps(WaveSumsOnSteps(self.omega_e, components.velocity_coefficients(x, y, z)[1],
                                                        components.ramp))

    def snapshot(self):
        """What the next values depend on beyond the time (JSON-ready)."""
        return self._w_sums.snapshot()

    def restore(self, snap):
        for series in (self._w_series, self._eta_series, self._v_series):
            if series is not None:
                series.restore(snap)

    def transverse_velocity(self, t, step=0.0):
        """Transverse (+y) orbital velocity at the point [m/s] at time t [s], ramped (a vertical foil's per-step
        need); ``step`` as in :meth:`vertical_velocity`."""
        return self._v_series.value(t, step)

    def values(self, t):
        """(elevation above the point [m], vertical velocity at the point [m/s]) at time t [s], ramped."""
        e = np.exp(1j * self.omega_e * t)
        r = self.components.ramp(float(t))
        return float(np.real(e @ self._eta)) * r, float(np.real(e @ self._w)) * r

    def vertical_velocity(self, t, step=0.0):
        """Vertical orbital velocity at the point [m/s] at time t [s], ramped (the wing's per-step need).

        ``step``: the macro step h when t is on the grid k h (values a block of steps at a time,
        see :class:`WaveSumsOnSteps`); 0 evaluates directly.
        """
        return self._w_series.value(t, step)

    def elevation(self, t, step=0.0):
        """Incident wave elevation above the point [m] at time t [s], ramped (as :meth:`vertical_velocity`)."""
        if self._eta_series is None:
            self._eta_series = _SeriesOnSteps(WaveSumsOnSteps(self.omega_e, self._eta, self.components.ramp))
        return self._eta_series.value(t, step)


class _SeriesOnSteps:
    """The first sum of a :class:`WaveSumsOnSteps` as floats, one block's values kept as a list."""

    def __init__(self, sums):
        self.sums = sums
        self._block = None
        self._values = None

    def restore(self, snap):
        self.sums.restore(snap)
        self._block = None

    def value(self, t, step):
        found = self.sums.on_grid(t, step)
        if found is None:
            return float(self.sums.at(t)[0])
        block, m = found
        if block is not self._block:
            self._block, self._values = block, block[:, 0].tolist()
        return self._values[m]


@dataclass(frozen=True)
class SeaState:
    """An irregular sea from one heading: a spectrum and how it is discretised.

    The realisation is fully determined by (spectrum, Hs, Tp, gamma,
    n_components, seed, cut-offs): frequencies are jittered inside equal bins
    between ``omega_min_factor`` and ``omega_max_factor`` times the peak
    frequency, so the record does not repeat; amplitudes are
    a_i = sqrt(2 S(w_i) dw) rescaled so that 4 sqrt(m0) = Hs exactly on the
    discrete grid; phases are uniform in [0, 2 pi) from ``seed``.
    The upper cut-off default (5 w_p) is well above the peak because the
    wing's inflow spectrum weights S(w) by w_e^2.

    ``heading_deg``: the mean wave heading beta (180 head seas, the default).
    ``spreading_s``: None for a long-crested sea; s > 0 spreads the energy as
    D(theta) ~ cos^{2s}((theta - beta)/2) over |theta - beta| < 180 deg (the
    cosine-2s spreading of Longuet-Higgins et al. 1963) by giving each
    frequency component its own direction, drawn from D with a random stream
    of its own (``[seed, 2]``): the frequencies, amplitudes and phases are
    those of the long-crested sea of the same seed, and no two components
    share a frequency (no phase locking, the record still does not repeat).
    """

    spectrum: WaveSpectrum = field(default_factory=WaveSpectrum)
    n_components: int = 200
    seed: int = 1
    ramp_duration: float = 20.0  # s
    omega_min_factor: float = 0.5
    omega_max_factor: float = 5.0
    heading_deg: float = 180.0
    spreading_s: float | None = None

    def __post_init__(self):
        if not isinstance(self.n_components, int) or self.n_components < 1:
            raise ValueError(f"n_components = {self.n_components!r}: expected an integer >= 1")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r}: expected an integer >= 0")
        if not (0 < self.omega_min_factor < 1 < self.omega_max_factor):
            raise ValueError(
                f"omega_min_factor = {self.omega_min_factor!r}, omega_max_factor = {self.omega_max_factor!r}:"
                " expected 0 < min < 1 < max (multiples of the peak frequency)")
        if self.ramp_duration < 0:
            raise ValueError(f"ramp_duration = {self.ramp_duration!r}: expected >= 0 s")
        object.__setattr__(self, "heading_deg", check_heading("heading_deg", self.heading_deg))
        if self.spreading_s is not None and not (isinstance(self.spreading_s, (int, float))
                                                 and math.isfinite(self.spreading_s) and self.spreading_s > 0):
            raise ValueError(f"spreading_s = {self.spreading_s!r}: expected None (long-crested) or a cos-2s "
                             "spreading exponent s > 0 (1 to 75 are usual; 75 is nearly long-crested)")

    @classmethod
    def from_parameters(cls, spectrum="jonswap", hs=5.0, tp=11.0, gamma=3.3, n_components=200, seed=1,
                        ramp_duration=20.0, omega_min_factor=0.5, omega_max_factor=5.0, heading_deg=180.0,
                        spreading_s=None):
        """The flat parameter list every unit receives (FMU parameters, scenario keys)."""
        return cls(WaveSpectrum(spectrum, float(hs), float(tp), float(gamma)), int(n_components), int(seed),
                   float(ramp_duration), float(omega_min_factor), float(omega_max_factor), float(heading_deg),
                   None if spreading_s is None else float(spreading_s))

    @property
    def omega_range(self):
        wp = self.spectrum.peak_frequency
        return self.omega_min_factor * wp, self.omega_max_factor * wp

    def components(self) -> WaveComponents:
        rng = np.random.default_rng(self.seed)
        lo, hi = self.omega_range
        n = self.n_components
        edges = np.linspace(lo, hi, n + 1)
        dw = np.diff(edges)
        omega = edges[:-1] + rng.uniform(0.0, 1.0, n) * dw
        phase = rng.uniform(0.0, 2.0 * math.pi, n)
        amplitude = np.sqrt(2.0 * self.spectrum.density(omega) * dw)
        m0_target = self.spectrum.significant_wave_height**2 / 16.0
        amplitude *= math.sqrt(m0_target / np.sum(0.5 * amplitude**2))
        if self.spreading_s is None:
            return WaveComponents(omega, amplitude, phase, dw, self.ramp_duration, self.heading_deg)
        spread = cos2s_directions(self.spreading_s, n, np.random.default_rng([self.seed, 2]))
        return WaveComponents(omega, amplitude, phase, dw, self.ramp_duration, self.heading_deg + spread)


def cos2s_spreading(theta, s):
    """Normalised directional spreading D(theta) = C cos^{2s}(theta/2), |theta| <= pi [1/rad] (integral 1)."""
    theta = np.asarray(theta, dtype=float)
    # C = Gamma(s + 1) / (2 sqrt(pi) Gamma(s + 1/2))
    c = math.exp(math.lgamma(s + 1.0) - math.lgamma(s + 0.5)) / (2.0 * math.sqrt(math.pi))
    return np.where(np.abs(theta) <= math.pi, c * np.abs(np.cos(0.5 * theta)) ** (2.0 * s), 0.0)


def cos2s_directions(s, n, rng):
    """n directions [deg] relative to the mean heading drawn from the cos-2s spreading (inverse CDF on a fine grid)."""
    theta = np.linspace(-math.pi, math.pi, 20001)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (cos2s_spreading(theta[1:], s) + cos2s_spreading(theta[:-1], s))
                                           * np.diff(theta))])
    cdf /= cdf[-1]
    return np.degrees(np.interp(rng.uniform(0.0, 1.0, n), cdf, theta))


@dataclass(frozen=True)
class RegularWave:
    """A regular wave of height H [m] and frequency w [rad/s] (or wavelength) from ``heading_deg`` (180: head)."""

    height: float
    omega: float
    phase: float = 0.0
    ramp_duration: float = 20.0
    heading_deg: float = 180.0

    def __post_init__(self):
        _check_positive("height", self.height)
        _check_positive("omega", self.omega)
        object.__setattr__(self, "heading_deg", check_heading("heading_deg", self.heading_deg))

    @classmethod
    def from_wavelength(cls, height, wavelength, phase=0.0, ramp_duration=20.0, heading_deg=180.0):
        _check_positive("wavelength", wavelength)
        return cls(height, math.sqrt(2 * math.pi * GRAVITY / wavelength), phase, ramp_duration, heading_deg)

    @property
    def wavelength(self):
        return 2 * math.pi * GRAVITY / self.omega**2

    def components(self) -> WaveComponents:
        return WaveComponents([self.omega], [self.height / 2.0], [self.phase], [0.0], self.ramp_duration,
                              self.heading_deg)
