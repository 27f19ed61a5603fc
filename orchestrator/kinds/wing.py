"""The wing: the flapping foil under the bow, span horizontal (Wing.fmu); its section is ``wing:``."""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from flapfoil.fmus.build import UNITS
from flapfoil.models.lift_curves import LIFT_MODELS, PROFILE_DRAG_NACA0012
from flapfoil.models.wing import DRAG, DYNAMIC_PRESSURE, INFLOW, LIFT_NORMAL_TO
from flapfoil.models.wing import OPTIONS as model_options

from ..sea import sea_parameters
from ..sections import ScenarioError, Section
from . import UnitKind


class WingSection(Section):
    """A foil's section (``wing:``): its planform, place, lift model and the paper's assumptions as options;
    the bow wing's (kind wing) and, with ``dihedral_deg`` and ``y_position``, a vertical foil's."""

    enabled: bool = True
    span: float = Field(default=6.0, gt=0)
    root_chord: float = Field(default=1.0, gt=0)
    tip_chord: float = Field(default=0.5, gt=0)
    sweep_deg: float = Field(default=9.4, gt=-60, lt=60)
    pivot_fraction: float = Field(default=1.0 / 3.0, ge=0, le=1)
    x_position: float = Field(default=15.0, description="pivot x from midship, forward + [m]")
    depth: float = Field(default=7.0, gt=0, description="pivot depth below the calm waterline [m]")
    # the physical section by default: the linear model has no stall and gives C_L > 2 at the paper's angles
    # of attack; the paper's scenarios name lift_model: linear for the paper's numbers
    lift_model: Literal["linear", "naca0012_static", "naca0012_dynamic_stall"] = Field(
        default="naca0012_dynamic_stall",
        description="naca0012_dynamic_stall: NACA 0012 section data at the wing's Reynolds number with "
                    "Leishman-Beddoes dynamic stall (the default); naca0012_static: the static curve with stall; "
                    "linear: the paper's lift slope without stall")
    reynolds: Optional[float] = Field(default=None, ge=1e4, le=1e7,
                                      description="Re of the NACA 0012 section data (default U c_mac / nu)")
    unsteady: bool = False
    chi: float = Field(default=1.0, gt=0, le=2)
    include_thrust_moment: bool = True
    # the paper's assumptions as options; the defaults are the physical reading (docs/paper_case.md)
    inflow: Literal[INFLOW] = Field(
        default="relative", description="relative: hull motion and incident orbital velocity in phi; hull_motion: "
                                        "the paper's eq. 3, orbital velocity left out")
    lift_normal_to: Literal[LIFT_NORMAL_TO] = Field(
        default="inflow", description="lift normal to the relative inflow (T = L sin phi) or to the chord "
                                      "(T = L sin(pitch - theta))")
    dynamic_pressure: Literal[DYNAMIC_PRESSURE] = Field(
        default="inflow", description="1/2 rho |V|^2 S or 1/2 rho U^2 S")
    drag: Literal[DRAG] = Field(
        default="none", description="drag of the LINEAR lift model only: none (the paper's) or the parametric polar "
                                    "C_D0 + C_L^2/(pi AR e); the NACA 0012 curve has its own section drag")
    drag_cd0: float = Field(default=PROFILE_DRAG_NACA0012, ge=0, lt=1,
                            description="C_D0 of the parametric polar (NACA 0012 at zero lift, Ladson 1988)")
    span_efficiency: Optional[float] = Field(default=None, gt=0, le=1,
                                             description="e of the parametric polar (default: the planform's, "
                                                         "Glauert's lifting line)")

    @model_validator(mode="after")
    def _drag_for_linear_lift(self):
        if self.drag == "parametric" and self.lift_model != "linear":
            raise ValueError(f"drag = 'parametric' is the linear model's polar; with lift_model = "
                             f"{self.lift_model!r} the section data give the drag: expected drag = 'none' (or lift_model = 'linear')")
        return self
    dihedral_deg: float = Field(default=90.0, ge=-90, le=90, description="kind vertical_foil: 0 span horizontal, "
                                "90 span vertical (the bow wing, kind wing, is horizontal)")
    y_position: float = Field(default=0.0, description="kind vertical_foil: centre y, port + [m] (depth is "
                              "the centre's depth)")


#: the paper's assumptions: scenario key -> (FMU parameter, scenario value -> its integer code), from the
#: model's own table (models.wing.OPTIONS, which the Wing FMU reads the codes back from)
WING_OPTION_CODES = {key: (name, {v: code for code, v in enumerate(values)})
                     for key, (name, values) in model_options.items()}

RECORDED = ("heave_force", "pitch_moment", "thrust", "lift", "drag", "angle_of_attack", "inflow_angle",
            "pivot_torque", "actuator_power", "wing_vertical_velocity", "wing_vertical_displacement",
            "incident_vertical_velocity", "incident_wave_elevation", "stalled")


def option_codes(section, table):
    """The FMU parameters of a scenario section's options: {FMU parameter: integer code}."""
    return {name: codes[getattr(section, key)] for key, (name, codes) in table.items()}


class Wing(UnitKind):
    name = "wing"
    section_key, section = "wing", WingSection
    fmu_spec = UNITS["wing"]
    # ship_speed: a surge unit's speed through the water (unconnected: the parameter speed)
    inputs = ("heave", "pitch", "heave_velocity", "pitch_velocity", "heave_acceleration", "pitch_acceleration",
              "theta", "ship_speed")
    outputs = RECORDED
    recorded = RECORDED
    foil = True
    description = "the flapping foil (quasi-steady, Wagner, or Leishman-Beddoes), the sea at the foil"
    osp_groups = (
        ("LinearMechanicalPort", "heave_port", [("Force", "heave_force_out", ["heave_force"]),
                                                ("LinearVelocity", "heave_velocity_in", ["heave_velocity"])]),
        ("AngularMechanicalPort", "pitch_port", [("Torque", "pitch_moment_out", ["pitch_moment"]),
                                                 ("AngularVelocity", "pitch_velocity_in", ["pitch_velocity"])]),
        ("Force", "thrust", ["thrust"]),
        ("AngularDisplacement", "self_pitch", ["theta"]),
        ("AngularDisplacement", "angle_of_attack", ["angle_of_attack"]),
        ("LinearVelocity", "ship_speed_in", ["ship_speed"]),
    )

    def parameters(self, unit, sim, system, interface, connections):
        return wing_parameters(sim, unit.section)

    def check_against_ship(self, key, section, *, length, beam, draught, source):
        wing, B, T, L = section, beam, draught, length
        if not wing.enabled:
            return
        if wing.span > B:
            raise ScenarioError(
                f"{source}: key '{key}.span' = {wing.span:g} m: wider than the hull's beam ({B:g} m); expected "
                f"span <= {B:g} m (a bow wing stays within the hull's breadth, as the paper's 6 m wing under "
                f"its 6.7 m beam: its tips clear quays and locks, and the wing stays in the flow under the bow "
                f"that the hull's motion defines)")
        if wing.tip_chord > wing.root_chord:
            raise ScenarioError(f"{source}: key '{key}.tip_chord' = {wing.tip_chord}: expected <= {key}.root_chord "
                                f"= {wing.root_chord}")
        if wing.depth <= T:
            raise ScenarioError(f"{source}: key '{key}.depth' = {wing.depth} m: the wing would be above the keel "
                                f"(draught {T} m); expected depth > {T} m")
        if wing.depth > 0.5 * L:
            raise ScenarioError(f"{source}: key '{key}.depth' = {wing.depth} m: deeper than half the ship length "
                                f"({0.5 * L} m) is not a bow wing; expected depth <= {0.5 * L} m")
        if abs(wing.x_position) > 0.75 * L:
            raise ScenarioError(f"{source}: key '{key}.x_position' = {wing.x_position} m: expected within "
                                f"{0.75 * L} m of midship")

    def statistics(self, name, unit, scenario, columns):
        """The time beyond the NACA 0012 section's stall angle (reported for any lift model: the linear model
        does not stall), and, where the run recorded the sea at the wing, the wing's submergence.

        Submergence (docs/paper_case.md): the least depth of the wing's root chord line below the local
        incident wave surface, s = d + eta(x_w) - z_w - max(p c_r sin beta, -(1 - p) c_r sin beta), with
        z_w = xi3 - (x_w - x_r) xi5 the pivot's vertical motion, beta = theta - xi5 the chord's nose-up angle,
        p the pivot fraction; the hull's own waves (bow wave, radiation, diffraction) are not in eta.
        """
        import numpy as np

        from flapfoil.models.lift_curves import LiftCurve
        from flapfoil.models.wing import WingGeometry

        w, c = self.section_of(unit, scenario), columns
        out = {}
        if "angle_of_attack" in c:
            ar = WingGeometry(w.span, w.root_chord, w.tip_chord, w.sweep_deg, w.pivot_fraction).aspect_ratio
            stall = LiftCurve("naca0012_static", ar).stall_angle
            out["alpha_beyond_naca0012_stall_fraction"] = float(np.mean(np.abs(c["angle_of_attack"]) > stall))
        if all(k in c for k in ("incident_wave_elevation", "wing_vertical_displacement", "theta", "pitch")):
            beta = c["theta"] - c["pitch"]
            rise = w.root_chord * np.maximum(w.pivot_fraction * np.sin(beta), -(1 - w.pivot_fraction) * np.sin(beta))
            depth = w.depth + c["incident_wave_elevation"] - c["wing_vertical_displacement"] - rise
            mean_chord = 0.5 * (w.root_chord + w.tip_chord)  # S / b of the trapezoid
            out.update({"wing_submergence_min_m": float(np.min(depth)), "wing_near_surface_fraction":
                        float(np.mean(depth < mean_chord)), "wing_mean_chord_m": mean_chord})
        return out

    def describe(self, name, unit, scenario):
        w = self.section_of(unit, scenario)
        return f"{name} ({self.where(w)}, {w.lift_model} lift{', unsteady' if w.unsteady else ''})"

    def where(self, w):
        return f"x {w.x_position:g} m, depth {w.depth:g} m"

    def reference_foil(self, name, unit, scenario):
        w = self.section_of(unit, scenario)
        why = []
        if w.lift_model != "linear" or w.unsteady:
            lift = f"{w.lift_model} lift" + (", unsteady (Wagner)" if w.unsteady else "")
            why.append(f"wing {name!r} has {lift}: the reference is the quasi-steady linear-lift wing")
        return w, why

    def frequency_domain(self, section, sim):
        return model_wing(sim, section)


def wing_parameters(sim, wing=None):
    """The Wing FMU's parameters for a wing section (the scenario's ``wing:`` by default)."""
    w = wing or sim.scenario.wing
    return {"span": w.span, "root_chord": w.root_chord, "tip_chord": w.tip_chord, "sweep_le_deg": w.sweep_deg,
            "pivot_fraction": w.pivot_fraction, "x_position": w.x_position, "depth": w.depth,
            "rotation_centre_x": sim.x_r, "rotation_centre_z": sim.z_r,
            "lift_model": LIFT_MODELS.index(w.lift_model), "reynolds": w.reynolds or 0.0,  # 0: U c_mac / nu
            "unsteady": int(w.unsteady),
            "chi": w.chi, "include_thrust_moment": int(w.include_thrust_moment),
            "water_density": float(sim.db.dataset.attrs.get("rho", 1025.0)), "speed": sim.speed,
            **option_codes(w, WING_OPTION_CODES),
            "profile_drag": w.drag_cd0, "span_efficiency": w.span_efficiency or 0.0,
            **sea_parameters(sim.scenario, sim.length)}


def model_wing(sim, wing=None):
    """The wing section as models.wing.FlappingWing (the frequency-domain reference's wing)."""
    from flapfoil.models.wing import FlappingWing, WingGeometry

    w = wing or sim.scenario.wing
    return FlappingWing(WingGeometry(w.span, w.root_chord, w.tip_chord, w.sweep_deg, w.pivot_fraction),
                        w.x_position, w.depth, sim.speed, (sim.x_r, sim.z_r), w.lift_model, w.chi,
                        w.unsteady, w.include_thrust_moment, float(sim.db.dataset.attrs.get("rho", 1025.0)),
                        w.reynolds, inflow=w.inflow, lift_normal_to=w.lift_normal_to,
                        dynamic_pressure=w.dynamic_pressure, drag=w.drag, profile_drag=w.drag_cd0,
                        span_efficiency=w.span_efficiency)


def wing_sections(sim, system=None):
    """{wing unit: its wing section} of the system's built-in wings."""
    system = system or sim.system
    return {n: u.section if u.section is not None else sim.scenario.wing for n, u in system.units.items()
            if u.kind == "wing"}
