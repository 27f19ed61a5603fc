"""A proportional pitch law on the wing's own vertical velocity, theta = k v_w, with the built-in controller's
angle and rate limits: a controller FMU for flapfoil (docs/controller_testing.md).

v_w (role wing_vertical_velocity, m/s, +up) is the Wing FMU's output: the master feeds it back from the wing's
previous step (the wing's velocity depends on theta, so the loop is broken there), one step of lag.  theta is
the wing's self-pitch relative to the hull, nose up +: k > 0 feathers the wing into its inflow, as the paper's
law theta = w atan(v_w / U) does (k = w / U = 0.092 s/m at w 0.5 and 10.6 kn).

Build: pythonfmu build -f proportional_controller.py   (writes ProportionalController.fmu)
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class ProportionalController(Fmi2Slave):
    """theta = k v_w, angle and rate limited."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 0.06
        self.theta_max, self.theta_rate_max = math.radians(20.0), math.radians(60.0)
        self.wing_vertical_velocity = 0.0
        self.theta = 0.0
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable,
                                    description="theta per unit wing vertical velocity [s/m]"))
        for name in ("theta_max", "theta_rate_max"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Real("wing_vertical_velocity", causality=Fmi2Causality.input,
                                    description="the wing's vertical velocity dz_w/dt, +up [m/s]"))
        self.register_variable(Real("theta", causality=Fmi2Causality.output,
                                    description="wing self-pitch relative to the hull, nose up + [rad]"))

    def command(self):
        return min(self.theta_max, max(-self.theta_max, self.k * self.wing_vertical_velocity))

    def exit_initialization_mode(self):
        self.theta = self.command()

    def do_step(self, current_time, step_size):
        step = self.theta_rate_max * step_size
        self.theta = min(self.theta + step, max(self.theta - step, self.command()))
        return True
