"""Sensor FMU: the controller's sensors between the ship and the controller (noise, bias, delay, faults).

Thin: FMI variables <-> models.sensors.Sensor.  Every channel is a signal a controller reads: its input
carries the true value under the signal's own name (so ``hull -> sensor`` connects the hull's motions), its
output ``measured_<signal>`` the reading.  Reacts within the step (direct feedthrough): the reading for
t + dt is made from the true value the master set for t + dt.  A channel without errors passes its value
through unchanged.
"""

import math

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import fmu_support, sensors

CHANNELS, NAMES = sensors.CHANNELS, sensors.CHANNEL_NAMES
#: the sampling step until the first doStep gives the master's (the noise is then re-timed, exactly)
NOMINAL_STEP = 0.05


class Sensor(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("The controller's sensors: per channel white or coloured (Gauss-Markov) noise and a bias, a "
                   "delay of whole steps, a dropped (reads 0) or stuck (holds) channel from a time on.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=NOMINAL_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        for name, unit, _ in CHANNELS:
            d(f"{name}_noise_std", "parameter", f"standard deviation of the noise on {name}", unit, 0.0, minimum=0.0)
            d(f"{name}_correlation_time", "parameter", f"correlation time of the noise on {name} (0: white)", "s",
              0.0, minimum=0.0)
            d(f"{name}_bias", "parameter", f"constant offset of {name}", unit, 0.0)
        d("delay_steps", "parameter", "readings are the true values of this many steps before", start=0,
          kind="integer")
        d("dropout_channel", "parameter", "channel that reads 0 from dropout_from on: its index in "
          + ", ".join(f"{i} {n}" for i, n in enumerate(NAMES)) + "; -1 none", start=-1, kind="integer")
        d("dropout_from", "parameter", "time the dropped channel goes dead", "s", 0.0)
        d("stuck_channel", "parameter", "channel that holds its reading from stuck_from on (index as "
          "dropout_channel; -1 none)", start=-1, kind="integer")
        d("stuck_from", "parameter", "time the stuck channel freezes", "s", 0.0)
        d("seed", "parameter", "seed of the noise", start=1, kind="integer")
        for name, unit, text in CHANNELS:
            d(name, "input", f"true {text}", unit, 0.0)
        for name, unit, text in CHANNELS:
            d(f"measured_{name}", "output", f"{text}, as the sensor reads it", unit, 0.0)
        self._sensor = None

    def _fault(self, key):
        index = int(getattr(self, f"{key}_channel"))
        if index < 0:
            return None
        if index >= len(NAMES):
            raise ValueError(f"{key}_channel = {index}: expected -1 (none) or a channel index 0 to {len(NAMES) - 1}")
        return NAMES[index], float(getattr(self, f"{key}_from"))

    def _initialise(self):
        errors = {n: sensors.ChannelErrors(float(getattr(self, f"{n}_noise_std")),
                                           float(getattr(self, f"{n}_correlation_time")), float(getattr(self, f"{n}_bias")))
                  for n in NAMES}
        if int(self.delay_steps) < 0:
            raise ValueError(f"delay_steps = {self.delay_steps}: expected a whole number >= 0")
        self._sensor = sensors.Sensor(NAMES, NOMINAL_STEP, errors, int(self.delay_steps),
                                      self._fault("dropout"), self._fault("stuck"), int(self.seed))
        self._publish(0.0)

    def _publish(self, t):
        reading = self._sensor.measure(t, [float(getattr(self, n)) for n in NAMES])
        if not math.isfinite(sum(reading)):
            self.not_finite([f"measured_{n}" for n in NAMES], reading)
        for n, v in zip(NAMES, reading):
            setattr(self, f"measured_{n}", float(v))

    def _step(self, current_time, step_size):
        if step_size != self._sensor.step:
            self._sensor.retime(step_size)
        self._publish(current_time + step_size)

    def internal_state(self):
        return {"sensor": self._sensor.state(), "step": self._sensor.step}

    def restore_internal_state(self, internal):
        if internal:
            self._sensor.retime(float(internal["step"]))
            self._sensor.restore(internal["sensor"])
