"""Wing FMU: the flapping foil under the bow (quasi-steady lifting line, optional Wagner lift).

Thin: FMI variables <-> models.wing.  Reacts within the step (direct feedthrough):
do_step(t, dt) evaluates the forces at t + dt from the inputs the master set
for t + dt.  The build replaces ``_flapfoil_embedded`` by a content-hashed name.
"""

from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import constants, fmu_support, lift_curves, waves, wing

LIFT_MODELS = dict(enumerate(lift_curves.LIFT_MODELS))  # the lift_model codes
# the paper's assumptions: FMU parameter -> (the model's keyword, {integer code: value}); models.wing.OPTIONS
OPTIONS = {name: (key, dict(enumerate(values))) for key, (name, values) in wing.OPTIONS.items()}

OUTPUTS = (("heave_force", "vertical force of the wing on the hull, +z up", "N"),
           ("pitch_moment", "pitch moment of the wing about the hull's rotation centre, bow down +", "N.m"),
           ("thrust", "wing force along +x (forward)", "N"),
           ("lift", "lift, normal to the relative inflow", "N"),
           ("drag", "drag, along the relative inflow", "N"),
           ("angle_of_attack", "alpha = theta - pitch + phi", "rad"),
           ("effective_angle_of_attack", "angle the lift curve sees (Wagner-lagged when unsteady)", "rad"),
           ("inflow_angle", "phi = atan((v_inc - dz_w/dt)/U)", "rad"),
           ("pivot_torque", "hydrodynamic moment about the pivot, nose up +", "N.m"),
           ("actuator_power", "power the pitch actuator spends (-pivot torque x theta rate)", "W"),
           ("wing_vertical_velocity", "dz_w/dt at the wing", "m/s"),
           ("wing_vertical_displacement", "z_w - mean depth: xi3 - (x_w - x_r) xi5", "m"),
           ("incident_vertical_velocity", "incident orbital velocity at the wing", "m/s"),
           ("incident_wave_elevation", "incident wave elevation above the wing's mean position x_w", "m"),
           ("theta_rate", "self-pitch rate (backward difference of the theta input)", "rad/s"),
           ("stalled", "1 when stalled: the effective angle beyond the static stall angle (dynamic stall: the "
                       "lagged angle beyond it, or a leading-edge vortex)", "1"))


class Wing(fmu_support.FoilSlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("Flapping hydrofoil under the bow: quasi-steady lifting-line forces (optional Wagner lift "
                   "and added mass) from the hull motion, the self-pitch theta and the incident orbital velocity.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        self.declare_planform()
        d("x_position", "parameter", "pivot x from midship, forward +", "m", constants.PAPER_WING_X)
        d("depth", "parameter", "mean depth of the pivot below the calm waterline", "m", 7.0, above=0.0)
        self.declare_lift_model(constants.PAPER_ROTATION_CENTRE, constants.KINEMATIC_VISCOSITY_SEA_WATER)
        d("include_thrust_moment", "parameter", "1: pitch moment includes (z_w - z_r) x thrust", start=1,
          kind="integer")
        d("inflow", "parameter", "0 relative (hull motion and incident orbital velocity), 1 hull_motion (the "
          "paper's eq. 3: orbital velocity left out of phi)", start=0, kind="integer")
        d("lift_normal_to", "parameter", "0 inflow (lift normal to the relative inflow), 1 chord (normal to the "
          "chord: T = L sin(pitch - theta))", start=0, kind="integer")
        d("dynamic_pressure", "parameter", "0 inflow (1/2 rho |V|^2 S), 1 forward_speed (1/2 rho U^2 S)", start=0,
          kind="integer")
        d("drag_model", "parameter", "drag of the linear lift model: 0 none, 1 parametric C_D0 + C_L^2/(pi AR e)",
          start=0, kind="integer")
        d("profile_drag", "parameter", "C_D0 of the parametric polar (Ladson 1988 NACA 0012 at zero lift)", "1",
          wing.PROFILE_DRAG_NACA0012, minimum=0.0)
        d("span_efficiency", "parameter", "e of the parametric polar; 0: the planform's (Glauert lifting line)", "1",
          0.0, minimum=0.0)
        d("water_density", "parameter", "sea water density", "kg/m3", 1025.0, above=0.0)
        d("speed", "parameter", "ship forward speed U", "m/s", constants.PAPER_SPEED, above=0.0)
        self.declare_sea()
        d("heave", "input", "hull heave at the rotation centre, +z up", "m", 0.0)
        d("pitch", "input", "hull pitch, bow down +", "rad", 0.0)
        d("heave_velocity", "input", "hull heave rate", "m/s", 0.0)
        d("pitch_velocity", "input", "hull pitch rate", "rad/s", 0.0)
        d("heave_acceleration", "input", "hull heave acceleration (added-mass lift, unsteady only)", "m/s2", 0.0)
        d("pitch_acceleration", "input", "hull pitch acceleration (added-mass lift, unsteady only)", "rad/s2", 0.0)
        d("theta", "input", "wing self-pitch relative to the hull, nose up +", "rad", 0.0)
        for name, text, unit in OUTPUTS:
            d(name, "output", text, unit, 0.0)
        # declared last, so that the other variables keep their value references; an input every master can
        # leave unset, as the controller's measured_speed: 0 (its start value) means no surge unit is connected
        d("ship_speed", "input", "ship speed through the water; when > 0 it replaces the parameter speed in the "
          "wing's inflow", "m/s", 0.0)
        self._wing = None
        self._theta_prev = 0.0
        self._theta_rate_prev = 0.0
        self._time = 0.0

    def _initialise(self):
        model = LIFT_MODELS.get(int(self.lift_model))
        if model is None:
            raise ValueError(f"lift_model = {self.lift_model}: expected 0 (linear), 1 (naca0012_static) or "
                             "2 (naca0012_dynamic_stall)")
        options = {}
        for name, (key, codes) in OPTIONS.items():
            options[key] = codes.get(int(getattr(self, name)))
            if options[key] is None:
                raise ValueError(f"{name} = {getattr(self, name)}: expected one of "
                                 + ", ".join(f"{c} ({n})" for c, n in codes.items()))
        geometry = wing.WingGeometry(self.span, self.root_chord, self.tip_chord, self.sweep_le_deg,
                                     self.pivot_fraction)
        self._wing = wing.FlappingWing(geometry, self.x_position, self.depth, self.speed,
                                       (self.rotation_centre_x, self.rotation_centre_z), model, self.chi,
                                       bool(self.unsteady), bool(self.include_thrust_moment),
                                       self.water_density, float(self.reynolds) or None,
                                       self.kinematic_viscosity, profile_drag=self.profile_drag,
                                       span_efficiency=(self.span_efficiency or None), **options)
        # the wing's place in the earth frame follows the hull's linear seakeeping, at the nominal speed: the
        # probe's encounter stays there whatever ship_speed says (only the relative inflow follows it)
        self._probe = self.sea_components(waves).probe(self._wing.x_position, -self._wing.depth,
                                                       self._wing.nominal_speed)
        self._start_theta_history()
        self.watch_inputs({**fmu_support.hull_motion_limits(self._wing.depth), "theta": fmu_support.THETA,
                           "ship_speed": fmu_support.SPEED_LOG})
        self._evaluate(0.0, 0.0)

    def _evaluate(self, t, dt):
        speed = self.ship_speed
        if speed <= 0:  # 0: no surge unit connected, the parameter; a non-finite value never gets here
            if speed < 0:
                raise ValueError(f"ship_speed = {speed!r} m/s: expected a speed through the water > 0 m/s (0: not "
                                 "connected, the parameter speed is used)")
            speed = self.speed
        self._wing.set_speed(speed)
        v_inc = self._probe.vertical_velocity(t, dt)
        theta_rate, theta_acc = self._theta_derivatives(dt)
        k = wing.WingKinematics(self.heave, self.pitch, self.heave_velocity, self.pitch_velocity, self.theta,
                                theta_rate, v_inc, self.heave_acceleration, self.pitch_acceleration, theta_acc)
        if dt > 0:
            self._wing.advance_unsteady(k, dt)
        out = self._wing.forces(k)  # its keys are output names, its values floats
        if not isfinite(sum(out.values())):
            self.not_finite(out, out.values())
        self.__dict__.update(out)
        self.incident_vertical_velocity = v_inc
        self.incident_wave_elevation = self._probe.elevation(t, dt)
        self._remember_theta(theta_rate)
        self._time = t

    def internal_state(self):
        if self._wing is None:
            return {}
        ds = self._wing.dynamic_stall
        return {**self._foil_state(self._wing, self._probe), "dynamic_stall": ds.state if ds else [],
                "t": self._time}

    def restore_internal_state(self, internal):
        if internal and self._wing is not None:
            self._restore_foil_state(self._wing, self._probe, internal)
            if self._wing.dynamic_stall is not None:
                self._wing.dynamic_stall.state = internal["dynamic_stall"]
            self._time = float(internal["t"])
