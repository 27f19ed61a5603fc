"""What every scenario section shares: its pydantic base, and the error a scenario the user wrote raises.

A unit kind's own section (orchestrator/kinds) is a :class:`Section`; the scenario's schema
(orchestrator/scenario.py) is assembled from the registered kinds' sections, so this module is all a kind
needs to import to declare one.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class ScenarioError(ValueError):
    """A scenario the user wrote is wrong: the message names the file, the key, the value and what was expected."""


class Section(BaseModel):
    # allow_inf_nan=False: ``.nan`` or ``.inf`` is "not a finite number", not a failed bound check
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)
