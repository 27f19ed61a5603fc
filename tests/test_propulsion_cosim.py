"""The ship's own propulsion as co-simulation units (issue 35): surge, propeller, machinery and the operating
mode, each its own FMU, wired into the ship template when the scenario has ``propulsion.mode``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fmu_helpers import session_fmu_cache
from flapfoil.models.constants import KNOT
from flapfoil.orchestrator.run import run_scenario
from flapfoil.orchestrator.scenario import ScenarioError, load_scenario, scenario_from_dict
from flapfoil.orchestrator.system import ship_system

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
POWER = ROOT / "scenarios" / "paper_ss5_constant_power.yaml"
CALM = ["sea.kind=calm", "wing.enabled=false", "output.plots=false", "simulation.compare_without_wing=false"]


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def _started_off(scenario, speed=None, shaft_speed=None, torque=None):
    """The scenario with its template's system written out, the surge and the shaft started elsewhere."""
    data = scenario.model_dump(mode="json")
    system = ship_system(scenario).as_data()
    if speed is not None:
        system["units"]["surge"]["parameters"]["initial_speed"] = speed
    if shaft_speed is not None:
        system["units"]["machinery"]["parameters"].update(initial_shaft_speed=shaft_speed,
                                                          initial_propeller_torque=torque)
    data["system"] = system
    return scenario_from_dict(data, scenario.name)


def _design():
    from flapfoil.models.operating_point import paper_ship_propulsion

    return paper_ship_propulsion(10.6)


def test_without_a_mode_the_template_is_unchanged():
    scenario = load_scenario(ROOT / "scenarios" / "paper_ss5_10p6kn.yaml")
    assert scenario.propulsion.mode is None
    assert list(ship_system(scenario).units) == ["hull", "controller", "wing"]
    system = ship_system(load_scenario(POWER))
    assert list(system.units)[3:] == ["surge", "machinery", "propeller", "propulsion_controller"]
    assert "wing.thrust -> surge.foil_thrust" in [str(c) for c in system.connections]
    assert "surge" in system.without_wings().units and "wing" not in system.without_wings().units


@pytest.mark.parametrize("mode", ["constant_shaft_speed", "constant_speed", "constant_power"])
def test_in_calm_water_the_steady_state_is_the_operating_point(mode):
    """From 95 % of the design speed the co-simulation settles on the calm-water operating point solved from
    Holtrop-Mennen and the B-series (K_T/J^2 = T / (rho D^2 u^2 (1 - w)^2)) within 0.1 %."""
    _, d = _design()
    op = d["operating_point"]
    scenario = load_scenario(POWER, CALM + [f"propulsion.mode={mode}", "simulation.duration=700"])
    summary, ds = run_scenario(_started_off(scenario, 0.95 * op.ship_speed), write=False)[:2]
    tail = ds.time.values > 600
    u = float(ds["ship_speed"].values[tail].mean())
    omega = float(ds["shaft_speed"].values[tail].mean())
    p_d = float(ds["delivered_power"].values[tail].mean())
    thrust = float(ds["propeller_thrust"].values[tail].mean())
    brake = float(ds["brake_power"].values[tail].mean())
    for got, want in ((u, op.ship_speed), (omega, op.shaft_speed), (p_d, op.delivered_power), (thrust, op.thrust),
                      (brake, op.delivered_power / (d["gearbox_efficiency"] * d["shaft_efficiency"]))):
        assert got == pytest.approx(want, rel=1e-3)
    assert summary["calm_water_ship_speed_kn"] == pytest.approx(op.ship_speed / KNOT, rel=1e-6)


@pytest.mark.parametrize("step", [0.05, 0.5])
def test_the_co_simulation_is_the_reference_coupling(step):
    """The four FMUs under the master step for step as models/propulsion_reference.py couples the models:
    the shaft and the ship started off their balance, at the design shaft speed in calm water; the
    propulsion units at the run's step and at ten of them (their own step, the master's multirate)."""
    from flapfoil.models.propulsion_reference import PropulsionSystem

    particulars, d = _design()
    op = d["operating_point"]
    w0, u0 = 0.9 * op.shaft_speed, 0.9 * op.ship_speed
    reference = PropulsionSystem.from_design(particulars, d, w0, u0, trim=False)
    rec = reference.run(60.0, step, op.shaft_speed)
    scenario = load_scenario(POWER, CALM + ["propulsion.mode=constant_shaft_speed", "simulation.duration=60",
                                            f"simulation.output_interval={step}", f"propulsion.step={step}"])
    ds = run_scenario(_started_off(scenario, u0, w0, 0.0), write=False)[1]
    n = min(ds.time.size - 1, rec.shape[0])
    assert n == round(60.0 / step)
    for column, name in ((1, "shaft_speed"), (2, "ship_speed"), (3, "brake_power")):
        ours, theirs = ds[name].values[1:n + 1], rec[:n, column]
        # the governor's gains are the speed governor's at the operating point of the setting, solved by the
        # kind (bisections to ~1e-10) and by the sizing: they differ in the tenth digit, the runs by ~1e-8
        assert np.max(np.abs(ours - theirs)) <= 1e-6 * np.max(np.abs(theirs)), name
    assert ds["shaft_speed"].values[-1] == pytest.approx(op.shaft_speed, rel=1e-3)


def test_the_summary_has_the_propulsion_keys_with_and_without_the_foil():
    scenario = load_scenario(POWER, ["simulation.duration=420", "sea.hs=3.0", "output.plots=false"])
    summary = run_scenario(scenario, write=False)[0]
    for key in ("mean_ship_speed_kn", "speed_loss_kn", "mean_delivered_power_kW", "mean_brake_power_kW",
                "propeller_emergence_fraction", "mean_ship_speed_without_foil_kn",
                "mean_delivered_power_without_foil_kW", "mean_brake_power_without_foil_kW",
                "propeller_emergence_without_foil_fraction", "speed_gain_at_same_power_kn", "propulsion_note"):
        assert key in summary, key
    assert 0 <= summary["propeller_emergence_fraction"] <= 1
    # at constant power the engine gives its setting with and without the foil
    _, d = _design()
    assert summary["mean_brake_power_kW"] == pytest.approx(d["brake_power_W"] / 1e3, rel=0.05)
    assert summary["mean_brake_power_without_foil_kW"] == pytest.approx(d["brake_power_W"] / 1e3, rel=0.05)
    assert summary["mean_wave_resistance_N"] > 0


@pytest.mark.parametrize("setting, words", [
    ("propulsion.ship_speed_kn=30", ("propulsion.ship_speed_kn", "30", "kn")),
    ("propulsion.brake_power_kW=5000", ("propulsion.brake_power_kW", "5000", "kW")),
    ("propulsion.shaft_speed_rpm=900", ("propulsion.shaft_speed_rpm", "900", "rpm")),
])
def test_a_setting_beyond_the_engine_is_refused_naming_field_value_and_range(setting, words):
    mode = {"ship": "constant_speed", "brak": "constant_power", "shaf": "constant_shaft_speed"}[setting[11:15]]
    scenario = load_scenario(POWER, CALM + [f"propulsion.mode={mode}", setting, "simulation.duration=30"])
    with pytest.raises(ScenarioError) as err:
        run_scenario(scenario, write=False)
    text = str(err.value)
    assert all(w in text for w in words) and "expected 0 to" in text and "\n" not in text


def test_a_bad_mode_is_refused_in_one_line():
    with pytest.raises(ScenarioError, match="propulsion.mode"):
        load_scenario(POWER, ["propulsion.mode=constant_thrust"])


@pytest.mark.parametrize("unit", ["surge", "propeller", "machinery", "propulsion_controller"])
def test_each_fmu_alone_in_fmpy_with_its_defaults_is_valid_and_steady(unit, tmp_path):
    """Each FMU runs alone with its defaults (the paper ship's design point), fmpy and the FMU manipulation
    toolbox find it valid; the states stay at their start (the defaults are the calm-water balance, the inputs
    held at theirs; the propeller alone meets its default sea, so its loads move)."""
    from fmpy import simulate_fmu
    from fmpy.validation import validate_fmu

    from flapfoil.orchestrator.fmu_cache import ensure_fmu
    import os

    import subprocess
    import sys

    fmu, _ = ensure_fmu(unit, ("paper_ship",), Path(os.environ["FLAPFOIL_CACHE"]))
    assert validate_fmu(str(fmu)) == []
    tool = Path(sys.executable).with_name("fmutool")  # the FMU manipulation toolbox's checker
    assert tool.is_file()
    out = subprocess.run([str(tool), "-input", str(fmu), "-check"], capture_output=True, text=True)
    assert "compliant with FMI-2.0" in out.stdout + out.stderr and "No semantic error" in out.stdout + out.stderr
    result = simulate_fmu(str(fmu), stop_time=5.0, step_size=0.05)
    for name in result.dtype.names[1:]:
        values = result[name]
        assert np.all(np.isfinite(values)), name
        if unit != "propeller":  # the defaults are the calm-water balance: every output stays where it starts
            assert np.max(np.abs(values - values[0])) <= 1e-6 * max(np.max(np.abs(values)), 1e-9), name


@pytest.mark.parametrize("name, value, words", [("pitch_ratio", 1.6, ("pitch_ratio", "1.6", "1.4")),
                                                ("area_ratio", 0.2, ("area_ratio", "0.2", "0.3")),
                                                ("blades", 8, ("blades", "8", "7")),
                                                ("diameter", -1.0, ("diameter", "-1", "0"))])
def test_the_propeller_unit_refuses_a_propeller_outside_the_b_series(name, value, words):
    """A unit's parameter beyond the B-series' range fails the run in one line naming it, its value and the range."""
    scenario = load_scenario(POWER, CALM + ["simulation.duration=30"])
    data = scenario.model_dump(mode="json")
    data["system"] = ship_system(scenario).as_data()
    data["system"]["units"]["propeller"]["parameters"][name] = value
    summary = run_scenario(scenario_from_dict(data, "bad"), write=False)[0]
    assert summary["status"] == "failed"
    text = summary["reason"]
    assert "unit 'propeller'" in text and all(w in text for w in words), text


def test_the_osp_export_of_the_propulsion_system_runs_in_libcosim_like_the_jacobi_master(tmp_path):
    """The hull, the wing, its controller and the four propulsion FMUs from `flapfoil export osp` in libcosim:
    the ship speed, the shaft speed, the thrust and the brake power as the Jacobi master gives them.  libcosim
    passes on the outputs' start values at the first step, the master the outputs after initialisation: the
    FMUs' start values are the paper ship's design point, the run's start, so the two agree.  The propulsion
    units step every propulsion.step (0.5 s, OSP's stepSize: libcosim's decimation factor 10), in libcosim
    and in the master alike; libcosim's observer samples them at their own steps, the last at 59.5 s."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    from flapfoil.orchestrator.export import export_osp
    from test_interop import jacobi_reference, run_in_libcosim

    log_output_level(CosimLogLevel.ERROR)
    scenario = load_scenario(POWER, ["simulation.duration=60", "sea.hs=3.0", "sea.seed=7",
                                     "simulation.compare_without_wing=false", "output.plots=false"])
    folder = export_osp(scenario, tmp_path / "osp")
    models = ("Hull", "Wing", "PitchController", "Surge", "Propeller", "Machinery", "PropulsionController")
    assert {p.stem for p in folder.glob("*.fmu")} == set(models)
    execution = CosimExecution.from_osp_config_file(str(folder))
    signals = [("surge", "Surge", "ship_speed"), ("machinery", "Machinery", "shaft_speed"),
               ("propeller", "Propeller", "propeller_thrust"), ("machinery", "Machinery", "brake_power")]
    lib = run_in_libcosim(execution, {m: folder / f"{m}.fmu" for m in models}, signals, 60.0)
    reference = jacobi_reference(scenario)
    for name, (t, values) in lib.items():
        ours = np.interp(t, reference.time.values, reference[name].values)
        assert t[-1] >= 60.0 - scenario.propulsion.step - 1e-9 and np.all(np.diff(t) > scenario.propulsion.step - 1e-9)
        assert np.max(np.abs(values - ours)) <= 1e-6 * np.abs(reference[name].values).max(), name


def test_a_propulsion_run_resumed_between_its_units_steps_equals_the_uninterrupted_run(tmp_path):
    """The propulsion units step every 0.5 s, the checkpoint falls 0.05 s after one of their steps: resumed,
    the run repeats the uninterrupted one bit for bit (their outputs held, their next step where it was due)."""
    from flapfoil.orchestrator.master import Checkpoint, CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull

    scenario = load_scenario(POWER, ["simulation.duration=12", "sea.hs=3.0", "simulation.output_interval=0.05"])
    sim = CoSimulation(scenario, check_against_hull(scenario))
    whole = sim.run()
    checkpoint = Checkpoint(tmp_path / "checkpoint.npz", scenario.digest())
    sim.run(duration=9.0, checkpoint=checkpoint, checkpoint_every=5.05)  # the last checkpoint: t = 5.05 s
    resumed = sim.run(resume=checkpoint)
    assert not whole.failed and not resumed.failed
    speed = whole.columns["surge.ship_speed"]
    # held between the propulsion's steps: changes only at multiples of 0.5 s (every tenth record)
    changes = np.flatnonzero(np.diff(speed) != 0) + 1
    assert changes.size > 5 and np.all(changes % 10 == 0)
    for k in whole.columns:
        np.testing.assert_array_equal(resumed.columns[k], whole.columns[k], err_msg=k)


def test_a_unit_step_that_is_not_a_multiple_of_the_run_step_is_refused():
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull

    scenario = load_scenario(POWER, ["propulsion.step=0.125", "simulation.duration=1"])
    with pytest.raises(ScenarioError) as err:
        CoSimulation(scenario, check_against_hull(scenario)).run()
    assert "step 0.125" in str(err.value) and "simulation.step = 0.05" in str(err.value) and "surge" in str(err.value)


def test_the_mean_speed_at_constant_power_in_waves_is_the_mean_balance_within_one_percent():
    """Issue 35's check: R_calm(u) + R_aw(u) - T_foil = (1 - t) T(u) at the run's mean delivered power, R_aw
    the surge's own method at the running speed, against the co-simulation's mean speed, with and without
    the foil, in the paper's sea (Hs 5 m; the propeller emerges 17 % of the time there, its losses in the
    co-simulation only), 40 minutes after the ship has settled (10 minutes: the bare ship slows from 10.6 to
    about 7 kn, where its surge time constant is 70 s)."""
    scenario = load_scenario(POWER, ["simulation.duration=3020", "propulsion.settle_s=600", "output.plots=false"])
    summary = run_scenario(scenario, write=False)[0]
    for twin in ("", "_without_foil"):
        run, balance = summary[f"mean_ship_speed{twin}_kn"], summary[f"mean_balance_ship_speed{twin}_kn"]
        assert abs(run / balance - 1) <= 0.01, (twin, run, balance)
    assert summary["mean_ship_speed_kn"] > summary["mean_ship_speed_without_foil_kn"] + 0.5
    low, high = summary["speed_loss_range_kn"]
    assert low <= summary["speed_loss_by_method_kn"][summary["propulsion_added_resistance_method"]] <= high


def test_the_savings_at_the_same_speed_by_method_are_the_mean_balances_through_the_sfoc():
    """At constant speed the mean balance's brake powers by method give the power saving and, through the
    engine's SFOC curve, the fuel saving by method; the engine with the foil works at a lower load, where the
    IMO4 curve's SFOC is higher, so each method's fuel saving is below its power saving."""
    from flapfoil.models.fuel import fuel_rate
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull
    from flapfoil.orchestrator.kinds.propulsion import propulsion_design

    scenario = load_scenario(ROOT / "scenarios" / "paper_ss5_constant_speed.yaml",
                             ["simulation.duration=200", "propulsion.settle_s=60", "output.plots=false"])
    summary = run_scenario(scenario, write=False)[0]
    with_foil = summary["mean_balance_brake_power_by_method_kW"]
    without = summary["mean_balance_brake_power_without_foil_by_method_kW"]
    mcr = propulsion_design(CoSimulation(scenario, check_against_hull(scenario)))[1]["mcr_power_W"]
    curve = scenario.fuel.curve()
    assert set(with_foil) == set(without) == {"gerritsma_beukelman", "gerritsma_beukelman_faltinsen", "snnm"}
    for method in with_foil:
        power = summary["mean_balance_brake_power_saving_by_method_fraction"][method]
        fuel = summary["fuel_saving_at_same_speed_by_method_fraction"][method]
        assert power == pytest.approx(1 - with_foil[method] / without[method], rel=1e-12)
        assert fuel == pytest.approx(1 - float(fuel_rate(with_foil[method] * 1e3, mcr, curve))
                                     / float(fuel_rate(without[method] * 1e3, mcr, curve)), rel=1e-12)
        assert 0 < fuel < power
    low, high = summary["fuel_saving_at_same_speed_range"]
    assert low == min(summary["fuel_saving_at_same_speed_by_method_fraction"].values()) and high >= low
