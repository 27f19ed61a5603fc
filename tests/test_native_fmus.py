"""The native (C99) Hull, PitchController and Wing FMUs (fmus/native_build.py, fmus/native/): equal to the
pythonfmu FMUs in flapfoil's master over 600 s, in fmpy, in a C host that loads no Python, under Wine as a
Windows host, in libcosim; their binaries need the C library only; faults, FMU states and instances as the
pythonfmu FMUs'; no leak (valgrind)."""

import math
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmu_helpers

from flapfoil.fmus import build, native_build
from flapfoil.orchestrator.export import export_osp, system_of
from flapfoil.orchestrator.master import CoSimulation, _forget_stale_embedded_modules
from flapfoil.orchestrator.native import swapped_fmus
from flapfoil.orchestrator.scenario import check_against_hull, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_ss5_10p6kn.yaml"
MINGW = shutil.which(native_build.WIN64_COMPILER)
pytestmark = pytest.mark.skipif(build.c_compiler() is None, reason="no C compiler (gcc) for the native FMUs")
needs_mingw = pytest.mark.skipif(MINGW is None, reason="no win64 cross compiler (apt-get install gcc-mingw-w64-x86-64)")
UNIT_OF = {"Hull": "hull", "PitchController": "controller", "Wing": "wing"}
#: the relative agreement asked of the native run: 1e-12 of each signal's largest value over the run
AGREEMENT = 1e-12


def native_system(scenario, folder, platforms=("linux64",)):
    """{instance: native FMU path} and the export's units for a scenario."""
    units, _, step = system_of(scenario)
    native = native_build.native_units(units, step, folder, platforms)
    return {name: Path(fmu) for name, (_, fmu, _, _) in native.items()}, native


def run_master(scenario, fmus=None):
    """The master's run of the scenario, with ``fmus`` {unit kind: FMU path} in place of the kinds' own."""
    with swapped_fmus(fmus or {}):
        return CoSimulation(scenario, check_against_hull(scenario, "test")).run()


def worst_difference(reference, other):
    """max over the columns of max |difference| / max |reference| (the signal's scale)."""
    worst = {}
    for name, values in reference.columns.items():
        a, b = np.asarray(values), np.asarray(other.columns[name])
        scale = np.max(np.abs(a)) or 1.0
        worst[name] = float(np.max(np.abs(a - b)) / scale)
    return worst


VARIANTS = {
    "paper case, linear lift": [],
    "NACA 0012 static, Wagner and added mass, inflow sensor, absolute angle": [
        "wing.lift_model=naca0012_static", "wing.unsteady=true", "controller.measures=inflow",
        "controller.angle_reference=absolute"],
    "Leishman-Beddoes dynamic stall, quasi-steady": ["wing.lift_model=naca0012_dynamic_stall"],
    "Leishman-Beddoes dynamic stall, Wagner and added mass, Re given": [
        "wing.lift_model=naca0012_dynamic_stall", "wing.unsteady=true", "wing.reynolds=2e6"],
    "state feedback, parametric drag, lift normal to the chord, oblique short-crested seas": [
        "controller.law=state_feedback", "controller.gains=[0.05, 0.5, 0.2, 1.0]", "wing.drag=parametric",
        "wing.lift_normal_to=chord", "wing.dynamic_pressure=forward_speed", "sea.heading_deg=150",
        "sea.spreading_s=4"],
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_native_fmus_equal_the_pythonfmu_fmus_over_600_s(variant, tmp_path):
    scenario = load_scenario(PAPER, ["simulation.duration=600", *VARIANTS[variant]])
    reference = run_master(scenario)
    assert not reference.failed
    fmus, _ = native_system(scenario, tmp_path)
    native = run_master(scenario, {UNIT_OF[read_model_description(str(p)).coSimulation.modelIdentifier]: p
                                   for p in fmus.values()})
    assert not native.failed, native.failed
    assert native.steps_done == reference.steps_done == 12000
    worst = worst_difference(reference, native)
    assert max(worst.values()) <= AGREEMENT, {k: v for k, v in worst.items() if v > AGREEMENT}
    # the run is not trivial: the wing works and the controller meets its limits in the paper case
    assert np.max(np.abs(reference.columns["wing.thrust"])) > 1e4
    assert np.max(np.abs(reference.columns["hull.heave"])) > 1.0
    if "stall" in variant:  # the stall model is exercised: the wing stalls at times, not always
        assert 0.0 < np.mean(reference.columns["wing.stalled"]) < 0.5


def test_a_mixed_system_native_hull_pythonfmu_wing_runs_like_the_pythonfmu_one(tmp_path):
    scenario = load_scenario(PAPER, ["simulation.duration=120"])
    fmus, _ = native_system(scenario, tmp_path)
    worst = worst_difference(run_master(scenario), run_master(scenario, {"hull": fmus["hull"]}))
    assert max(worst.values()) <= AGREEMENT


@pytest.mark.parametrize("scenario_file", ["vertical_foil_bow_quartering.yaml", "vertical_foil_beam_sea.yaml"])
def test_the_five_mode_hull_equals_the_pythonfmu_hull_over_600_s(scenario_file, tmp_path):
    """Heave, pitch, sway, roll and yaw (the roll's Ikeda damping, quadratic), under the vertical foil and its
    controller (pythonfmu FMUs: a mixed system)."""
    scenario = load_scenario(ROOT / "scenarios" / scenario_file, ["simulation.duration=600"])
    units, _, step = system_of(scenario)
    assert units["hull"][2].get("lateral_modes") == 1
    fmus, native = native_system(scenario, tmp_path)
    assert "native" in read_model_description(str(fmus["hull"])).generationTool
    assert "native" not in read_model_description(str(fmus["vertical_foil"])).generationTool  # no native version
    reference = run_master(scenario)
    worst = worst_difference(reference, run_master(scenario, {"hull": fmus["hull"]}))
    assert max(worst.values()) <= AGREEMENT, {k: v for k, v in worst.items() if v > AGREEMENT}
    assert np.max(np.abs(reference.columns["hull.roll"])) > 0.01


@pytest.fixture(scope="module")
def paper_fmus(tmp_path_factory):
    """The paper case's native FMUs (linux64, and win64 where mingw-w64 is installed)."""
    platforms = ("linux64", "win64") if MINGW else ("linux64",)
    fmus, units = native_system(load_scenario(PAPER), tmp_path_factory.mktemp("native"), platforms)
    return fmus, units


def test_the_binaries_need_the_c_library_only(paper_fmus, tmp_path):
    fmus, _ = paper_fmus
    for fmu in fmus.values():
        model = read_model_description(str(fmu)).coSimulation.modelIdentifier
        with zipfile.ZipFile(fmu) as z:
            z.extractall(tmp_path / model)
            names = z.namelist()
        assert not any("python" in n.lower() for n in names), names
        so = tmp_path / model / "binaries" / "linux64" / f"{model}.so"
        dynamic = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True, check=True).stdout
        needed = sorted(line.split("[")[1].rstrip("]") for line in dynamic.splitlines() if "(NEEDED)" in line)
        assert set(needed) <= {"libc.so.6", "libm.so.6"}, needed
        if MINGW:
            dll = tmp_path / model / "binaries" / "win64" / f"{model}.dll"
            dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                                  check=True).stdout
            imported = sorted({line.split("DLL Name:")[1].strip().lower() for line in dump.splitlines()
                               if "DLL Name:" in line})
            assert set(imported) <= {"kernel32.dll", "msvcrt.dll"}, imported


def test_fmpy_and_the_fmu_manipulation_toolbox_validate_them_and_their_interface_is_the_pythonfmu_fmus(paper_fmus):
    import sys

    fmus, units = paper_fmus
    originals = {name: fmu for name, (_, fmu, _, _) in system_of(load_scenario(PAPER))[0].items()}
    tool = Path(sys.executable).with_name("fmutool")
    for name, fmu in fmus.items():
        assert validate_fmu(str(fmu)) == []
        if tool.is_file():
            out = subprocess.run([str(tool), "-input", str(fmu), "-check"], capture_output=True, text=True)
            text = out.stdout + out.stderr
            assert "compliant with FMI-2.0" in text and "No semantic error" in text, text
        ours, theirs = read_model_description(str(fmu)), read_model_description(str(originals[name]))
        assert ours.guid != theirs.guid
        assert "native" in ours.generationTool

        def interface(md):
            return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit, v.start, v.min, v.max)
                    for v in md.modelVariables]

        assert interface(ours) == interface(theirs)


class Unit(fmu_helpers.Unit):
    """One FMU in fmpy (this process), with its logger messages collected; steps report failure as False."""

    def __init__(self, fmu, name="unit"):
        super().__init__(fmu, name, collect_messages=True)

    def step(self, t, dt=0.05):
        from fmpy.fmi1 import FMICallException

        try:
            self.slave.doStep(t, dt)
        except FMICallException:
            return False
        return True

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_faults_as_the_pythonfmu_fmus(paper_fmus):
    fmus, units = paper_fmus
    params = units["wing"][2]
    wing = Unit(fmus["wing"])
    seen = wing.messages
    wing.start(**params)
    assert wing.step(0.0)
    wing.set(heave=float("nan"))
    assert not wing.step(0.05)
    assert "heave = nan: expected a finite number" in seen[-1][1] and seen[-1][0] == 3
    wing.set(heave=0.1)  # a finite value again: the step goes on from the state as it was
    assert wing.step(0.05)
    wing.set(heave=100.0)  # beyond twice the depth: a warning, the step is taken
    assert wing.step(0.1)
    assert any(s == 1 and "input heave = 100" in m for s, m in seen)
    wing.set(heave=0.1, ship_speed=40.0)  # beyond a ship's speed: a warning, the step is taken
    assert wing.step(0.15)
    assert any(s == 1 and "input ship_speed = 40.0 m/s is beyond +/-30" in m for s, m in seen)
    wing.slave.terminate()
    assert not wing.step(0.2)
    assert "fmi2Terminate was called" in seen[-1][1]
    wing.slave.freeInstance()
    # a ship going astern: the wing stops with the input's name, value and what it expects, as the pythonfmu one
    unit = Unit(fmus["wing"])
    seen = unit.messages
    unit.start(**params)
    unit.set(ship_speed=-2.0)
    assert not unit.step(0.0)
    assert ("fmi2DoStep at t = 0 s: ship_speed = -2.0 m/s: expected a speed through the water > 0 m/s"
            in seen[-1][1]), seen[-1][1]
    assert not unit.step(0.05)
    assert "the unit stopped after an error" in seen[-1][1]
    unit.close()
    # a bad parameter (its range), and one the tables were not computed for
    for bad, expected in (({"chi": -1.0}, "chi = -1.0: expected >= 0"),
                          ({"significant_wave_height": 3.0}, "significant_wave_height = 3.0 m: this native FMU's "
                                                             "tables were computed at export for 5.0")):
        unit = Unit(fmus["wing"])
        seen = unit.messages
        unit.start(**{**params, **bad})
        assert expected in seen[-1][1], seen[-1][1]
        assert not unit.step(0.0)
        assert "the unit stopped after an error" in seen[-1][1]
        unit.close()
    hull = Unit(fmus["hull"])
    seen = hull.messages
    hull.start(**units["hull"][2])
    assert not hull.step(0.0, 0.1)
    assert "step size 0.10000000000000001 s" in seen[-1][1] and "0.050000000000000003" in seen[-1][1]
    hull.close()


#: the Wing alone with its ship_speed input connected and varying (a surge unit's output): the wing's settings
SHIP_SPEED_VARIANTS = {
    "linear lift": [],
    "NACA 0012 static, Wagner and added mass": ["wing.lift_model=naca0012_static", "wing.unsteady=true"],
    "Leishman-Beddoes dynamic stall, Wagner and added mass": ["wing.lift_model=naca0012_dynamic_stall",
                                                              "wing.unsteady=true"],
}


def drive_wing(fmu, params, ship_speed, steps=12000, dt=0.05):
    """Every output of the Wing FMU alone over ``steps``: a harmonic hull motion and self-pitch (period 10.5 s)
    in the scenario's sea, ship_speed(t) set before each step (None: never set)."""
    # a pythonfmu FMU run before in this process (the same embedded package) was extracted into a folder gone
    # with its close: import from this extraction, as flapfoil's master does before it instantiates
    _forget_stale_embedded_modules()
    unit = Unit(fmu)
    unit.start(**params)
    outputs = [v.name for v in unit.md.modelVariables if v.causality == "output"]
    w = 0.6
    rows = []
    for k in range(steps):
        t = (k + 1) * dt  # the inputs at the step's end (the master's Gauss-Seidel order)
        s, c = math.sin(w * t), math.cos(w * t)
        s1, c1 = math.sin(w * t + 1.0), math.cos(w * t + 1.0)
        values = dict(heave=1.5 * s, heave_velocity=1.5 * w * c, heave_acceleration=-1.5 * w * w * s,
                      pitch=0.05 * s1, pitch_velocity=0.05 * w * c1, pitch_acceleration=-0.05 * w * w * s1,
                      theta=0.25 * math.sin(w * t + 0.5))
        if ship_speed is not None:
            values["ship_speed"] = ship_speed(t)
        unit.set(**values)
        assert unit.step(k * dt, dt), unit.messages[-1:]
        rows.append(unit.get(*outputs))
    unit.close()
    return dict(zip(outputs, np.array(rows).T))


@pytest.mark.parametrize("variant", list(SHIP_SPEED_VARIANTS))
def test_the_native_wing_equals_the_pythonfmu_wing_with_ship_speed_varying(variant, tmp_path):
    """ship_speed a slow sinusoid, 20 % about the nominal speed (period 300 s): every output of the native
    Wing agrees with the pythonfmu Wing's to AGREEMENT of its largest value over 600 s."""
    scenario = load_scenario(PAPER, SHIP_SPEED_VARIANTS[variant])
    units, _, step = system_of(scenario)
    _, fmu, params, _ = units["wing"]
    native = native_build.build_native_fmu(fmu, params, step, tmp_path / "native", ("linux64",))
    nominal = params["speed"]

    def ship_speed(t):
        return nominal * (1.0 + 0.2 * math.sin(2 * math.pi * t / 300.0))

    reference = drive_wing(fmu, params, ship_speed)
    ours = drive_wing(native, params, ship_speed)
    worst = {name: float(np.max(np.abs(ours[name] - a)) / (np.max(np.abs(a)) or 1.0))
             for name, a in reference.items()}
    assert max(worst.values()) <= AGREEMENT, {k: v for k, v in worst.items() if v > AGREEMENT}
    # the input is used: the wing's loads differ from the run at the nominal speed by far more than that
    fixed = drive_wing(fmu, params, None, steps=2000)
    for name in ("lift", "thrust", "inflow_angle", "pivot_torque"):
        a, b = reference[name][:2000], fixed[name]
        assert np.max(np.abs(a - b)) > 1e-3 * np.max(np.abs(b)), name
    if "stall" in variant:  # the stall model is exercised
        assert 0.0 < np.mean(reference["stalled"]) < 0.9


def test_fmu_states_repeat_a_run_and_instances_are_independent(paper_fmus):
    fmus, units = paper_fmus
    hull_a, hull_b = Unit(fmus["hull"], "a"), Unit(fmus["hull"], "b")
    for h in (hull_a, hull_b):
        h.start(**units["hull"][2])
    names = ("heave", "pitch", "heave_acceleration", "wave_elevation")
    for k in range(400):  # b is pushed by a force a never sees
        hull_a.step(k * 0.05)
        hull_b.set(external_heave_force=1e5 * np.sin(0.3 * k))
        hull_b.step(k * 0.05)
    state = hull_a.slave.getFMUstate()
    serialized = hull_a.slave.serializeFMUstate(state)
    later = []
    for k in range(400, 700):  # across a block of wave sums (256 steps)
        hull_a.step(k * 0.05)
        later.append(hull_a.get(*names))
    hull_a.slave.setFMUstate(hull_a.slave.deSerializeFMUstate(serialized))
    again = []
    for k in range(400, 700):
        hull_a.step(k * 0.05)
        again.append(hull_a.get(*names))
    assert again == later  # bit for bit
    alone = Unit(fmus["hull"], "alone")
    alone.start(**units["hull"][2])
    for k in range(700):
        alone.step(k * 0.05)
    assert alone.get(*names) == later[-1]
    assert hull_b.get(*names) != later[-1]
    hull_a.slave.freeFMUstate(state)
    for h in (hull_a, hull_b, alone):
        h.close()


HOST_C = r'''
/* host LIBRARY RESOURCES_URI GUID STEPS CYCLES [VR=VALUE ...] -- VR OUT... : steps the FMU alone (inputs held at
   their start values) and prints the outputs after the last step; CYCLES instantiate/initialise/step/free
   cycles (the last one printed).  "maps": whether a libpython is mapped into the process. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _WIN32
#include <windows.h>
#define LOAD(p) (void *)LoadLibraryA(p)
#define SYMBOL(l, n) (void *)GetProcAddress((HMODULE)(l), n)
#else
#include <dlfcn.h>
#define LOAD(p) dlopen(p, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(l, n) dlsym(l, n)
#endif
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)e; (void)category;
    printf("LOG %d %s %s\n", (int)status, name, message);
}

#define GET(name) name##TYPE *name = (name##TYPE *)SYMBOL(lib, #name); if (!name) { printf("MISSING %s\n", #name); return 3; }

int main(int argc, char **argv)
{
    void *lib = LOAD(argv[1]);
    if (!lib) { printf("LOAD failed\n"); return 4; }
    GET(fmi2Instantiate) GET(fmi2SetupExperiment) GET(fmi2EnterInitializationMode) GET(fmi2ExitInitializationMode)
    GET(fmi2DoStep) GET(fmi2GetReal) GET(fmi2SetReal) GET(fmi2SetInteger) GET(fmi2Terminate) GET(fmi2FreeInstance)
    int steps = atoi(argv[4]), cycles = atoi(argv[5]), first_out = 6;
    while (first_out < argc && strcmp(argv[first_out], "--") != 0) ++first_out;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    for (int cycle = 0; cycle < cycles; ++cycle) {
        fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2False);
        if (!c) { printf("INSTANTIATE NULL\n"); return 5; }
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        for (int i = 6; i < first_out; ++i) { /* VR=VALUE: a Real, VR:VALUE an Integer */
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
            char *sep = strpbrk(argv[i], "=:");
            if (*sep == '=') { fmi2Real x = strtod(sep + 1, NULL); fmi2SetReal(c, &vr, 1, &x); }
            else { fmi2Integer x = atoi(sep + 1); fmi2SetInteger(c, &vr, 1, &x); }
        }
        if (fmi2ExitInitializationMode(c) != fmi2OK) { printf("EXIT failed\n"); return 6; }
        for (int k = 0; k < steps; ++k)
            if (fmi2DoStep(c, k * 0.05, 0.05, fmi2True) != fmi2OK) { printf("STEP %d failed\n", k); return 7; }
        if (cycle == cycles - 1)
            for (int i = first_out + 1; i < argc; ++i) {
                fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
                fmi2Real x;
                fmi2GetReal(c, &vr, 1, &x);
                printf("OUT %u %.17g\n", (unsigned)vr, x);
            }
        fmi2Terminate(c);
        fmi2FreeInstance(c);
    }
#ifndef _WIN32
    FILE *maps = fopen("/proc/self/maps", "r");
    char line[4096];
    int python = 0;
    while (maps && fgets(line, sizeof line, maps)) python |= strstr(line, "libpython") != NULL;
    if (maps) fclose(maps);
    printf("PYTHON MAPPED %d\n", python);
#endif
    return 0;
}
'''


def compile_host(tmp_path, compiler, name):
    source = tmp_path / "host.c"
    source.write_text(HOST_C)
    out = tmp_path / name
    command = compiler + ["-std=c99", "-O2", "-I", str(native_build.FMI_HEADERS), "-o", str(out), str(source)]
    if not name.endswith(".exe"):
        command.append("-ldl")
    subprocess.run(command, check=True, capture_output=True)
    return out


def host_arguments(fmu, folder, params, outputs, steps=1200, cycles=1, windows=False):
    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    model = md.coSimulation.modelIdentifier
    library = Path(folder) / "binaries" / ("win64" if windows else "linux64") / f"{model}{'.dll' if windows else '.so'}"
    resources = (Path(folder) / "resources").resolve()
    uri = ("file:///" + str(resources).replace("\\", "/")) if not windows else "file:///Z:" + str(resources)
    vars_ = {v.name: v for v in md.modelVariables}
    sets = [f"{vars_[k].valueReference}{'=' if vars_[k].type == 'Real' else ':'}{float(v) if vars_[k].type == 'Real' else int(v)!r}"
            for k, v in params.items() if vars_[k].type in ("Real", "Integer")]
    return [str(library), uri, md.guid, str(steps), str(cycles), *sets, "--",
            *[str(vars_[o].valueReference) for o in outputs]]


def parse_outputs(stdout):
    return [float(line.split()[2]) for line in stdout.splitlines() if line.startswith("OUT ")]


def fmpy_outputs(fmu, params, outputs, steps=1200):
    unit = Unit(fmu)
    unit.start(**params)
    for k in range(steps):
        unit.step(k * 0.05)
    values = unit.get(*outputs)
    unit.close()
    return values


HULL_OUT = ("heave", "pitch", "heave_velocity", "pitch_acceleration", "wave_elevation")


def test_a_c_host_that_loads_no_python_runs_them(paper_fmus, tmp_path):
    """An empty environment (no PYTHONHOME, PYTHONPATH, LD_LIBRARY_PATH): the host maps no libpython and steps
    the Hull alone as fmpy does in this process."""
    fmus, units = paper_fmus
    host = compile_host(tmp_path, build.c_compiler(), "host")
    args = host_arguments(fmus["hull"], tmp_path / "hull", units["hull"][2], HULL_OUT)
    done = subprocess.run([str(host), *args], capture_output=True, text=True, env={}, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "PYTHON MAPPED 0" in done.stdout
    assert parse_outputs(done.stdout) == fmpy_outputs(fmus["hull"], units["hull"][2], HULL_OUT)
    ldd = subprocess.run(["ldd", args[0]], capture_output=True, text=True).stdout
    assert "python" not in ldd.lower()


@needs_mingw
@pytest.mark.skipif(shutil.which("wine") is None, reason="no Wine to run the win64 host (apt-get install wine64)")
def test_the_win64_binaries_run_under_wine_like_the_linux_ones(paper_fmus, tmp_path):
    fmus, units = paper_fmus
    host = compile_host(tmp_path, [MINGW], "host.exe")
    env = {**os.environ, "WINEDEBUG": "-all", "WINEPREFIX": str(tmp_path / "wine")}
    for name, outputs in (("hull", HULL_OUT), ("wing", ("thrust", "heave_force", "incident_vertical_velocity")),
                          ("controller", ("theta",))):
        args = host_arguments(fmus[name], tmp_path / name, units[name][2], outputs, windows=True)
        done = subprocess.run(["wine", str(host), *args], capture_output=True, text=True, env=env, timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr
        windows = parse_outputs(done.stdout)
        linux = fmpy_outputs(fmus[name], units[name][2], outputs)
        assert len(windows) == len(outputs)
        # another C library's sin and cos: within rounding of the signals
        assert np.allclose(windows, linux, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(linux)))), (windows, linux)


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="no valgrind")
def test_no_leak_over_1000_instantiate_free_cycles(paper_fmus, tmp_path):
    fmus, units = paper_fmus
    host = compile_host(tmp_path, build.c_compiler(), "host")
    for name, cycles, steps in (("controller", 1000, 2), ("hull", 1000, 0), ("hull", 20, 300), ("wing", 20, 300)):
        args = host_arguments(fmus[name], tmp_path / name, units[name][2], (), steps=steps, cycles=cycles)
        done = subprocess.run(["valgrind", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
                               "--error-exitcode=9", str(host), *args], capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, done.stderr[-3000:]
        assert "definitely lost: 0 bytes" in done.stderr or "no leaks are possible" in done.stderr


@needs_mingw  # export --native builds both platforms
def test_libcosim_runs_the_native_osp_export_like_the_jacobi_master(tmp_path):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    duration = 120.0
    scenario = load_scenario(PAPER, [f"simulation.duration={duration}", "simulation.algorithm=jacobi",
                                     "simulation.output_interval=0.05"])
    folder = export_osp(scenario, tmp_path / "osp", native=True)
    for model in ("Hull", "PitchController", "Wing"):
        assert "native" in read_model_description(str(folder / f"{model}.fmu")).generationTool
    execution = CosimExecution.from_osp_config_file(str(folder))
    index = {(s.name.decode() if isinstance(s.name, bytes) else s.name): s.index for s in execution.slave_infos()}
    observer = CosimObserver.create_time_series(buffer_size=int(duration / 0.05) + 10)
    execution.add_observer(observer)
    signals = [("hull", "Hull", "heave"), ("hull", "Hull", "pitch"), ("wing", "Wing", "thrust"),
               ("controller", "PitchController", "theta")]
    vrs = {}
    for inst, model, name in signals:
        vrs[(inst, name)] = {v.name: v.valueReference
                             for v in read_model_description(str(folder / f"{model}.fmu")).modelVariables}[name]
        observer.start_time_series(index[inst], vrs[(inst, name)], CosimVariableType.REAL)
    assert execution.simulate_until(int(round(duration * 1e9)))
    reference = run_master(scenario)
    n = int(round(duration / 0.05)) + 1
    for inst, model, name in signals:
        times, _, values = observer.time_series_real_samples(index[inst], vrs[(inst, name)], from_step=0,
                                                             sample_count=n + 5)
        t = np.array(times) / 1e9
        ours = np.interp(t, reference.time, reference.columns[f"{inst}.{name}"])
        scale = np.max(np.abs(reference.columns[f"{inst}.{name}"]))
        assert t[-1] >= duration - 0.06
        assert np.max(np.abs(np.array(values) - ours)) <= 1e-9 * scale, name


def test_fmpy_simulate_fmu_runs_each_alone_like_the_pythonfmu_fmu(paper_fmus):
    """fmpy's own driver (simulate_fmu: its default experiment, inputs at their start values)."""
    from fmpy import simulate_fmu

    fmus, units = paper_fmus
    originals = {name: fmu for name, (_, fmu, _, _) in system_of(load_scenario(PAPER))[0].items()}
    for name, fmu in fmus.items():
        start = {k: v for k, v in units[name][2].items()}
        ours = simulate_fmu(str(fmu), stop_time=120.0, start_values=start, output_interval=0.05)
        theirs = simulate_fmu(str(originals[name]), stop_time=120.0, start_values=start, output_interval=0.05)
        assert ours.dtype.names == theirs.dtype.names and len(ours) == len(theirs) == 2401
        for column in ours.dtype.names[1:]:
            scale = np.max(np.abs(theirs[column])) or 1.0
            assert np.max(np.abs(ours[column] - theirs[column])) <= AGREEMENT * scale, (name, column)
        moving = "heave" if name == "hull" else "incident_vertical_velocity" if name == "wing" else None
        if moving:
            assert np.max(np.abs(theirs[moving])) > 0.5


@needs_mingw  # export --native builds both platforms
def test_the_native_ssp_export_carries_the_native_fmus_and_no_fit_file(tmp_path):
    from flapfoil.orchestrator.export import export_ssp, read_ssp

    path = export_ssp(load_scenario(PAPER, ["ship.speed_kn=9.7"]), tmp_path / "paper.ssp", native=True)
    components, _, _ = read_ssp(path)
    with zipfile.ZipFile(path) as z:
        for instance, (member, params) in components.items():
            z.extract(member, tmp_path)
            md = read_model_description(str(tmp_path / member))
            assert "native" in md.generationTool, instance
            assert "hull_fit_file" not in params
