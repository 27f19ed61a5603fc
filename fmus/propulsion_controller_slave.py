"""PropulsionController FMU: the operating mode, the shaft speed setpoint the governor holds
(models.machinery.SetpointController for constant power or constant ship speed; a constant shaft speed).

Thin: FMI variables <-> models.machinery.  Direct feedthrough: the setpoint for the next step from the brake
power and the ship speed the master set for t + dt.
"""

from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import fmu_support, machinery

MODES = {0: "constant_shaft_speed", 1: "constant_power", 2: "constant_speed"}


class PropulsionController(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("The propulsion's operating mode: a constant shaft speed, or an outer PI loop on brake power "
                   "(constant power) or on ship speed (constant ship speed) setting the governor's shaft speed.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("mode", "parameter", "0 constant shaft speed, 1 constant power, 2 constant ship speed", start=0,
          kind="integer")
        d("setting", "parameter", "what is held: shaft speed [rad/s], brake power [W] or ship speed [m/s]", "1",
          16.3316, above=0.0)
        d("feedforward_shaft_speed", "parameter", "the outer loop's shaft speed at zero error", "rad/s", 16.3316,
          above=0.0)
        d("kp", "parameter", "the outer loop's proportional gain (rad/s per W, or per m/s)", "1", 0.0,
          minimum=0.0)
        d("ki", "parameter", "the outer loop's integral gain (rad/s per W s, or per m)", "1", 0.0, minimum=0.0)
        d("max_shaft_speed", "parameter", "the engine's reach: its overspeed limit through the gearbox", "rad/s",
          18.75, above=0.0)
        d("brake_power", "input", "the engine's brake power", "W", 183790.23532352177)
        d("ship_speed", "input", "ship speed", "m/s", 5.453111111111111)
        d("shaft_speed_setpoint", "output", "shaft speed the governor holds", "rad/s", 16.331636567850072)
        self._loop = None

    def _initialise(self):
        mode = MODES.get(int(self.mode))
        if mode is None:
            raise ValueError(f"mode = {self.mode}: expected one of " + ", ".join(f"{c} ({n})" for c, n in MODES.items()))
        if mode == "constant_shaft_speed":
            if not float(self.setting) <= float(self.max_shaft_speed):
                raise ValueError(f"setting = {float(self.setting):.6g} rad/s: expected at most max_shaft_speed = "
                                 f"{float(self.max_shaft_speed):.6g} rad/s (the engine's reach)")
            self._loop = None
            self.shaft_speed_setpoint = float(self.setting)
        else:
            self._loop = machinery.SetpointController("power" if mode == "constant_power" else "ship_speed",
                                                      float(self.setting), float(self.feedforward_shaft_speed),
                                                      float(self.kp), float(self.ki), float(self.max_shaft_speed))
            self.shaft_speed_setpoint = float(self.feedforward_shaft_speed)

    def _step(self, current_time, step_size):
        if self._loop is None:
            return
        measured = float(self.brake_power) if self._loop.kind == "power" else float(self.ship_speed)
        setpoint = self._loop.step(measured, step_size)
        if not isfinite(setpoint):
            self.not_finite(("shaft_speed_setpoint",), (setpoint,))
        self.shaft_speed_setpoint = setpoint

    def internal_state(self):
        return {"pi": self._loop.pi.snapshot(), "setpoint": self.shaft_speed_setpoint} if self._loop else {}

    def restore_internal_state(self, internal):
        if internal and self._loop is not None:
            self._loop.pi.restore(internal["pi"])
            self.shaft_speed_setpoint = float(internal["setpoint"])
