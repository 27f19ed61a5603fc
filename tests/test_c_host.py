"""The FMUs in a host that is not Python: a bare C host (dlopen RTLD_LOCAL, functions by dlsym), no LD_PRELOAD,
an empty environment.  The host is compiled here from the C below, against the FMI 2.0 headers fmpy ships.
Also what the Linux binary and the build's layout change for every host: instantiate/free cycles that keep
nothing (fmpy, in this process)."""

import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import session_fmu_cache
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from flapfoil.fmus import build, pythonfmu_fix
from flapfoil.fmus.build import UNITS
from flapfoil.orchestrator.fmu_cache import ensure_fmu

COMPILER = build.c_compiler()
pytestmark = pytest.mark.skipif(COMPILER is None, reason="no C compiler (gcc or cc) to build the C host with")

HOST_C = r'''
/* host BINARY RESOURCES_URI GUID MODE N_STEPS VR...
   MODE run: terminate and free; quiet: the same, instantiated with logging off; leave: exit without terminate
   or free; late: terminate and free from an atexit handler registered before the FMU was loaded (it runs after
   the FMU's own clean-up at exit); embed: the host runs a Python of its own (HOST_LIBPYTHON, HOST_PYTHON) and
   finalises it before terminate and free.
   HOST_STRING_VR, HOST_STRING_VALUE: a String parameter set in initialization mode.
   After a failed call the host goes on to fmi2Terminate and fmi2FreeInstance, as a careless host would. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <wchar.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    char text[8192];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args); /* what hosts do: the message is a printf format */
    va_end(args);
    for (char *p = text; *p; ++p) if (*p == '\n') *p = '|'; /* one line a message */
    (void)env;
    printf("LOG status=%d category=%s name=%s message=%s\n", (int)status, category ? category : "(NULL)",
           name ? name : "(NULL)", text);
    fflush(stdout);
}

#define GET(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { printf("MISSING %s\n", #name); return 3; }

static fmi2TerminateTYPE *late_terminate;
static fmi2FreeInstanceTYPE *late_free;
static fmi2Component late_instance;

static void at_exit(void)
{
    if (late_instance == NULL) return;
    printf("TERMINATE %d\n", (int)late_terminate(late_instance));
    late_free(late_instance);
    printf("FREED\n");
    fflush(stdout);
}

static void *python;

static void embed_python(void)
{
    python = dlopen(getenv("HOST_LIBPYTHON"), RTLD_NOW | RTLD_GLOBAL);
    if (!python) { printf("HOST PYTHON %s\n", dlerror()); exit(8); }
    wchar_t *(*decode)(const char *, size_t *) = dlsym(python, "Py_DecodeLocale");
    void (*set_name)(const wchar_t *) = dlsym(python, "Py_SetProgramName");
    void (*init)(int) = dlsym(python, "Py_InitializeEx");
    void *(*save)(void) = dlsym(python, "PyEval_SaveThread");
    set_name(decode(getenv("HOST_PYTHON"), NULL));
    init(0);
    save();
}

static void finalise_python(void)
{
    int (*ensure)(void) = dlsym(python, "PyGILState_Ensure");
    int (*finalize)(void) = dlsym(python, "Py_FinalizeEx");
    ensure();
    printf("FINALISED %d\n", finalize());
    fflush(stdout);
}

int main(int argc, char **argv)
{
    if (argc < 6) { fprintf(stderr, "usage: host BINARY URI GUID MODE STEPS VR...\n"); return 2; }
    const char *mode = argv[4];
    int steps = atoi(argv[5]);
    if (strcmp(mode, "late") == 0) atexit(at_exit);
    if (strcmp(mode, "embed") == 0) embed_python();
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("DLOPEN %s\n", dlerror()); return 4; }
    GET(fmi2Instantiate) GET(fmi2SetupExperiment) GET(fmi2EnterInitializationMode) GET(fmi2ExitInitializationMode)
    GET(fmi2DoStep) GET(fmi2GetReal) GET(fmi2SetString) GET(fmi2Terminate) GET(fmi2FreeInstance)
    GET(fmi2GetRealStatus) GET(fmi2DeSerializeFMUstate)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("unit", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False,
                                      strcmp(mode, "quiet") == 0 ? fmi2False : fmi2True);
    if (c == NULL) { printf("INSTANTIATE NULL\n"); return 0; }
    printf("INSTANTIATE ok\n");
    fflush(stdout);
    int n = argc - 6;
    fmi2ValueReference vr[256];
    fmi2Real value[256];
    for (int i = 0; i < n && i < 256; ++i) vr[i] = (fmi2ValueReference)strtoul(argv[6 + i], NULL, 10);
    fmi2Status s = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    if (s == fmi2OK) s = fmi2EnterInitializationMode(c);
    if (s == fmi2OK && getenv("HOST_STRING_VR")) {
        fmi2ValueReference svr = (fmi2ValueReference)strtoul(getenv("HOST_STRING_VR"), NULL, 10);
        fmi2String text = getenv("HOST_STRING_VALUE");
        s = fmi2SetString(c, &svr, 1, &text);
    }
    if (s == fmi2OK) s = fmi2ExitInitializationMode(c);
    if (s == fmi2OK && getenv("HOST_GARBAGE_STATE")) {
        fmi2FMUstate state = NULL;
        s = fmi2DeSerializeFMUstate(c, (const fmi2Byte *)"garbage", 7, &state);
    }
    double h = 0.05;
    for (int k = 0; k < steps && s == fmi2OK; ++k) s = fmi2DoStep(c, k * h, h, fmi2True);
    if (s == fmi2OK) s = fmi2GetReal(c, vr, (size_t)n, value);
    if (s == fmi2OK) {
        printf("VALUES");
        for (int i = 0; i < n; ++i) printf(" %.17g", value[i]);
        printf("\n");
        fmi2Real last;
        if (fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last) == fmi2OK) printf("LASTTIME %.17g\n", last);
    } else {
        printf("FAILED %d\n", (int)s);
    }
    fflush(stdout);
    if (strcmp(mode, "leave") == 0) { printf("LEAVING\n"); return 0; }
    if (strcmp(mode, "late") == 0) {
        late_terminate = fmi2Terminate; late_free = fmi2FreeInstance; late_instance = c;
        printf("LEAVING\n");
        return 0;
    }
    if (strcmp(mode, "embed") == 0) finalise_python();
    printf("TERMINATE %d\n", (int)fmi2Terminate(c));
    fflush(stdout);
    fmi2FreeInstance(c);
    printf("FREED\n");
    return 0;
}
'''

STEPS = 5


@pytest.fixture(autouse=True)
def fmu_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLAPFOIL_CACHE", str(session_fmu_cache(tmp_path_factory)))


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    import fmpy

    folder = tmp_path_factory.mktemp("c_host")
    (folder / "host.c").write_text(HOST_C)
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(COMPILER + ["-O1", f"-I{headers}", "-o", str(folder / "host"), str(folder / "host.c"), "-ldl"],
                   check=True, capture_output=True)
    return folder / "host"


class Unzipped:
    def __init__(self, fmu, folder):
        folder.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        self.folder = folder
        self.md = read_model_description(str(fmu))
        self.binary = folder / "binaries" / "linux64" / f"{self.md.coSimulation.modelIdentifier}.so"
        self.uri = (folder / "resources").as_uri()
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]


def run_host(host, unit, mode, vrs=None, uri=None, steps=STEPS, env=None):
    """The host's lines and exit code, run in an environment with nothing but ``env``."""
    vrs = [v.valueReference for v in unit.outputs] if vrs is None else vrs
    done = subprocess.run([str(host), str(unit.binary), uri or unit.uri, unit.md.guid, mode, str(steps),
                           *map(str, vrs)], env=env or {}, capture_output=True, text=True, timeout=120)
    return done.returncode, done.stdout.splitlines(), done.stderr


def logged(lines):
    return [line for line in lines if line.startswith("LOG ")]


def values_of(lines):
    (line,) = [x for x in lines if x.startswith("VALUES")]
    return [float(x) for x in line.split()[1:]]


def fmpy_reference(unit_name, steps=STEPS):
    """The same calls from a Python host (fmpy, in this process)."""
    fmu, unzipped = ensure_fmu(unit_name)
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="unit")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for k in range(steps):
            slave.doStep(k * 0.05, 0.05)
        out = slave.getReal([v.valueReference for v in md.modelVariables
                             if v.causality == "output" and v.type == "Real"])
        slave.terminate()
    finally:
        slave.freeInstance()
    return out


@pytest.mark.parametrize("unit_name", list(UNITS))
def test_every_fmu_runs_in_a_c_host_with_nothing_preloaded(host, tmp_path, unit_name):
    unit = Unzipped(ensure_fmu(unit_name)[0], tmp_path / "fmu")
    code, lines, err = run_host(host, unit, "run")
    assert code == 0, (lines, err[-2000:])
    assert "INSTANTIATE ok" in lines and "TERMINATE 0" in lines and "FREED" in lines, lines
    assert f"LASTTIME {STEPS * 0.05!r}" in lines
    assert not any("category=(NULL)" in line for line in lines), lines
    values = values_of(lines)
    assert len(values) == len(unit.outputs) and all(math.isfinite(v) for v in values)
    # the very model the Python host runs: same values (different processes, so to a tolerance)
    np.testing.assert_allclose(values, fmpy_reference(unit_name), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("unit_name", ["hull", "wing"])
def test_a_c_host_may_exit_without_terminate_and_free_or_free_at_its_own_exit(host, tmp_path, unit_name):
    unit = Unzipped(ensure_fmu(unit_name)[0], tmp_path / "fmu")
    code, lines, err = run_host(host, unit, "leave")
    assert code == 0 and lines[-1] == "LEAVING", (code, lines, err[-2000:])
    # terminate and free from an atexit handler that runs after the FMU's static destructors
    code, lines, err = run_host(host, unit, "late")
    assert code == 0, (code, lines, err[-2000:])
    assert lines[-3:] == ["LEAVING", "TERMINATE 0", "FREED"], lines


def test_calls_after_the_hosts_own_python_is_finalised_return_error_and_free_does_not_crash(host, tmp_path):
    """A host that embeds a Python of its own and finalises it before it terminates and frees the FMU."""
    import sysconfig

    runtime = build.python_runtime()
    if not runtime.path:
        pytest.skip("the build's Python has no shared libpython")
    unit = Unzipped(ensure_fmu("wing")[0], tmp_path / "fmu")
    code, lines, err = run_host(host, unit, "embed", env={"HOST_LIBPYTHON": runtime.path,
                                                          "HOST_PYTHON": sys.executable})
    assert code == 0, (code, lines, err[-2000:])
    assert "INSTANTIATE ok" in lines and "FINALISED 0" in lines and lines[-2:] == ["TERMINATE 3", "FREED"], lines
    assert any("Python has been finalised" in line and "category=logStatusError" in line for line in lines), lines
    assert sysconfig.get_config_var("VERSION") == runtime.version


@pytest.mark.parametrize("mode", ["run", "quiet"])
def test_a_host_python_without_numpy_gets_null_and_a_message_naming_numpy(host, tmp_path, mode):
    """FLAPFOIL_PYTHON selects the environment the FMU runs in: here a venv without numpy (logging on and off:
    a failed instantiation is reported whatever the host asked)."""
    venv = tmp_path / "no_numpy"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    unit = Unzipped(ensure_fmu("wing")[0], tmp_path / "fmu")
    code, lines, err = run_host(host, unit, mode, env={"FLAPFOIL_PYTHON": str(venv / "bin" / "python3")})
    assert code == 0 and "INSTANTIATE NULL" in lines, (code, lines, err[-2000:])
    (message,) = logged(lines)
    assert "category=logStatusFatal" in message and "No module named 'numpy'" in message, lines


def test_a_message_with_percent_signs_reaches_the_host_as_text(host, tmp_path):
    """pythonfmu hands its message over as the printf format: a '%s' in it (here in a bad value the error names)
    read arguments that were never passed.  The bad parameter stops the unit: its first fmi2DoStep is refused
    with fmi2Error (pythonfmu's fmi2Discard for a refused step, mapped by the shim), and it ends normally."""
    unit = Unzipped(ensure_fmu("hull")[0], tmp_path / "fmu")
    vr = {v.name: v.valueReference for v in unit.md.modelVariables}["hull_data_set"]
    bad = "no%s%s%s%s%s%s%s%s_such_hull"
    code, lines, err = run_host(host, unit, "run", env={"HOST_STRING_VR": str(vr), "HOST_STRING_VALUE": bad})
    assert code == 0, (code, lines, err[-2000:])
    assert any(bad in line and "category=logStatusError" in line for line in logged(lines)), lines
    assert "FAILED 3" in lines and lines[-2:] == ["TERMINATE 0", "FREED"], lines


def test_calls_after_an_fmi2fatal_are_refused_and_free_leaves_the_released_objects_alone(host, tmp_path):
    """pythonfmu turns an exception into fmi2Fatal and releases the instance's Python objects without forgetting
    them: here fmi2DeSerializeFMUstate of bytes that are no state.  The shim refuses every later call
    with fmi2Error and fmi2FreeInstance does not touch what pythonfmu released.  The slaves let no exception out
    of their own methods; a state that is not one (bytes that do not deserialise) still raises inside pythonfmu."""
    unit = Unzipped(ensure_fmu("hull")[0], tmp_path / "fmu")
    code, lines, err = run_host(host, unit, "run", env={"HOST_GARBAGE_STATE": "1"})
    assert code == 0, (code, lines, err[-2000:])
    assert "FAILED 4" in lines and any("category=logStatusFatal" in line for line in logged(lines)), lines
    assert lines[-2:] == ["TERMINATE 3", "FREED"], lines
    assert any("an earlier call failed with fmi2Fatal" in line for line in logged(lines)), lines


NON_ASCII = "réseau ø 日本 100%"


def test_an_fmu_unzipped_under_a_non_ascii_folder_runs_in_the_c_host(host, tmp_path):
    unit = Unzipped(ensure_fmu("controller")[0], tmp_path / NON_ASCII / "fmu")
    assert "%C3%A9" in unit.uri and "%25" in unit.uri
    code, lines, err = run_host(host, unit, "run")
    assert code == 0 and "TERMINATE 0" in lines, (code, lines, err[-2000:])
    # the other file URI forms FMI allows
    path = str(unit.folder / "resources")
    for uri in ("file:" + unit.uri[len("file://"):], "file://localhost" + unit.uri[len("file://"):]):
        code, lines, err = run_host(host, unit, "run", uri=uri)
        assert code == 0 and "TERMINATE 0" in lines, (uri, lines, err[-2000:])
    code, lines, err = run_host(host, unit, "run", uri="file://elsewhere" + unit.uri[len("file://"):])
    assert "INSTANTIATE NULL" in lines and any("another host" in line for line in lines), lines
    # a folder that is not the FMU's resources: refused with a message (pythonfmu called a NULL class)
    code, lines, err = run_host(host, unit, "run", uri=unit.folder.as_uri())
    assert code == 0 and "INSTANTIATE NULL" in lines, (code, lines, err[-2000:])
    assert any("slavemodule.txt" in line and "category=logStatusError" in line for line in lines), lines
    assert Path(path).is_dir()


SIMULATE = r'''
import sys
from fmpy import simulate_fmu
result = simulate_fmu(sys.argv[1], stop_time=1.0, output_interval=0.05)
print("ROWS", len(result))
'''


def test_fmpys_simulate_fmu_runs_with_a_non_ascii_temporary_folder(tmp_path):
    """simulate_fmu unzips the FMU under TMPDIR, and fmpy percent-encodes the resources URI."""
    temp = tmp_path / NON_ASCII
    temp.mkdir()
    fmu = shutil.copy(ensure_fmu("controller")[0], tmp_path / "PitchController.fmu")
    env = dict(os.environ, TMPDIR=str(temp))
    done = subprocess.run([sys.executable, "-c", SIMULATE, str(fmu)], env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, (done.returncode, done.stderr[-2000:])
    assert "ROWS 21" in done.stdout


def test_without_a_c_compiler_the_fmu_keeps_pythonfmus_library_which_needs_libpython_preloaded(
        host, tmp_path, monkeypatch):
    monkeypatch.setattr(build, "c_compiler", lambda: None)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        fmu = build.build_fmu("controller", tmp_path / "built")
    with zipfile.ZipFile(fmu) as z:
        binaries = sorted(n for n in z.namelist() if n.startswith("binaries/linux64/"))
        library = z.read("binaries/linux64/PitchController.so")
        md = ET.fromstring(z.read("modelDescription.xml"))
    assert binaries == ["binaries/linux64/PitchController.so"]
    assert pythonfmu_fix.is_patched(library) and pythonfmu_fix._finalizer_offset(library) is not None
    assert "preload" in md.find("VendorAnnotations/Tool/Requires").get("linux64")
    unit = Unzipped(fmu, tmp_path / "fmu")
    code, lines, _ = run_host(host, unit, "run")
    assert code == 4 and "undefined symbol" in lines[0], lines
    runtime = build.python_runtime()
    if not runtime.path:
        pytest.skip("the build's Python has no shared libpython to preload")
    env = {"LD_PRELOAD": runtime.path, "PATH": str(Path(sys.executable).parent)}
    code, lines, err = run_host(host, unit, "run", env=env)
    assert code == 0 and "TERMINATE 0" in lines, (code, lines, err[-2000:])
    # and a Python host runs it as before
    slave = FMU2Slave(guid=unit.md.guid, unzipDirectory=str(unit.folder), modelIdentifier="PitchController",
                      instanceName="unit")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.05)
    slave.terminate()
    slave.freeInstance()


def test_the_shim_forwards_every_fmi2_cosimulation_function_and_records_what_the_fmu_needs(tmp_path):
    fmu = ensure_fmu("wing")[0]
    unit = Unzipped(fmu, tmp_path / "fmu")
    backend = unit.binary.with_name("Wing.pythonfmu.so")
    assert pythonfmu_fix.is_patched(backend.read_bytes())
    assert pythonfmu_fix._finalizer_offset(unit.binary.read_bytes()) is None  # the shim, not pythonfmu's

    def exported(path):
        out = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True, check=True)
        return {line.split()[-1] for line in out.stdout.splitlines() if line.split()[-1].startswith("fmi2")}

    if shutil.which("nm") is None:
        pytest.skip("no nm")
    assert exported(unit.binary) == exported(backend) and len(exported(unit.binary)) == 34
    requires = ET.parse(unit.folder / "modelDescription.xml").getroot().find("VendorAnnotations/Tool/Requires")
    runtime = build.python_runtime()
    assert requires.get("python") == runtime.version and requires.get("numpy") == f">={np.__version__}"
    assert runtime.soname in requires.get("linux64")


BUILD_AFTER_RUN = r'''
import sys, zipfile
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, unzipped, out = sys.argv[1:]
md = read_model_description(fmu)
slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="first")
slave.instantiate(); slave.terminate(); slave.freeInstance()
assert "resources" in sys.modules["pythonfmu"].__file__  # the FMU's own copy of pythonfmu, without binaries
from flapfoil.fmus.build import build_fmu
print(sorted(n for n in zipfile.ZipFile(build_fmu("controller", out)).namelist() if n.startswith("binaries/")))
'''


def test_an_fmu_built_after_a_pythonfmu_fmu_ran_in_the_process_has_its_binaries(tmp_path):
    fmu, unzipped = ensure_fmu("controller")
    done = subprocess.run([sys.executable, "-c", BUILD_AFTER_RUN, str(fmu), str(unzipped), str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert done.returncode == 0, done.stderr[-3000:]
    expected = ["binaries/linux64/PitchController.so", "binaries/win64/PitchController.dll"]
    if COMPILER is not None:
        expected.insert(0, "binaries/linux64/PitchController.pythonfmu.so")
    assert done.stdout.split("\n")[-2] == repr(expected)



def live(kind_name):
    import gc

    return [o for o in gc.get_objects() if type(o).__name__ == kind_name]


def classes_named(name):
    import gc

    return [o for o in gc.get_objects() if isinstance(o, type) and o.__name__ == name]


def test_instantiate_free_cycles_leave_no_class_no_instance_and_no_sys_path_entry_behind():
    """pythonfmu executed the FMU's script again at every instantiation, kept every class it defined, put the
    resources folder on sys.path again; a freed slave waited for the cycle collector."""
    import gc

    fmu, unzipped = ensure_fmu("controller")
    md = read_model_description(str(fmu))
    resources = str(Path(unzipped) / "resources")

    def cycle():
        slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped), modelIdentifier="PitchController",
                          instanceName="cycle")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.terminate()
        slave.freeInstance()

    cycle()
    gc.collect()
    classes = len(classes_named("PitchController"))
    module = [m for n, m in sys.modules.items() if n.startswith("flapfoil_controller_") and n.endswith("_slave")]
    assert len(module) == 1
    references = sys.getrefcount(module[0].__dict__)
    # no automatic collection: what is collected is what the shim collects, every 4 frees (a host that
    # disabled the collector keeps it disabled: PyGC_Collect does nothing then)
    thresholds = gc.get_threshold()
    gc.set_threshold(10**9)
    try:
        waiting = []
        for _ in range(30):
            cycle()
            waiting.append(len(live("PitchController")))
        assert max(waiting) <= 4, waiting
    finally:
        gc.set_threshold(*thresholds)
    gc.collect()
    assert len(classes_named("PitchController")) == classes
    assert sum(1 for p in sys.path if os.path.normpath(p) == os.path.normpath(resources)) == 1
    # pythonfmu releases one reference to the script's namespace it does not own per instantiation
    assert sys.getrefcount(module[0].__dict__) >= references
