"""What a controller's sensors make of the true signals: noise, bias, delay, a dropped or a stuck channel.

A controller on a ship does not read the hull's motions; it reads sensors (an IMU's accelerometers and rate
gyros integrated, a heave estimate from them, a flow probe ahead of the wing).  This module models the
errors of such sensors, sampled once a macro step, so that a controller can be tested against them:

* **white noise**: independent Gaussian samples of standard deviation sigma each step;
* **coloured noise**: a first-order Gauss-Markov process of stationary standard deviation sigma and
  correlation time tau_c (the drift of an integrated rate, the slow error of a heave estimate), stepped
  exactly: n_{k+1} = a n_k + sigma sqrt(1 - a^2) w_k, a = exp(-h / tau_c), w_k standard normal
  (Maybeck 1979, *Stochastic models, estimation and control* vol. 1, sec. 4.11; the discretisation is exact
  for any step, so the noise's spectrum does not depend on the step);
* **bias**: a constant offset;
* **delay**: the reading of n steps before (a bus, a filter's group delay);
* **dropout**: from a time on, the channel reads 0 (a dead sensor whose driver reports zero);
* **stuck**: from a time on, the channel holds the value it had then (a frozen sensor).

Errors are applied in the order a sensor makes them: the true value is delayed, then biased and noised,
then a dropped or stuck channel overrides it.  The noise comes from numpy's PCG64 generator seeded by
``seed``: the same seed gives the same noise, and every channel's stream is its own (a channel's noise does
not change when another channel's settings do).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

#: the signals a controller reads, a sensor channel each: (signal, unit, what it is) -- the inputs of the
#: built-in controllers and the roles a foreign controller FMU maps (fmus/sensor_slave.py declares them)
CHANNELS = (("heave", "m", "hull heave, +z up"), ("pitch", "rad", "hull pitch, bow down +"),
            ("heave_velocity", "m/s", "heave rate"), ("pitch_velocity", "rad/s", "pitch rate"),
            ("wing_vertical_velocity", "m/s", "the wing's vertical velocity dz_w/dt"),
            ("roll", "rad", "hull roll, starboard down +"), ("roll_velocity", "rad/s", "roll rate"),
            ("sway_velocity", "m/s", "sway rate, to port +"), ("yaw_velocity", "rad/s", "yaw rate, bow to port +"))
CHANNEL_NAMES = tuple(c[0] for c in CHANNELS)


@dataclass(frozen=True)
class ChannelErrors:
    """The errors of one channel, in the channel's own unit (m, rad, m/s, rad/s ...)."""

    noise_std: float = 0.0
    correlation_time: float = 0.0  # [s]; 0: white noise
    bias: float = 0.0

    def __post_init__(self):
        for key in ("noise_std", "correlation_time"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} = {value!r}: expected a finite value >= 0")
        if not math.isfinite(self.bias):
            raise ValueError(f"bias = {self.bias!r}: expected a finite value")


@dataclass
class Sensor:
    """The sensors of a controller: one channel per signal, sampled every ``step`` seconds.

    channels: the signal names, in order; errors: {signal: ChannelErrors} (absent: a perfect channel);
    delay_steps: the reading of that many steps before (all channels); dropout / stuck: (signal, from time
    [s]) or None; seed: of the noise.
    """

    channels: tuple
    step: float
    errors: dict = field(default_factory=dict)
    delay_steps: int = 0
    dropout: tuple | None = None
    stuck: tuple | None = None
    seed: int = 0

    def __post_init__(self):
        self.channels = tuple(self.channels)
        unknown = set(self.errors) - set(self.channels)
        if unknown:
            raise ValueError(f"errors for {sorted(unknown)}: not channels of this sensor ({', '.join(self.channels)})")
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise ValueError(f"delay_steps = {self.delay_steps!r}: expected a whole number >= 0")
        for key in ("dropout", "stuck"):
            fault = getattr(self, key)
            if fault is not None and (fault[0] not in self.channels or not math.isfinite(fault[1])):
                raise ValueError(f"{key} = {fault!r}: expected (a channel of {', '.join(self.channels)}, a time [s])")
        errors = [self.errors.get(c, ChannelErrors()) for c in self.channels]
        self._std = np.array([e.noise_std for e in errors])
        self._bias = np.array([e.bias for e in errors])
        self._tau = [e.correlation_time for e in errors]
        self.retime(self.step)
        self.reset()

    def retime(self, step):
        """Sample every ``step`` seconds from now on (the noise's discretisation is exact for any step)."""
        if not (math.isfinite(step) and step > 0):
            raise ValueError(f"step = {step!r}: expected a finite value > 0 [s]")
        self.step = step
        # a = exp(-h / tau_c) per channel (0 for white noise: each sample new)
        self._decay = np.array([math.exp(-step / tau) if tau > 0 else 0.0 for tau in self._tau])
        self._drive = self._std * np.sqrt(1.0 - self._decay ** 2)

    def reset(self):
        """Back to the start: no history, the noise from its seed, nothing stuck."""
        # one stream per channel, spawned from the seed: a channel's noise is its own
        self._rngs = [np.random.Generator(np.random.PCG64(s))
                      for s in np.random.SeedSequence(int(self.seed)).spawn(len(self.channels))]
        self._noise = np.zeros(len(self.channels))
        self._started = False
        self._history = deque(maxlen=int(self.delay_steps) + 1)
        self._held = None

    def _draw(self):
        return np.array([rng.standard_normal() for rng in self._rngs])

    def measure(self, time, true_values):
        """The channels' readings at ``time`` [s] of the true values (in the channels' order); call once a
        step, in time order."""
        true_values = np.asarray(true_values, dtype=float)
        if not self._started:  # the noise starts stationary: its first sample has the full sigma
            self._noise = self._std * self._draw()
            self._started = True
        else:
            self._noise = self._decay * self._noise + self._drive * self._draw()
        self._history.append(true_values.copy())
        delayed = self._history[0]  # before n steps have passed: the first value (the sensor at rest)
        reading = delayed + self._bias + self._noise
        if self.dropout is not None and time >= self.dropout[1] - 1e-9 * self.step:
            reading[self.channels.index(self.dropout[0])] = 0.0
        if self.stuck is not None:
            i = self.channels.index(self.stuck[0])
            if time >= self.stuck[1] - 1e-9 * self.step:
                if self._held is None:
                    self._held = float(reading[i])
                reading[i] = self._held
        return reading

    # --- checkpoints ---------------------------------------------------------------------
    def state(self) -> dict:
        """Everything the next readings depend on, as plain data (JSON-able)."""
        return {"rngs": [rng.bit_generator.state for rng in self._rngs], "noise": self._noise.tolist(),
                "started": self._started, "history": [h.tolist() for h in self._history], "held": self._held}

    def restore(self, state: dict):
        for rng, s in zip(self._rngs, state["rngs"]):
            rng.bit_generator.state = s
        self._noise = np.array(state["noise"], dtype=float)
        self._started = bool(state["started"])
        self._history = deque((np.array(h, dtype=float) for h in state["history"]), maxlen=int(self.delay_steps) + 1)
        self._held = state["held"]
