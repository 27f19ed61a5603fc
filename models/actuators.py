"""The wing's pitch actuator: what it makes of the controller's command.

A hydraulic or electric rotary actuator follows its command with a lag, within its travel (an angle limit)
and its slew rate (a rate limit).  The model: a first-order lag of time constant tau,

    tau dtheta/dt = theta_command - theta,

stepped exactly for a command held over the step (theta(t + h) = theta_c + (theta(t) - theta_c) exp(-h/tau);
tau = 0: the actuator reaches the command within the step), then the step's change limited to
rate_max h and the angle to +-angle_max.  These limits are the actuator's own, whatever the controller
believes its limits to be: a controller tested against an actuator weaker than it assumes (the robustness
cases of the controller bench) sees its commands cut.

A stuck actuator (``stuck_from`` [s]) holds the angle it had then, whatever the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class PitchActuator:
    """angle_max [rad], rate_max [rad/s], time_constant [s] (0: no lag), stuck_from [s] (None: never)."""

    angle_max: float = math.radians(20.0)
    rate_max: float = math.radians(60.0)
    time_constant: float = 0.0
    stuck_from: float | None = None

    def __post_init__(self):
        for key in ("angle_max", "rate_max"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{key} = {value!r}: expected a finite value > 0")
        if not (math.isfinite(self.time_constant) and self.time_constant >= 0):
            raise ValueError(f"time_constant = {self.time_constant!r}: expected a finite value >= 0 [s]")
        self.theta = 0.0
        self.limited = False

    def start(self, theta_command):
        """At rest at the command it starts from (within its travel)."""
        self.theta = max(-self.angle_max, min(self.angle_max, theta_command))
        self.limited = self.theta != theta_command

    def step(self, time, step, theta_command):
        """The angle at ``time`` + ``step`` for the command held over the step; ``limited`` says whether a
        limit cut it."""
        if self.stuck_from is not None and time + step >= self.stuck_from - 1e-9 * step:
            self.limited = theta_command != self.theta
            return self.theta
        if self.time_constant > 0:
            target = theta_command + (self.theta - theta_command) * math.exp(-step / self.time_constant)
        else:
            target = theta_command
        change = max(-self.rate_max * step, min(self.rate_max * step, target - self.theta))
        theta = max(-self.angle_max, min(self.angle_max, self.theta + change))
        self.limited = theta != target
        self.theta = theta
        return theta
