"""The hull: the ship's seakeeping in heave and pitch (and sway, roll, yaw with ``ship.lateral``), Hull.fmu."""

from __future__ import annotations

from pathlib import Path

from flapfoil.fmus.build import UNITS
from flapfoil.models.constants import KNOT

from ..sea import sea_parameters
from . import MODES, UnitKind, osp_displacement, osp_port

#: the hull's outputs the master records (every one of them also reaches the results)
RECORDED = ("heave", "pitch", "heave_velocity", "pitch_velocity", "heave_acceleration", "pitch_acceleration",
            "wave_elevation")
#: what a foil reads of the hull (the ship template connects them)
HULL_MOTIONS = RECORDED[:6]
#: the hull's lateral outputs, recorded when the scenario has ``ship.lateral``
HULL_LATERAL_MOTIONS = ("sway", "roll", "yaw", "sway_velocity", "roll_velocity", "yaw_velocity", "sway_acceleration",
                        "roll_acceleration", "yaw_acceleration")


class Hull(UnitKind):
    name = "hull"
    fmu_spec = UNITS["hull"]
    inputs = ("external_heave_force", "external_pitch_moment", "external_sway_force", "external_roll_moment",
              "external_yaw_moment")
    outputs = RECORDED + HULL_LATERAL_MOTIONS
    recorded = RECORDED
    direct_feedthrough = False
    ship = True
    ship_database = True
    description = "Cummins' equation of ship.hull's database (exact discretisation), the sea at the hull"
    # the lateral modes' variables are in every Hull FMU (used when lateral_modes = 1)
    osp_groups = (
        *(osp_port(m, lin, f"external_{m}_{'force' if lin else 'moment'}", f"{m}_velocity", "in", "out")
          for m, lin in MODES),
        *(osp_displacement(m, lin) for m, lin in MODES),
        ("LinearDisplacement", "wave_elevation", ["wave_elevation"]),
    )

    def fmu_hulls(self, sim):
        return (sim.scenario.ship.hull,)

    def parameters(self, unit, sim, system, interface, connections):
        params = hull_parameters(sim)
        if sim.db.stored_speed(sim.speed) is None:
            # a speed between the database's: its fit, made once and cached, read by the FMU from a file
            from ..fmu_cache import ensure_hull_fit

            given = {**params, **unit.parameters}  # a system file's values over the scenario's
            lateral = (int(given.get("lateral_modes", 0)) == 1 or float(given["heading_deg"]) != 180.0
                       or float(given["spreading_s"] or 0.0) > 0.0)
            params["hull_fit_file"] = str(ensure_hull_fit(sim.scenario.ship.hull, sim.speed, lateral,
                                                          sim.cache_root, sim.db))
        return params

    def recorded_outputs(self, unit, sim, interface):
        recorded = self.recorded
        if sim.scenario.ship.lateral:
            recorded = tuple(recorded) + HULL_LATERAL_MOTIONS
        return list(recorded)

    def describe(self, name, unit, scenario):
        modes = "five modes" if scenario.ship.lateral else "heave and pitch"
        return f"{name} ({Path(scenario.ship.hull).stem}, {modes}, {scenario.ship.speed / KNOT:.3g} kn)"


def hull_parameters(sim):
    """The Hull FMU's parameters for the scenario's ship and sea."""
    from flapfoil.models.hydrodynamic_database import database_source

    ship = sim.scenario.ship
    lateral = {}
    if ship.lateral:
        lateral = {"lateral_modes": 1, "roll_damping_model": {"ikeda": 0, "linear": 1}[ship.roll_damping],
                   "roll_damping_b44": ship.roll_damping_b44, "sway_restoring_period": ship.sway_restoring_period,
                   "yaw_restoring_period": ship.yaw_restoring_period,
                   "restoring_damping_ratio": ship.restoring_damping_ratio}
    return {"hull_data_set": database_source(ship.hull)[0], "speed": sim.speed, **lateral,
            **sea_parameters(sim.scenario, sim.length)}
