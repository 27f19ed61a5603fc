"""Propeller FMU: a Wageningen B-series propeller behind the hull (models.propeller.ShipPropeller).

Thin: FMI variables <-> models.propeller.  Direct feedthrough: the thrust and torque at t + dt from the shaft
speed, the ship speed and the hull's heave and pitch the master set for t + dt, with the incident wave's
axial velocity and elevation at the propeller at t + dt.
"""

from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import fmu_support, propeller, waves


#: the outputs' start values: the paper ship's calm-water 10.6 kn point (models/operating_point.paper_ship_propulsion),
#: what an importer that reads the outputs before the end of initialisation passes on at the first step
START = {"propeller_thrust": 26217.19027506933, "propeller_torque": 10918.274207858785,
         "advance_ratio": 0.9378055347204837, "propeller_immersion": 1.722, "disc_fraction": 1.0,
         "delivered_power": 178313.28631088082, "propeller_torque_coefficient": 10918.274207858785 / 16.331636567850072**2}


class Propeller(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("A Wageningen B-series propeller behind the hull (Oosterveld & van Oossanen 1975, the "
                   "Reynolds correction): wake, relative rotative efficiency, the wave's axial velocity, the "
                   "thrust and torque lost as the disc comes out of the water.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("blades", "parameter", "number of blades Z (2-7)", start=4, kind="integer")
        d("area_ratio", "parameter", "expanded blade area ratio A_E/A_0 (0.3-1.05)", "1", 0.3459)
        d("pitch_ratio", "parameter", "pitch ratio P/D (0.5-1.4)", "1", 1.4)
        d("diameter", "parameter", "propeller diameter D", "m", 1.96, above=0.0)
        d("wake_fraction", "parameter", "Taylor wake fraction w", "1", 0.1239, minimum=0.0, maximum=0.99)
        d("relative_rotative_efficiency", "parameter", "eta_R", "1", 1.0223, minimum=0.8, maximum=1.2)
        d("x_position", "parameter", "shaft axis x from midship, forward +", "m", -24.0)
        d("z_position", "parameter", "shaft axis z from the calm waterline, up + (below: < 0)", "m", -1.722)
        d("rotation_centre_x", "parameter", "the hull's rotation centre x (its heave and pitch are about it)", "m",
          0.0)
        d("water_density", "parameter", "sea water density", "kg/m3", 1025.0, above=0.0)
        d("kinematic_viscosity", "parameter", "sea water kinematic viscosity", "m2/s", 1.19e-6, above=0.0)
        d("speed", "parameter", "nominal ship speed (the waves' encounter frequencies)", "m/s", 5.453111111111111, above=0.0)
        d("wave_inflow", "parameter", "1: the incident wave's axial velocity at the propeller; 0: none", start=1,
          kind="integer")
        self.declare_sea()
        d("shaft_speed", "input", "propeller shaft speed Omega", "rad/s", 16.331636567850072)
        d("ship_speed", "input", "ship speed u", "m/s", 5.453111111111111)
        d("heave", "input", "hull heave at the rotation centre, +z up", "m", 0.0)
        d("pitch", "input", "hull pitch, bow down +", "rad", 0.0)
        for name, text, unit in (("propeller_thrust", "thrust T behind the hull", "N"),
                                 ("propeller_torque", "torque Q behind the hull (open-water over eta_R)", "N.m"),
                                 ("advance_ratio", "J = V_A / (n D)", "1"),
                                 ("propeller_immersion", "shaft axis depth under the local surface", "m"),
                                 ("disc_fraction", "submerged fraction of the disc (1: fully immersed)", "1"),
                                 ("delivered_power", "P_D = Q Omega", "W"),
                                 ("axial_wave_velocity", "the incident wave's forward orbital velocity at the "
                                                         "propeller", "m/s"),
                                 ("propeller_torque_coefficient", "Q / Omega^2 at the shaft speed given: the "
                                  "load law the engine's shaft holds until the next exchange", "N.m.s2/rad2")):
            d(name, "output", text, unit, START.get(name, 0.0))
        self._propeller = self._inflow = None

    def _initialise(self):
        p = propeller.BSeriesPropeller(int(self.blades), float(self.area_ratio), float(self.pitch_ratio),
                                       float(self.diameter))
        self._propeller = propeller.ShipPropeller(p, float(self.wake_fraction),
                                                  float(self.relative_rotative_efficiency), float(self.x_position),
                                                  float(self.z_position), float(self.water_density),
                                                  float(self.kinematic_viscosity))
        self._inflow = propeller.AxialWaveVelocity(self.sea_components(waves), self._propeller.x,
                                                   self._propeller.z, float(self.speed))
        self._evaluate(0.0, 0.0)

    def _evaluate(self, t, dt):
        u_wave, eta = self._inflow.at(t, dt)
        if not int(self.wave_inflow):
            u_wave = 0.0
        sp = self._propeller
        h = sp.immersion(float(self.heave), float(self.pitch), eta, float(self.rotation_centre_x))
        load = sp.load(float(self.shaft_speed), float(self.ship_speed), u_wave, h)
        power = load.torque * float(self.shaft_speed)
        if not isfinite(load.thrust + load.torque):
            self.not_finite(("propeller_thrust", "propeller_torque"), (load.thrust, load.torque))
        self.propeller_thrust, self.propeller_torque, self.advance_ratio = load.thrust, load.torque, load.advance_ratio
        self.propeller_immersion, self.disc_fraction = load.immersion, load.disc_fraction
        self.delivered_power, self.axial_wave_velocity = power, u_wave
        w = float(self.shaft_speed)
        self.propeller_torque_coefficient = load.torque / (w * w) if w > 0 else 0.0

    def _step(self, current_time, step_size):
        self._evaluate(current_time + step_size, step_size)

    def internal_state(self):
        return {"waves": self._inflow.snapshot()} if self._inflow is not None else {}

    def restore_internal_state(self, internal):
        if internal and self._inflow is not None:
            self._inflow.restore(internal["waves"])
