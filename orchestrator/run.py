"""Running one scenario end to end: check, co-simulate, write results."""

from __future__ import annotations

from pathlib import Path

from .master import Checkpoint, CoSimulation
from .results import record_to_dataset, summarise, write_results
from .scenario import Scenario, ScenarioError, check_against_hull


def default_output_dir(scenario: Scenario) -> Path:
    return Path(scenario.output.directory or Path("results") / scenario.name)


CHECKPOINT = "checkpoint.npz"


def run_scenario(scenario: Scenario, out_dir=None, progress=False, source="scenario", write=True,
                 checkpoint_every=None, resume=False):
    """Co-simulate ``scenario``; returns (summary dict, dataset, output folder). Raises ScenarioError on bad input.

    checkpoint_every [s of simulated time]: save the FMU states to OUT/checkpoint.npz that often;
    resume: continue from OUT/checkpoint.npz (written by a run of the same scenario).
    """
    db = check_against_hull(scenario, source)
    out = Path(out_dir) if out_dir else default_output_dir(scenario)
    sim = CoSimulation(scenario, db, source=source)
    checkpoint = Checkpoint(out / CHECKPOINT, scenario.digest())
    if resume and not checkpoint.exists():
        raise ScenarioError(f"--resume {out}: no {CHECKPOINT} there to continue from")
    record = sim.run(progress=progress, checkpoint=checkpoint if checkpoint_every else None,
                     checkpoint_every=checkpoint_every or 600.0, resume=checkpoint if resume else None)
    bare = None
    has_wing = any(u.acts_as == "wing" for u in sim.system.units.values())
    sections = list(sim.wing_sections().values())
    arm = sections[0].x_position - sim.x_r if sections else None  # the (first) wing's arm, for the plots
    if has_wing and scenario.simulation.compare_without_wing and not record.failed:
        bare = sim.run(with_wing=False, progress=False, duration=record.time[-1])
    stride = int(round(scenario.simulation.output_interval / scenario.simulation.step))
    dataset = record_to_dataset(record, scenario, stride, bare)
    summary = summarise(record, scenario, arm if has_wing else None, bare)
    if write:
        write_results(out, dataset, summary, plots=scenario.output.plots, wing_arm=arm)
        if not record.failed and checkpoint.exists():
            checkpoint.path.unlink()  # the run is complete: nothing left to resume
    return summary, dataset, out
