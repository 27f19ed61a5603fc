"""A unit kind for flapfoil from outside it: the wing's pitch actuator as a first-order lag.

Installed, it registers itself in flapfoil's entry point group ``flapfoil.unit_kinds`` (pyproject.toml);
a scenario's ``system:`` then names it as ``kind: actuator_lag`` between a controller and a wing, and
``flapfoil kinds`` lists it.  Its FMU is built by flapfoil's FMU builder from ``slave.py`` beside this file.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

from pydantic import Field

from flapfoil.fmus.build import UnitSpec
from flapfoil.orchestrator.kinds import UnitKind
from flapfoil.orchestrator.sections import Section

__version__ = "0.1.0"

HERE = Path(__file__).resolve().parent


class ActuatorLagSection(Section):
    """The kind's scenario section (``actuator_lag:``, at the top of a scenario or in a unit of this kind)."""

    time_constant: Optional[float] = Field(default=None, gt=0, description="tau [s] (default: the scenario's "
                                           "controller limits, theta_max / theta_rate_max)")


class ActuatorLag(UnitKind):
    name = "actuator_lag"
    section_key, section = "actuator_lag", ActuatorLagSection
    # the slave's path is absolute: flapfoil's builder embeds it (and flapfoil's fmu_support beside it)
    fmu_spec = UnitSpec("actuator_lag", str(HERE / "slave.py"), "ActuatorLag", (), True)
    inputs = ("theta_command",)
    outputs = ("theta", "theta_rate")
    recorded = outputs
    # between a controller and its wing: part of what drives the foil, left out with it in the run
    # without the foils; the frequency-domain reference has no lag, so it says it cannot model the system
    drives_foils = True
    description = "the wing's pitch actuator as a first-order lag (time constant tau)"
    osp_groups = (
        ("AngularDisplacement", "self_pitch_command_in", ["theta_command"]),
        ("AngularDisplacement", "self_pitch_out", ["theta"]),
        ("AngularVelocity", "self_pitch_rate_out", ["theta_rate"]),
    )

    @property
    def title(self):
        return "an actuator lag"

    def parameters(self, unit, sim, system, interface, connections):
        """The time constant of the unit's section, else the scenario's controller's rate limit as the
        actuator's: tau = theta_max / theta_rate_max."""
        return {"time_constant": self.time_constant(unit, sim.scenario)}

    def time_constant(self, unit, scenario):
        tau = self.section_of(unit, scenario).time_constant
        if tau is None:
            c = scenario.controller
            tau = math.radians(c.theta_max_deg) / math.radians(c.theta_rate_max_deg)
        return tau

    def describe(self, name, unit, scenario):
        return f"{name} (actuator lag, tau {self.time_constant(unit, scenario):g} s)"
