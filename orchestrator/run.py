"""Running one scenario end to end: check, co-simulate, write results."""

from __future__ import annotations

from pathlib import Path

from .master import CoSimulation
from .results import record_to_dataset, summarise, write_results
from .scenario import Scenario, check_against_hull


def default_output_dir(scenario: Scenario) -> Path:
    return Path(scenario.output.directory or Path("results") / scenario.name)


def run_scenario(scenario: Scenario, out_dir=None, progress=False, source="scenario", write=True):
    """Co-simulate ``scenario``; returns (summary dict, dataset, output folder). Raises ScenarioError on bad input."""
    db = check_against_hull(scenario, source)
    sim = CoSimulation(scenario, db)
    record = sim.run(progress=progress)
    bare = None
    arm = scenario.wing.x_position - sim.x_r
    if scenario.wing.enabled and scenario.simulation.compare_without_wing and not record.failed:
        bare = sim.run(with_wing=False, progress=False, duration=record.time[-1])
    stride = int(round(scenario.simulation.output_interval / scenario.simulation.step))
    dataset = record_to_dataset(record, scenario, stride, bare)
    summary = summarise(record, scenario, arm if scenario.wing.enabled else None, bare)
    out = Path(out_dir) if out_dir else default_output_dir(scenario)
    if write:
        write_results(out, dataset, summary, plots=scenario.output.plots, wing_arm=arm)
    return summary, dataset, out
