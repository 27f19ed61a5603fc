"""Machinery FMU: engine (its load diagram), gearbox, shaft and the shaft-speed governor (models.machinery).

Thin: FMI variables <-> models.machinery.Machinery.  No direct feedthrough: the shaft speed at t + dt from the
propeller's torque and the shaft speed setpoint the master set for t, held over the step.
"""

from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import fmu_support, machinery


class Machinery(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("Engine with its load diagram (MCR torque, air-supply and overspeed limits), gearbox and "
                   "shaft; a PI governor on shaft speed sets the fuel index.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("mcr_power", "parameter", "the engine's maximum continuous rating", "W", 240248.7, above=0.0)
        d("mcr_engine_speed", "parameter", "the engine's speed at MCR", "rad/s", 157.08, above=0.0)
        d("gear_ratio", "parameter", "gear ratio N_engine / N_propeller", "1", 8.7965, above=0.0)
        d("gearbox_efficiency", "parameter", "eta_G", "1", 0.98, above=0.0, maximum=1.0)
        d("shaft_efficiency", "parameter", "eta_S", "1", 0.99, above=0.0, maximum=1.0)
        d("shaft_inertia", "parameter", "inertia of the rotating parts at the propeller shaft", "kg.m2", 215.0,
          above=0.0)
        d("governor_kp", "parameter", "governor proportional gain (fuel index per rad/s)", "s/rad", 0.03208,
          minimum=0.0)
        d("governor_ki", "parameter", "governor integral gain (fuel index per rad)", "1/rad", 0.2882, minimum=0.0)
        d("governor_period", "parameter", "the governor's sample period (a diesel governor samples every few "
          "tens of ms; 0.05 s: a 6 degree lag of the zero-order hold at its 4 rad/s bandwidth)", "s", 0.05,
          above=0.0)
        d("initial_shaft_speed", "parameter", "shaft speed at the start", "rad/s", 16.331636567850072, minimum=0.0)
        d("initial_propeller_torque", "parameter", "the propeller's torque the start is trimmed against (the "
          "governor's integrator and fuel index in balance)", "N.m", 10918.274207858785, minimum=0.0)
        d("propeller_torque", "input", "the propeller's torque behind the hull", "N.m", 10918.274207858785)
        d("propeller_torque_coefficient", "input", "the propeller's Q / Omega^2 at the shaft speed it was given: "
          "the load law held over the step (0, unconnected: propeller_torque over this shaft's speed squared)",
          "N.m.s2/rad2", 10918.274207858785 / 16.331636567850072**2)
        d("shaft_speed_setpoint", "input", "shaft speed the governor holds", "rad/s", 16.331636567850072)
        d("shaft_speed", "output", "propeller shaft speed Omega", "rad/s", 16.331636567850072)
        d("engine_speed", "output", "engine speed i Omega", "rad/s", 0.0)
        d("fuel_index", "output", "engine load: fraction of the torque limit at the engine's speed", "1", 0.0)
        d("brake_power", "output", "P_B = Q_E N_E", "W", 183790.23532352177)
        self._machinery = None

    def _initialise(self):
        engine = machinery.Engine(float(self.mcr_power), float(self.mcr_engine_speed))
        transmission = machinery.Transmission(float(self.gear_ratio), float(self.gearbox_efficiency),
                                              float(self.shaft_efficiency))
        governor = machinery.PIController(float(self.governor_kp), float(self.governor_ki), 0.0, 1.0)
        self._machinery = machinery.Machinery(engine, transmission, float(self.shaft_inertia), governor,
                                              float(self.initial_shaft_speed), float(self.governor_period))
        self._machinery.trim(float(self.initial_propeller_torque))
        self._outputs()

    def _outputs(self):
        m = self._machinery
        self.shaft_speed, self.engine_speed, self.fuel_index = m.shaft_speed, m.engine_speed, m.fuel_index
        self.brake_power = m.brake_power

    def _step(self, current_time, step_size):
        coefficient = float(self.propeller_torque_coefficient)
        w = self._machinery.step(step_size, float(self.shaft_speed_setpoint), float(self.propeller_torque),
                                 coefficient if coefficient > 0 else None)
        if not isfinite(w):
            self.not_finite(("shaft_speed",), (w,))
        self._outputs()

    def internal_state(self):
        return {"machinery": self._machinery.snapshot()} if self._machinery is not None else {}

    def restore_internal_state(self, internal):
        if internal and self._machinery is not None:
            self._machinery.restore(internal["machinery"])
