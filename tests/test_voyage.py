"""Fuel in a run's summary and the voyage command: the fuel keys' physics, a voyage read from a hindcast-format
NetCDF made here and run on Dask, its totals, legs of one sea state run once, bad legs in one line, resume."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import default_sigint, session_fmu_cache

from flapfoil.models.fuel import SfocCurve, fuel_type
from flapfoil.orchestrator.fuel_summary import FuelSection, SfocTable, fuel_statistics
from flapfoil.orchestrator.kinds.propulsion import PropulsionSection

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
KN = 1852.0 / 3600.0
SPEED_KN = 8.6102  # a speed of the paper ship's database the design engine holds in moderate head seas
VOYAGE_KEYS = ("fuel_t", "fuel_without_foil_t", "co2_t", "co2_without_foil_t", "duration_h", "duration_without_foil_h")


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


def columns(power_w, speed_kn, n=2001, duration=400.0):
    t = np.linspace(0.0, duration, n)
    return {"time": t, "brake_power": np.broadcast_to(np.asarray(power_w, float), t.shape).copy(),
            "ship_speed": np.full(t.shape, speed_kn * KN)}


# --- the fuel keys' physics ------------------------------------------------------------------------------

def test_a_constant_brake_power_gives_its_fuel_rate_and_co2_exactly():
    mcr, p, p0 = 240e3, 150e3, 180e3
    fuel = FuelSection()  # MDO, the Study's high-speed diesel built after 2001
    curve = SfocCurve.imo4("HSD", "MDO", "after_2001")
    s = fuel_statistics(fuel, PropulsionSection(mode="constant_speed", ship_speed_kn=8.0), mcr, columns(p, 8.0),
                        columns(p0, 8.0))
    rate = float(curve(p / mcr)) * p / 1e3 / 1e3  # g/kWh x kW -> kg/h
    rate0 = float(curve(p0 / mcr)) * p0 / 1e3 / 1e3
    assert s["fuel_rate_kg_per_h"] == pytest.approx(rate, rel=1e-12)
    assert s["fuel_rate_without_foil_kg_per_h"] == pytest.approx(rate0, rel=1e-12)
    cf = fuel_type("MDO").cf
    assert s["co2_t_per_day"] == pytest.approx(cf * rate * 24 / 1e3, rel=1e-12)
    assert s["co2_without_foil_t_per_day"] == pytest.approx(cf * rate0 * 24 / 1e3, rel=1e-12)
    assert s["co2_kg"] == pytest.approx(cf * s["fuel_kg"], rel=1e-12)
    assert s["fuel_kg"] == pytest.approx(rate * 400.0 / 3600.0, rel=1e-12)
    # the saving at the same speed: the fuel rates', not the powers' (the SFOC differs at the two loads)
    assert s["fuel_saving_at_same_speed_fraction"] == pytest.approx(1 - rate / rate0, rel=1e-10)
    assert abs(s["fuel_saving_at_same_speed_fraction"] - (1 - p / p0)) > 1e-3
    lo, hi = s["fuel_saving_at_same_speed_ci95_fraction"]  # a steady difference: an interval of zero width
    assert lo == pytest.approx(hi) == pytest.approx(1 - rate / rate0, rel=1e-10)


def test_the_saving_needs_constant_speed_and_both_runs_at_it():
    mcr = 240e3
    rng = np.random.default_rng(4)
    run, bare = columns(150e3, 8.0), columns(180e3, 8.0)
    noise = rng.normal(0.0, 10e3, run["time"].size)
    run["brake_power"] += noise
    bare["brake_power"] += noise + rng.normal(0.0, 3e3, noise.size)  # the same waves, mostly
    s = fuel_statistics(FuelSection(), PropulsionSection(mode="constant_speed", ship_speed_kn=8.0), mcr, run, bare)
    lo, hi = s["fuel_saving_at_same_speed_ci95_fraction"]
    assert lo < s["fuel_saving_at_same_speed_fraction"] < hi and hi - lo < 0.05
    bare["ship_speed"] *= 0.98  # 2 % slow: not the same speed
    s = fuel_statistics(FuelSection(), PropulsionSection(mode="constant_speed", ship_speed_kn=8.0), mcr, run, bare)
    assert "fuel_saving_at_same_speed_fraction" not in s and "fuel_rate_without_foil_kg_per_h" in s
    assert "the run without the foils did not hold 8 kn within 1 %" in s["fuel_note"]
    s = fuel_statistics(FuelSection(), PropulsionSection(mode="constant_power"), mcr, run, bare)
    assert "fuel_saving_at_same_speed_fraction" not in s and "constant_power: no fuel saving" in s["fuel_note"]


def test_a_users_engine_table_passes_through_its_points_and_refuses_loads_outside():
    table = FuelSection(sfoc_table=SfocTable(load=[0.25, 0.5, 0.75, 1.0], sfoc_g_per_kWh=[230, 205, 195, 200]))
    s = fuel_statistics(table, PropulsionSection(mode="constant_power"), 200e3, columns(150e3, 8.0), None)
    assert s["fuel_rate_kg_per_h"] == pytest.approx(195 * 150 / 1e3, rel=1e-12)
    s = fuel_statistics(table, PropulsionSection(mode="constant_power"), 200e3, columns(20e3, 8.0), None)
    assert "fuel_rate_kg_per_h" not in s and s["fuel_note"].startswith("not computed: engine load = 0.1")


def test_a_bad_fuel_section_is_one_line_naming_the_key():
    from flapfoil.orchestrator.scenario import ScenarioError, load_scenario

    for item, expected in (("fuel.fuel=diesel", "fuel = 'diesel'"), ("fuel.year_of_build=1999", "year_of_build"),
                           ("fuel.sfoc_table={load: [0.5, 0.4], sfoc_g_per_kWh: [200, 210]}",
                            "expected strictly increasing loads")):
        with pytest.raises(ScenarioError) as err:
            load_scenario(SCENARIOS / "paper_ss5_constant_speed.yaml", [item])
        assert "\n" not in str(err.value) and "key 'fuel" in str(err.value) and expected in str(err.value)
    # the default fuel section leaves the digests of the scenarios as they were
    base = load_scenario(SCENARIOS / "paper_ss5_constant_speed.yaml")
    assert load_scenario(SCENARIOS / "paper_ss5_constant_speed.yaml", ["fuel.fuel=MDO"]).digest() == base.digest()
    assert load_scenario(SCENARIOS / "paper_ss5_constant_speed.yaml",
                         ["fuel.fuel=HFO"]).digest() != base.digest()


# --- a voyage from a hindcast-format NetCDF ------------------------------------------------------------------

@pytest.fixture(scope="module")
def voyage_file(tmp_path_factory):
    """A hindcast on ERA5's names and grid (time x latitude x longitude), a track of 5 points whose first three
    see one sea state and the last two another, and the voyage file: records of 60 s after the ramp and 60 s
    of the surge's settling (the voyage adds propulsion.settle_s to each case's duration), one seed."""
    import xarray as xr

    folder = tmp_path_factory.mktemp("voyage")
    times = np.array(["2026-01-01T00", "2026-01-01T01", "2026-01-01T02", "2026-01-01T03"], dtype="datetime64[ns]")
    lat, lon = np.array([50.5, 49.5]), np.array([348.0, 351.0])  # ERA5: latitudes descending, longitudes 0-360
    shape = (times.size, lat.size, lon.size)
    field = lambda values: (("time", "latitude", "longitude"), np.broadcast_to(
        np.asarray(values, float)[:, None, None], shape).copy())
    ds = xr.Dataset({"swh": field([1.0, 1.0, 1.5, 1.5]), "pp1d": field([7.5, 7.5, 8.0, 8.0]),
                     "mwd": field([270.0] * 4)}, coords={"time": times, "latitude": lat, "longitude": lon})
    ds.to_netcdf(folder / "era5.nc")
    rows = ["time,latitude,longitude,course_deg,speed_kn"]
    for t, x in (("2026-01-01T00:00", -10.0), ("2026-01-01T00:30", -10.15), ("2026-01-01T01:00", -10.3),
                 ("2026-01-01T02:00", -10.6), ("2026-01-01T03:00", -10.9)):
        rows.append(f"{t},50.0,{x},270,{SPEED_KN}")
    (folder / "track.csv").write_text("\n".join(rows) + "\n")
    path = folder / "voyage.yaml"
    path.write_text(f"name: test_voyage\nscenario: {SCENARIOS / 'paper_ss5_constant_speed.yaml'}\n"
                    "hindcast: era5.nc\ntrack: track.csv\nrecord_s: 60\nseeds: [1]\n"
                    "set: {output.plots: false, simulation.output_interval: 0.5, propulsion.settle_s: 60}\n")
    return path


@pytest.fixture(scope="module")
def voyage_run(voyage_file, tmp_path_factory):
    from flapfoil.orchestrator.voyage import run_voyage

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))
        out = tmp_path_factory.mktemp("voyage_out")
        result, executed, interrupted, _ = run_voyage(voyage_file, workers=2, progress=False, out_dir=out)
    return result, executed, interrupted, out


def test_the_voyage_json_totals_are_the_legs_and_one_sea_state_runs_once(voyage_run):
    result, executed, interrupted, out = voyage_run
    assert not interrupted and executed == 2  # 5 legs, 2 sea states
    back = json.loads((out / "voyage.json").read_text())
    assert back == json.loads(json.dumps(result))
    assert len(back["legs"]) == 5 and [c["legs"] for c in back["cases"]] == [[0, 1, 2], [3, 4]]
    assert sorted(p.name for p in (out / "cases").iterdir()) == sorted(i for c in back["cases"] for i in c["case_ids"])
    assert [c["case"][:2] for c in back["cases"]] == [[1.0, 7.5], [1.5, 8.0]]
    for key in VOYAGE_KEYS:
        assert back["total"][key] == pytest.approx(sum(leg[key] for leg in back["legs"]), rel=1e-12), key
        assert all(leg[key] > 0 for leg in back["legs"]), key
    cf = fuel_type("MDO").cf
    for leg in back["legs"]:
        assert leg["co2_t"] == pytest.approx(cf * leg["fuel_t"], rel=1e-12)
        # its time: the great-circle distance to the next point at the speed its case made good; the last
        # point has none: the hindcast's step before it
        hours = leg["distance_nm"] / leg["speed_made_good_kn"] if leg["leg"] < 4 else 1.0
        assert leg["duration_h"] == pytest.approx(hours, rel=1e-12)
        assert leg["fuel_t"] == pytest.approx(leg["fuel_rate_kg_per_h"] * leg["duration_h"] / 1e3, rel=1e-12)
        assert leg["heading_deg"] == 180.0 and "latitude" in leg and "time" in leg
    assert back["total"]["arrival_delay_h"] == pytest.approx(back["total"]["duration_h"]
                                                             - back["total"]["duration_without_foil_h"])
    assert back["total"]["fuel_t"] < back["total"]["fuel_without_foil_t"]  # the foil's thrust in head seas
    assert (out / "voyage.png").stat().st_size > 10_000
    assert sorted(p.name for p in (out / "legs").iterdir()) == [f"leg_{i:03d}.nc" for i in range(5)]


def test_a_cases_fuel_rate_is_its_brake_power_record_through_the_sfoc(voyage_run):
    import xarray as xr

    result, _, _, out = voyage_run
    case = result["cases"][1]
    summary = json.loads((out / "cases" / case["case_ids"][0] / "summary.json").read_text())
    with xr.open_dataset(out / "legs" / "leg_003.nc") as ds:
        assert ds.attrs["leg_leg"] == 3 and ds.attrs["leg_case"] == 1
        keep = ds.time.values >= summary["propulsion_statistics_from_s"]
        t, p = ds.time.values[keep], ds["brake_power"].values[keep]
    from flapfoil.orchestrator.kinds.propulsion import propulsion_design
    from flapfoil.orchestrator.master import CoSimulation
    from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

    scenario = load_scenario(SCENARIOS / "paper_ss5_constant_speed.yaml", ["ship.speed_kn=8.6102"])
    mcr = propulsion_design(CoSimulation(scenario, check_against_hull(scenario)))[1]["mcr_power_W"]
    curve = SfocCurve.imo4("HSD", "MDO", "after_2001")
    rate = np.trapezoid(curve(p / mcr) * p / 1e6, t) / (t[-1] - t[0])
    assert summary["fuel_rate_kg_per_h"] == pytest.approx(rate, rel=1e-9)
    # every fuel key a run writes is documented, with its unit
    doc = (ROOT / "docs" / "orchestrator.md").read_text()
    fuel_keys = [k for k in summary if ("fuel" in k or "co2" in k) and "without_wing" not in k
                 and not k.startswith("mean_fuel_index")]
    assert {"fuel_rate_kg_per_h", "co2_t_per_day", "fuel_rate_without_foil_kg_per_h", "co2_without_foil_t_per_day",
            "fuel_note"} <= set(fuel_keys)
    assert not [k for k in fuel_keys if f"`{k}`" not in doc]


def test_a_voyage_interrupted_and_resumed_gives_the_same_voyage_json(voyage_file, voyage_run, tmp_path):
    from flapfoil.orchestrator.voyage import run_voyage

    out = tmp_path / "resumed"
    proc = subprocess.Popen([sys.executable, "-m", "flapfoil.orchestrator.cli", "voyage", str(voyage_file),
                             "--workers", "1", "--quiet", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ), preexec_fn=default_sigint)
    deadline = time.time() + 300
    while not list((out / "cases").glob("*/case.json")) and time.time() < deadline:  # the first case is done
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout + stderr
    assert "Traceback" not in stderr and "interrupted" in stdout
    assert not (out / "voyage.json").exists() and not (out / "legs").exists()
    result, executed, interrupted, _ = run_voyage(voyage_file, workers=1, progress=False, out_dir=out)
    assert not interrupted and executed == 1  # the case cut off, not the finished one
    assert (out / "voyage.json").read_text() == (voyage_run[3] / "voyage.json").read_text()


# --- bad input ---------------------------------------------------------------------------------------------

def voyage_with_route(tmp_path, rows, header="leg,duration_h,swh,pp1d,mwd,course_deg,distance_nm,speed_kn"):
    (tmp_path / "route.csv").write_text("\n".join([header] + rows) + "\n")
    path = tmp_path / "v.yaml"
    path.write_text(f"scenario: {SCENARIOS / 'paper_ss5_constant_speed.yaml'}\nroute: route.csv\nrecord_s: 60\n")
    return path


@pytest.mark.parametrize("rows, header, expected", [
    (["0,6,1.0,7.5,270,50"], "leg,duration_h,swh,pp1d,mwd,distance_nm",
     "route.csv': column course_deg missing: expected columns swh, pp1d, mwd with course_deg"),
    (["0,6,1.0,7.5,270,270,50,8.6102", "1,6,high,7.5,270,270,50,8.6102"], None,
     "leg 1: swh = 'high': expected a significant wave height [m]"),
    (["0,6,1.0,7.5,270,270,50,8.6102", "1,6,9.0,7.5,270,270,50,8.6102"], None,
     "leg 1: swh = 9.0: expected a sea no steeper than"),
    (["0,6,1.0,10,270,270,50,14"], None,
     "leg 0: speed_kn = 14.0 (propulsion.ship_speed_kn): 14 kn is above the engine's reach; expected 0 to"),
    (["0,6,1.0,40,270,270,50,8.6102"], None, "leg 0: pp1d = 40.0: expected a peak period in [2, 30] s"),
])
def test_a_bad_leg_is_one_line_naming_the_leg_the_column_and_the_value(tmp_path, capsys, rows, header, expected):
    from flapfoil.orchestrator.cli import main

    path = voyage_with_route(tmp_path, rows, *(() if header is None else (header,)))
    assert main(["voyage", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and expected in err, err
    assert not (tmp_path / "out").exists()


def test_a_leg_setting_the_mode_does_not_hold_is_refused(tmp_path, capsys):
    from flapfoil.orchestrator.cli import main

    path = voyage_with_route(tmp_path, ["0,6,1.0,7.5,270,270,50,150"],
                             "leg,duration_h,swh,pp1d,mwd,course_deg,distance_nm,power_kW")
    assert main(["voyage", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "leg 0: power_kW = 150: expected speed_kn: the base scenario's propulsion.mode is constant_speed" in err
    (tmp_path / "v.yaml").write_text("scenario: x.yaml\nroute: route.csv\n")
    assert main(["voyage", str(path), "--quiet"]) == 2
    assert "key 'record_s': Field required" in capsys.readouterr().err
