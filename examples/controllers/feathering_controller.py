import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class FeatheringController(Fmi2Slave):
    """The wing's self-pitch theta = w atan((dxi3/dt - arm dxi5/dt) / U), angle and rate limited."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.w, self.arm = 0.5, 15.264
        self.theta_max, self.theta_rate_max = math.radians(20.0), math.radians(60.0)
        self.heave_velocity = self.pitch_velocity = 0.0
        self.speed = 5.45
        self.theta = 0.0
        for name in ("w", "arm", "theta_max", "theta_rate_max"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        for name in ("heave_velocity", "pitch_velocity", "speed"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.register_variable(Real("theta", causality=Fmi2Causality.output))

    def command(self):
        theta = self.w * math.atan((self.heave_velocity - self.arm * self.pitch_velocity) / self.speed)
        return min(self.theta_max, max(-self.theta_max, theta))

    def exit_initialization_mode(self):
        self.theta = self.command()

    def do_step(self, current_time, step_size):
        step = self.theta_rate_max * step_size
        self.theta = min(self.theta + step, max(self.theta - step, self.command()))
        return True
