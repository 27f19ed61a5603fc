"""Actuator FMU: the wing's pitch actuator between the controller and the wing (lag, angle and rate limits).

Thin: FMI variables <-> models.actuators.PitchActuator.  Reacts within the step (direct feedthrough): the
angle for t + dt from the command the master set for t + dt, held over the step.
"""

import math

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import actuators, fmu_support


class Actuator(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("The wing's pitch actuator: a first-order lag tau within its own angle and rate limits; "
                   "stuck from a time on.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("theta_max", "parameter", "the actuator's travel: limit on |theta|", "rad", math.radians(20.0), above=0.0)
        d("theta_rate_max", "parameter", "the actuator's slew rate: limit on |dtheta/dt|", "rad/s",
          math.radians(60.0), above=0.0)
        d("time_constant", "parameter", "first-order lag tau (0: none)", "s", 0.0, minimum=0.0)
        d("stuck_from", "parameter", "time from which the actuator holds its angle (negative: never)", "s", -1.0)
        d("theta_command", "input", "self-pitch the controller commands, nose up +", "rad", 0.0)
        d("theta", "output", "self-pitch the actuator gives the wing, nose up +", "rad", 0.0)
        d("limited", "output", "1 while a limit (or being stuck) cuts the command", "1", 0.0)
        self._actuator = None

    def _initialise(self):
        stuck = float(self.stuck_from)
        self._actuator = actuators.PitchActuator(float(self.theta_max), float(self.theta_rate_max),
                                                 float(self.time_constant), stuck if stuck >= 0 else None)
        self._actuator.start(float(self.theta_command))
        self.theta, self.limited = self._actuator.theta, float(self._actuator.limited)

    def _step(self, current_time, step_size):
        theta = self._actuator.step(current_time, step_size, float(self.theta_command))
        if not math.isfinite(theta):
            self.not_finite(("theta",), (theta,))
        self.theta, self.limited = theta, float(self._actuator.limited)

    def internal_state(self):
        return {"theta": self._actuator.theta, "limited": self._actuator.limited}

    def restore_internal_state(self, internal):
        if internal:
            self._actuator.theta = float(internal["theta"])
            self._actuator.limited = bool(internal["limited"])
