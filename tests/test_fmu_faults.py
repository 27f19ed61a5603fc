"""Bad values into every flapfoil FMU: what each FMI call returns, what is logged, and that the unit survives.

pythonfmu 0.7's binary gives a slave two ways to fail: an exception (fmi2Fatal, after which the instance
is freed and every later call crashes) or a False from do_step (fmi2Discard).  The units use the second
(fmu_support's docstring): a failure here is a status above fmi2Warning that is not fmi2Fatal.
"""

import math
import subprocess
import sys
import textwrap

import pytest
from fmu_helpers import session_fmu_cache
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

FMI_WARNING, FMI_DISCARD, FMI_ERROR, FMI_FATAL = 1, 2, 3, 4
UNITS = ("hull", "wing", "controller", "vertical_foil", "foil_controller", "prescribed_motion")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Every unit's FMU, from the session's cache (the one tests/test_interop.py uses: built once)."""
    import os

    from flapfoil.orchestrator.fmu_cache import ensure_fmu

    before = os.environ.get("FLAPFOIL_CACHE")
    os.environ["FLAPFOIL_CACHE"] = str(session_fmu_cache(tmp_path_factory))
    try:
        return {u: ensure_fmu(u) for u in UNITS}
    finally:
        if before is None:
            del os.environ["FLAPFOIL_CACHE"]
        else:
            os.environ["FLAPFOIL_CACHE"] = before


class Instance:
    """One FMU instance under fmpy with logging on, its messages kept as (status, text)."""

    def __init__(self, fmu, unzipped, name):
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, category, msg: self.messages.append((status, msg.decode())))
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipped),
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            vr = [self.vars[name].valueReference]
            if self.vars[name].type == "Integer":
                self.slave.setInteger(vr, [int(value)])
            elif self.vars[name].type == "String":
                self.slave.setString(vr, [value])
            else:
                self.slave.setReal(vr, [float(value)])

    def outputs(self):
        names = [n for n, v in self.vars.items() if v.causality == "output" and v.type == "Real"]
        return dict(zip(names, self.slave.getReal([self.vars[n].valueReference for n in names])))

    def inputs(self):
        return [n for n, v in self.vars.items() if v.causality == "input"]

    def logged(self, status=FMI_ERROR):
        return "\n".join(text for s, text in self.messages if s >= status)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def failed(call):
    """The status of a failing FMI call: fmi2Error (the FMU's shim reports a refused step so); fmi2Discard from
    an FMU built without a C compiler, whose binary is pythonfmu's library alone."""
    from flapfoil.fmus.build import c_compiler

    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == (FMI_ERROR if c_compiler() else FMI_DISCARD), f"status {info.value.status}"
    return info.value.status


#: a small, non-trivial input of every kind (m, rad, m/s, rad/s, m/s2, rad/s2, N, N.m)
NOMINAL = {"heave": 0.3, "pitch": 0.02, "roll": 0.05, "sway": 0.2, "yaw": 0.01, "theta": 0.1, "heave_velocity": 0.4,
           "pitch_velocity": 0.01, "roll_velocity": 0.02, "sway_velocity": 0.3, "yaw_velocity": 0.005,
           "heave_acceleration": 0.2, "pitch_acceleration": 0.003, "roll_acceleration": 0.01,
           "sway_acceleration": 0.1, "yaw_acceleration": 0.001, "measured_speed": 5.4, "ship_speed": 5.4,
           "external_heave_force": 2e4, "external_pitch_moment": 3e5, "external_sway_force": 1e4,
           "external_roll_moment": 5e4, "external_yaw_moment": 1e5}
#: parameters that make every input matter (the hull's lateral inputs, the wing's added-mass terms)
PARAMETERS = {"hull": {"lateral_modes": 1}, "wing": {"unsteady": 1, "lift_model": 2}, "vertical_foil": {"unsteady": 1}}


@pytest.mark.parametrize("unit", [u for u in UNITS if u != "prescribed_motion"])
def test_a_non_finite_input_is_refused_at_the_step_and_the_state_is_kept(fmus, unit):
    """Every input, NaN, +inf and -inf in turn: doStep fails naming the variable and the value, the unit's
    state is untouched (a twin instance that never saw the bad value gives the same outputs, bit for bit)."""
    bad, twin = Instance(*fmus[unit], f"{unit}_faulted"), Instance(*fmus[unit], f"{unit}_twin")
    try:
        for u in (bad, twin):
            u.set(**PARAMETERS.get(unit, {}))
            u.slave.exitInitializationMode()
        t, dt = 0.0, 0.05
        for name in bad.inputs():
            for value in (math.nan, math.inf, -math.inf):
                for u in (bad, twin):
                    u.set(**{n: NOMINAL[n] * (1 + 0.1 * math.sin(t)) for n in u.inputs()})
                bad.messages.clear()
                bad.set(**{name: value})
                failed(lambda: bad.slave.doStep(t, dt))
                assert f"{name} = {value!r}: expected a finite number" in bad.logged()
                bad.set(**{name: NOMINAL[name] * (1 + 0.1 * math.sin(t))})  # cleared: the same as the twin's
                bad.slave.doStep(t, dt)
                twin.slave.doStep(t, dt)
                t += dt
                out = bad.outputs()
                assert all(math.isfinite(v) for v in out.values()), out
                assert out == twin.outputs(), f"{name} = {value}: the refused step changed the state"
    finally:
        bad.close()
        twin.close()


@pytest.mark.parametrize("unit, inputs", [
    ("wing", {"pitch": 2.0, "heave": 1e12}), ("vertical_foil", {"roll": -1.7, "theta": 1.6}),
    ("hull", {"external_heave_force": 1e8}), ("controller", {"heave_velocity": 50.0}),
    ("foil_controller", {"roll_velocity": 4.0})])
def test_an_input_beyond_its_physical_range_is_logged_once_and_the_step_taken(fmus, unit, inputs):
    u = Instance(*fmus[unit], unit)
    try:
        u.slave.exitInitializationMode()
        u.set(**inputs)
        u.set(**inputs)  # once per variable
        u.slave.doStep(0.0, 0.05)
        warnings = [text for s, text in u.messages if s == FMI_WARNING]
        for name, value in inputs.items():
            said = [w for w in warnings if f"input {name} = {value!r}" in w]
            assert len(said) == 1 and "beyond" in said[0], warnings
        assert all(math.isfinite(v) for v in u.outputs().values())
    finally:
        u.close()


BAD_PARAMETERS = [
    ("wing", {"water_density": -1025.0}, "water_density = -1025.0 kg/m3: expected > 0"),
    ("wing", {"span": 0.0}, "span = 0.0 m: expected > 0"),
    ("wing", {"root_chord": -1.0}, "root_chord = -1.0 m: expected > 0"),
    ("wing", {"speed": math.nan}, "speed = nan m/s: expected a finite number"),
    ("wing", {"lift_model": 7}, "lift_model = 7: expected 0 (linear)"),
    ("hull", {"speed": math.nan}, "speed = nan m/s: expected a finite number"),
    ("hull", {"speed": 3.0}, "speed = 3 m/s: no hull fit at this speed"),
    ("hull", {"hull_data_set": "no_such_ship"}, "hull_data_set = 'no_such_ship': expected one of ['paper_ship']"),
    ("hull", {"peak_period": -11.0}, "peak_period = -11.0 s: expected > 0"),
    ("controller", {"theta_max": 0.0}, "theta_max = 0.0 rad: expected > 0"),
    ("controller", {"speed": math.inf}, "speed = inf m/s: expected a finite number"),
    ("vertical_foil", {"depth": -6.0}, "depth = -6.0 m: expected > 0"),
    ("vertical_foil", {"water_density": 0.0}, "water_density = 0.0 kg/m3: expected > 0"),
    ("foil_controller", {"feathering": 1.5}, "feathering = 1.5: expected between 0 and 1"),
    ("prescribed_motion", {"frequency": 0.0}, "frequency = 0.0 rad/s: expected > 0"),
]


@pytest.mark.parametrize("unit, parameters, message", BAD_PARAMETERS)
def test_a_bad_parameter_stops_the_unit_with_its_name_value_and_range_and_every_later_call_fails_cleanly(
        fmus, unit, parameters, message):
    u = Instance(*fmus[unit], unit)
    u.set(**parameters)
    try:
        u.slave.exitInitializationMode()
    except FMICallException as err:  # where a binary can say fmi2Error at once
        assert err.status == FMI_ERROR
    assert message in u.logged(), u.messages
    for k in range(3):  # every later step fails, with the same reason
        u.messages.clear()
        failed(lambda: u.slave.doStep(0.05 * k, 0.05))
        assert message in u.logged()
    u.outputs()  # the values are still readable
    u.slave.terminate()
    failed(lambda: u.slave.doStep(0.15, 0.05))
    u.slave.freeInstance()


@pytest.mark.parametrize("unit", UNITS)
def test_do_step_after_terminate_fails(fmus, unit):
    u = Instance(*fmus[unit], unit)
    u.slave.exitInitializationMode()
    u.slave.doStep(0.0, 0.05)
    u.slave.terminate()
    failed(lambda: u.slave.doStep(0.05, 0.05))
    assert "fmi2Terminate was called" in u.logged()
    u.slave.freeInstance()


def test_the_model_descriptions_give_the_parameters_ranges(fmus):
    wing = {v.name: v for v in read_model_description(str(fmus["wing"][0])).modelVariables}
    assert float(wing["water_density"].min) == 0.0 and float(wing["span"].min) == 0.0
    assert float(wing["sweep_le_deg"].min) == -60.0 and float(wing["sweep_le_deg"].max) == 60.0
    assert float(wing["gamma"].min) == 1.0 and float(wing["gamma"].max) == 10.0
    assert wing["heave"].min is None and wing["x_position"].min is None
    hull = {v.name: v for v in read_model_description(str(fmus["hull"][0])).modelVariables}
    assert float(hull["speed"].min) == 0.0


LIBCOSIM = textwrap.dedent('''
    import sys
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave
    from fmpy import read_model_description

    log_output_level(CosimLogLevel.ERROR)
    fmu, name, value = sys.argv[1], sys.argv[2], float(sys.argv[3])
    vr = {v.name: v.valueReference for v in read_model_description(fmu).modelVariables}[name]
    execution = CosimExecution.from_step_size(int(0.05e9))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="unit"))
    execution.real_initial_value(index, vr, value)
    try:
        ok = execution.simulate_until(int(2e9))
    except Exception as err:
        ok = f"raised {type(err).__name__}"
    print("simulate_until:", ok, flush=True)
    del execution
''')


@pytest.mark.parametrize("unit, name, value", [
    ("hull", "external_heave_force", "nan"), ("hull", "external_pitch_moment", "inf"), ("hull", "speed", "nan"),
    ("wing", "water_density", "-1025")])
def test_libcosim_reports_the_failure_and_the_process_ends_cleanly(fmus, tmp_path, unit, name, value):
    pytest.importorskip("libcosimpy")
    script = tmp_path / "run.py"
    script.write_text(LIBCOSIM)
    run = subprocess.run([sys.executable, str(script), str(fmus[unit][0]), name, value], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, f"exit {run.returncode}\n{run.stdout}\n{run.stderr[-2000:]}"
    assert "simulate_until: True" not in run.stdout, run.stdout
    assert "simulate_until:" in run.stdout
    assert f"{name} = {float(value)!r}" in run.stdout + run.stderr


def test_flapfoils_master_reports_a_units_error_in_one_line_naming_the_unit(tmp_path, fmus, monkeypatch):
    from flapfoil.orchestrator.run import run_scenario
    from flapfoil.orchestrator.scenario import load_scenario

    monkeypatch.setenv("FLAPFOIL_CACHE", str(fmus["wing"][0].parents[2]))
    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    path = tmp_path / "bad_wing.yaml"
    path.write_text(f"extends: {root / 'scenarios' / 'two_foils_10p6kn.yaml'}\nname: bad_wing\n"
                    "simulation: {duration: 30, compare_without_wing: false}\noutput: {plots: false}\n"
                    "system:\n  units:\n    hull: {kind: hull}\n    controller_bow: {kind: controller}\n"
                    "    wing_bow: {kind: wing, parameters: {water_density: -1025.0}}\n"
                    "    controller_aft: {kind: controller}\n    wing_aft: {kind: wing, wing: {x_position: -20.0}}\n")
    summary, _, _ = run_scenario(load_scenario(path), tmp_path / "out")
    assert summary["status"] == "failed"
    first = summary["reason"].splitlines()[0]
    assert first.startswith("unit 'wing_bow' at t = 0.0000 s: ")
    assert "water_density = -1025.0 kg/m3: expected > 0" in first


def test_reading_no_variables_is_an_empty_answer_not_a_fatal_error():
    """fmi2GetReal with nvr = 0 is legal FMI (some masters call it): fmi2OK and nothing read, not fmi2Fatal."""
    from flapfoil.orchestrator.fmu_cache import ensure_fmu

    fmu, unzipped = ensure_fmu("controller")
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="no_variables")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    assert list(slave.getReal([])) == []
    slave.doStep(0.0, 0.05)
    slave.terminate()
    slave.freeInstance()
