"""The vertical foil: the foil at any dihedral, with forces in all five of the hull's modes (VerticalFoil.fmu)."""

from __future__ import annotations

from flapfoil.fmus.build import UNITS

from ..sections import ScenarioError
from . import MODES, osp_port
from .wing import WING_OPTION_CODES, Wing, wing_parameters

#: wing-section keys the VerticalFoil FMU does not take: only their defaults are allowed on a vertical foil
VERTICAL_FOIL_FIXED = {"inflow": "relative", "lift_normal_to": "inflow", "dynamic_pressure": "inflow", "drag": "none",
                       "reynolds": None}

#: the lift models the VerticalFoil FMU has (fmus/vertical_foil_slave.py)
VERTICAL_FOIL_LIFT_MODELS = ("linear", "naca0012_static")

RECORDED = ("sway_force", "heave_force", "roll_moment", "pitch_moment", "yaw_moment", "thrust", "lift",
            "drag", "angle_of_attack", "inflow_angle", "pivot_torque", "actuator_power",
            "foil_normal_velocity", "foil_normal_displacement", "incident_normal_velocity", "stalled")


class VerticalFoil(Wing):
    name = "vertical_foil"
    fmu_spec = UNITS["vertical_foil"]
    inputs = (*(f"{m}{d}" for m, _ in MODES for d in ("", "_velocity", "_acceleration")), "theta")
    outputs = RECORDED
    recorded = RECORDED
    description = "the foil at any dihedral (quasi-steady or dynamic stall), its forces in the hull's five modes"
    # the foil at any dihedral: a port for each of the hull's five modes
    osp_groups = (
        *(osp_port(m, lin, f"{m}_{'force' if lin else 'moment'}", f"{m}_velocity", "out", "in") for m, lin in MODES),
        ("Force", "thrust", ["thrust"]),
        ("AngularDisplacement", "self_pitch", ["theta"]),
        ("AngularDisplacement", "angle_of_attack", ["angle_of_attack"]),
    )

    def parameters(self, unit, sim, system, interface, connections):
        return vertical_foil_parameters(sim, unit.section)

    def check_against_ship(self, key, section, *, length, beam, draught, source):
        """A vertical foil is not the bow wing: its span may be its height, its place anywhere on the hull.
        Its FMU has the linear and the static NACA 0012 lift only (no dynamic stall model at any dihedral)."""
        if section.lift_model not in VERTICAL_FOIL_LIFT_MODELS:
            raise ScenarioError(f"{source}: key '{key}.lift_model' = {section.lift_model!r}: the VerticalFoil FMU "
                                f"has {' and '.join(VERTICAL_FOIL_LIFT_MODELS)} lift; expected one of those")

    def where(self, w):
        return f"x {w.x_position:g} m, depth {w.depth:g} m, dihedral {w.dihedral_deg:g} deg"

    def reference_foil(self, name, unit, scenario):
        return None, [f"unit {name!r} is {self.title}: the reference models horizontal wings only"]


def vertical_foil_parameters(sim, wing=None):
    """The VerticalFoil FMU's parameters for a wing section (its centre at x_position, y_position, depth)."""
    w = wing or sim.scenario.wing
    p = wing_parameters(sim, w)
    # the bow wing's own choices: the paper's assumptions and the section data's Reynolds number are the
    # Wing FMU's; the vertical foil runs the physical defaults
    for key, default in VERTICAL_FOIL_FIXED.items():
        if getattr(w, key) != default:
            raise ScenarioError(f"{sim.source}: a vertical foil's wing section: key '{key}' = {getattr(w, key)!r}: "
                                f"the VerticalFoil FMU has the default only; expected {default!r}")
    for name in ("include_thrust_moment", "reynolds", "profile_drag", "span_efficiency",
                 *(fmu_name for fmu_name, _ in WING_OPTION_CODES.values())):
        p.pop(name)
    p.update(dihedral_deg=w.dihedral_deg, y_position=w.y_position)
    return p
