"""The annual fuel map (a sweep file's ``year:``; docs/voyage.md, "The year"): the occurrence weighting, cells left
out with their share (the engine not holding the speed, a heading the added resistance does not cover), the
range over the added-resistance methods, a resumed map equal to one run in one go, bad input in one line."""

import json
import shutil
from pathlib import Path

import pytest
from fmu_helpers import session_fmu_cache

from flapfoil.models.fuel import SfocCurve, fuel_rate, fuel_type
from flapfoil.models.voyage import scatter_sea_states
from flapfoil.orchestrator.benefit import HOURS_AT_SEA_PER_YEAR, YearMap, annual_fuel
from flapfoil.orchestrator.scenario import load_scenario
from flapfoil.orchestrator.sweep import Sweep, SweepError

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "paper_ss5_constant_speed.yaml"
SPEED_KN = 8.6102  # a speed of the paper ship's database the design engine holds in moderate head seas
CURVE = SfocCurve.imo4("HSD", "MDO", "after_2001")
MCR = 240e3


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def occurrence(state):
    return next(s["probability"] for s in scatter_sea_states() if s["sea_state"] == state)


def summary(year, cell, seed, rate, rate0, speed=SPEED_KN, speed0=SPEED_KN, power=(100.0, 120.0)):
    """A run's summary as the sweep collects it, with mean balances by two methods."""
    return {"status": "ok", "values": year.values(cell, seed), "case_id": f"{cell['sea_state']}-{seed}",
            "fuel_rate_kg_per_h": rate, "fuel_rate_without_foil_kg_per_h": rate0, "mean_ship_speed_kn": speed,
            "mean_ship_speed_without_foil_kn": speed0, "mean_brake_power_kW": 1.0, "mean_brake_power_without_foil_kW": 1.0,
            "mean_balance_brake_power_by_method_kW": {"a": power[0], "b": power[0] * 1.1},
            "mean_balance_brake_power_without_foil_by_method_kW": {"a": power[1], "b": power[1] * 1.3}}


def test_the_year_is_the_occurrence_weighted_sum_and_left_out_cells_keep_their_share():
    year = YearMap({"sea_states": ["2", "3", "4"], "headings_deg": [180, 150], "heading_weights": [3, 1],
                    "speed_kn": [SPEED_KN], "seeds": [1, 2], "hours_at_sea_per_year": 5000}, load_scenario(BASE), "y")
    run = [c for c in year.cells if c["reason"] is None]
    assert [(c["sea_state"], c["heading_deg"]) for c in run] == [("2", 180.0), ("3", 180.0), ("4", 180.0)]
    rates = {"2": ((10.0, 11.0), (12.0, 13.0)), "3": ((20.0, 22.0), (30.0, 34.0)), "4": ((40.0, 50.0), (42.0, 55.0))}
    summaries = []
    for c in run:
        for i, seed in enumerate((1, 2)):
            speed0 = SPEED_KN * (0.97 if c["sea_state"] == "4" and seed == 2 else 1.0)  # 3 % slow: not held
            summaries.append(summary(year, c, seed, *rates[c["sea_state"]][i], speed0=speed0))
    cf = fuel_type("MDO").cf
    result = annual_fuel(year, summaries, MCR, CURVE, cf, SPEED_KN)
    (a,) = result["annual"]
    p = {s: 0.75 * occurrence(s) for s in ("2", "3")}  # head seas are 3 of the 4 weights
    fuel = sum(p[s] * (rates[s][0][0] + rates[s][1][0]) / 2 for s in p) * 5000 / 1e3
    fuel0 = sum(p[s] * (rates[s][0][1] + rates[s][1][1]) / 2 for s in p) * 5000 / 1e3
    assert a["fuel_t_per_year"] == pytest.approx(fuel, rel=1e-12)
    assert a["fuel_without_foil_t_per_year"] == pytest.approx(fuel0, rel=1e-12)
    assert a["co2_t_per_year"] == pytest.approx(cf * fuel, rel=1e-12)
    assert a["fuel_saving_fraction"] == pytest.approx(1 - fuel / fuel0, rel=1e-12)
    assert a["hours_covered_per_year"] == pytest.approx(5000 * sum(p.values()), rel=1e-12)
    by_seed = [1 - sum(p[s] * rates[s][i][0] for s in p) / sum(p[s] * rates[s][i][1] for s in p) for i in (0, 1)]
    assert a["fuel_saving_fraction_by_seed"] == pytest.approx(by_seed, rel=1e-12)
    low, high = a["fuel_saving_fraction_ci95_over_seeds"]
    assert low < sum(by_seed) / 2 < high
    # the sea state the engine cannot hold (one seed 3 % slow) is left out, not filled, with its share
    slow = [c for c in a["left_out"] if c["sea_state"] == "4" and c["heading_deg"] == 180.0]
    assert len(slow) == 1 and "cannot hold" in slow[0]["reason"]
    assert slow[0]["occurrence_fraction"] == pytest.approx(0.75 * occurrence("4"), rel=1e-12)
    beam = [c for c in a["left_out"] if c["heading_deg"] == 150.0 and c["sea_state"] == "2"]
    assert "heading range" in beam[0]["reason"] and beam[0]["occurrence_fraction"] == pytest.approx(0.25 * occurrence("2"))
    total = sum(s["probability"] for s in scatter_sea_states())
    assert a["left_out_occurrence_fraction"] + a["occurrence_covered_fraction"] == pytest.approx(total, rel=1e-12)
    # the range over the methods: each method's balance power through the SFOC curve, weighted the same way
    for m, k0, k1 in (("a", 1.0, 1.0), ("b", 1.1, 1.3)):
        f = sum(p[s] * float(fuel_rate(100e3 * k0, MCR, CURVE)) for s in p)
        f0 = sum(p[s] * float(fuel_rate(120e3 * k1, MCR, CURVE)) for s in p)
        assert a["fuel_saving_by_method_fraction"][m] == pytest.approx(1 - f / f0, rel=1e-12)
    assert a["fuel_saving_range_over_methods"] == sorted(a["fuel_saving_by_method_fraction"].values())


def test_the_default_hours_at_sea_and_bad_year_keys_in_one_line(tmp_path):
    assert YearMap({}, load_scenario(BASE), "y").section.hours_at_sea_per_year == HOURS_AT_SEA_PER_YEAR
    for year, expected in (
            ("{speed_kn: [-1]}", "key 'year': speed_kn = [-1.0]: expected a list of values > 0"),
            ("{power_kW: [100]}", "key 'year.power_kW' = [100.0]: expected speed_kn: the base scenario's "
                                  "propulsion.mode is constant_speed"),
            ("{sea_states: ['9']}", "key 'year.sea_states' = '9': expected one of"),
            ("{hours_at_sea_per_year: 9000}", "key 'year.hours_at_sea_per_year' = 9000: Input should be less than "
                                              "or equal to 8784")):
        path = tmp_path / "y.yaml"
        path.write_text(f"base: {BASE}\nyear: {year}\n")
        with pytest.raises(SweepError) as err:
            Sweep(path)
        assert expected in str(err.value) and "\n" not in str(err.value)


@pytest.fixture(scope="module")
def year_file(tmp_path_factory):
    """A 2 x 1 map: sea states 2 (held) and 6 (Hs 5 m: the engine cannot hold 8.61 kn without the foil), head
    seas, one seed; 240 s runs, the propulsion's statistics from 80 s (the ramp and propulsion.settle_s = 60 s:
    the bare ship in sea state 6 is still slowing then, further below the speed held)."""
    path = tmp_path_factory.mktemp("year") / "year.yaml"
    path.write_text(f"base: {BASE}\nname: test_year\nyear:\n  sea_states: ['2', '6']\n  speed_kn: [{SPEED_KN}]\n"
                    "  hours_at_sea_per_year: 4000\nset: {simulation.duration: 240, propulsion.settle_s: 60, output.plots: false, "
                    "simulation.output_interval: 0.5}\n")
    return path


@pytest.fixture(scope="module")
def year_run(year_file, tmp_path_factory):
    from flapfoil.orchestrator.sweep import run_sweep

    out = tmp_path_factory.mktemp("year_out")
    with pytest.MonkeyPatch.context() as mp:  # the session's FMU cache (the autouse fixture is per test)
        mp.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))
        return (*run_sweep(year_file, workers=2, progress=False, out_dir=out)[1:], out)


def test_a_co_simulated_map_weights_its_cells_and_leaves_out_the_one_not_held(year_run):
    import xarray as xr

    summaries, executed, out = year_run
    assert executed == 2
    result = json.loads((out / "fuel_map.json").read_text())
    (a,) = result["annual"]
    cells = {c["sea_state"]: c for c in result["cells"]}
    held = json.loads((out / "cases" / cells["2"]["case_ids"][0] / "summary.json").read_text())
    assert a["fuel_t_per_year"] == pytest.approx(held["fuel_rate_kg_per_h"] * occurrence("2") * 4000 / 1e3, rel=1e-12)
    assert a["fuel_without_foil_t_per_year"] == pytest.approx(
        held["fuel_rate_without_foil_kg_per_h"] * occurrence("2") * 4000 / 1e3, rel=1e-12)
    rough = json.loads((out / "cases" / cells["6"]["case_ids"][0] / "summary.json").read_text())
    assert abs(rough["mean_ship_speed_without_foil_kn"] / SPEED_KN - 1) > 0.01  # the bare ship falls behind
    assert "cannot hold" in cells["6"]["reason"] and "fuel_rate_kg_per_h" not in cells["6"]
    six = [c for c in a["left_out"] if c["sea_state"] == "6"]
    assert six[0]["occurrence_fraction"] == pytest.approx(occurrence("6"), rel=1e-12)
    assert a["occurrence_covered_fraction"] == pytest.approx(occurrence("2"), rel=1e-12)
    assert a["fuel_t_per_year"] < a["fuel_without_foil_t_per_year"]
    with xr.open_dataset(out / "fuel_map.nc") as ds:
        assert ds["fuel_rate_kg_per_h"].attrs["units"] == "kg/h"
        assert float(ds["fuel_rate_kg_per_h"].sel(sea_state="2", heading_deg=180.0).item()) == pytest.approx(
            held["fuel_rate_kg_per_h"], rel=1e-12)
        assert str(ds["left_out_reason"].sel(sea_state="6", heading_deg=180.0).item()).startswith("the engine")
    assert (out / "fuel_map.png").stat().st_size > 10_000


def test_a_resumed_map_equals_the_uninterrupted_one(year_file, year_run, tmp_path):
    from flapfoil.orchestrator.sweep import run_sweep

    _, _, done = year_run
    out = tmp_path / "resumed"
    first = json.loads((done / "fuel_map.json").read_text())["cells"][0]["case_ids"][0]
    shutil.copytree(done / "cases" / first, out / "cases" / first)  # stopped after its first case
    _, _, executed = run_sweep(year_file, workers=1, progress=False, out_dir=out)
    assert executed == 1
    assert (out / "fuel_map.json").read_text() == (done / "fuel_map.json").read_text()
