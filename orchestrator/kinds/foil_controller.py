"""The vertical foil's controller: the thrust law plus an anti-roll term (FoilController.fmu)."""

from __future__ import annotations

import math

from flapfoil.fmus.build import UNITS

from ..sections import ScenarioError
from .controller import ControllerKind


class FoilController(ControllerKind):
    name = "foil_controller"
    fmu_spec = UNITS["foil_controller"]
    inputs = ("roll", "sway_velocity", "roll_velocity", "yaw_velocity")
    description = "the vertical foil's pitch law: thrust on its transverse velocity, anti-roll (gains or LQR)"
    osp_groups = (
        ("AngularDisplacement", "self_pitch_command", ["theta"]),
        ("AngularDisplacement", "roll_in", ["roll"]),
        ("LinearVelocity", "sway_velocity_in", ["sway_velocity"]),
        ("AngularVelocity", "roll_velocity_in", ["roll_velocity"]),
        ("AngularVelocity", "yaw_velocity_in", ["yaw_velocity"]),
    )

    def check_unit(self, unit_section):
        super().check_unit(unit_section)
        law = unit_section.controller.law if unit_section.controller is not None else None
        if law == "state_feedback":
            raise ValueError("controller.law = 'state_feedback' is the bow wing's; a foil_controller takes anti_roll "
                             "or anti_roll_lqr")

    def parameters(self, unit, sim, system, interface, connections):
        return foil_controller_parameters(sim, unit.section, self.driven_wing(unit, system, connections))


def foil_controller_parameters(sim, controller=None, wing=None):
    """The FoilController FMU's parameters: the anti-roll law's gains, the foil's arms from its section."""
    c = controller or sim.scenario.controller
    w = wing or sim.scenario.wing
    k_roll, k_roll_rate = c.k_roll, c.k_roll_rate
    if c.law == "anti_roll_lqr":
        from flapfoil.models.lateral_hydrodynamics import default_lateral_database_path, load_lateral_database
        from flapfoil.models.lateral_seakeeping import anti_roll_lqr_gains
        from flapfoil.models.oriented_foil import OrientedFoil
        from flapfoil.models.wing import WingGeometry

        db = load_lateral_database(default_lateral_database_path(sim.db.dataset.attrs.get("hull", "paper_ship")))
        foil = OrientedFoil(WingGeometry(w.span, w.root_chord, w.tip_chord, w.sweep_deg, w.pivot_fraction),
                            (w.x_position, w.y_position, -w.depth), w.dihedral_deg, sim.speed,
                            (sim.x_r, sim.z_r), w.lift_model, w.chi)
        k_roll, k_roll_rate = anti_roll_lqr_gains(db, foil, c.feathering, sim.speed, *c.motion_weight,
                                                  c.theta_weight)
    elif c.law not in ("anti_roll", "paper"):
        raise ScenarioError(f"controller.law = {c.law!r}: a foil_controller takes anti_roll or anti_roll_lqr")
    return {"feathering": c.feathering, "k_roll": k_roll, "k_roll_rate": k_roll_rate,
            "foil_arm_x": w.x_position - sim.x_r, "foil_arm_z": -w.depth - sim.z_r,
            "theta_max": math.radians(c.theta_max_deg), "theta_rate_max": math.radians(c.theta_rate_max_deg),
            "speed": sim.speed}
