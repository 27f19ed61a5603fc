"""The library a flapfoil FMU's Linux binary forwards to: pythonfmu's export library built from its sources with a
leaner call path (fmus/pythonfmu_export/), or pythonfmu's prebuilt one (FLAPFOIL_PYTHONFMU_BRIDGE, and where no C++
compiler is found)."""

import math
import subprocess
import sys
import zipfile
from importlib.metadata import distribution
from pathlib import Path

import pytest
from fmpy import read_model_description

from flapfoil.fmus import build, pythonfmu_fix

pytestmark = pytest.mark.skipif(build.c_compiler() is None, reason="no C compiler: no host shim, no library beside it")
needs_cxx = pytest.mark.skipif(build.cxx_compiler() is None, reason="no C++ compiler: no lean bridge")


def prebuilt_library():
    root = Path(distribution("pythonfmu").locate_file("pythonfmu")) / "resources" / "binaries" / "linux64"
    return pythonfmu_fix.patch_library((root / "libpythonfmu-export.so").read_bytes())


def build_with(unit, out, monkeypatch, **env):
    with monkeypatch.context() as mp:
        for name, value in env.items():
            mp.setenv(name, value)
        return build.build_fmu(unit, out)


def backend(fmu, model):
    with zipfile.ZipFile(fmu) as z:
        return z.read(f"binaries/linux64/{model}.pythonfmu.so")


@pytest.fixture(scope="module")
def wings(tmp_path_factory):
    out = tmp_path_factory.mktemp("bridges")
    with pytest.MonkeyPatch.context() as mp:
        built = {}
        for bridge in ("lean", "prebuilt"):
            mp.setenv(build.BRIDGE_VARIABLE, bridge)
            built[bridge] = build.build_fmu("wing", out / bridge)
    return built


#: run in a child process: both FMUs in one process, as the comparison needs, but not in the test's (other tests
#: count the embedded modules their own FMUs leave in sys.modules)
DRIVE = r'''
import math, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from fmu_helpers import Unit


def drive(fmu, name):
    """A dynamic-stall run through stall in irregular waves, a state saved, restored and run again: every
    Real output at every step."""
    w = Unit(fmu, name)
    try:
        w.start(unsteady=1, lift_model=1, sea_state_kind=1, speed=5.45)
        outputs = [v.name for v in w.md.modelVariables if v.causality == "output" and v.type == "Real"]

        def run(t0, n):
            rows = []
            for k in range(n):
                t = t0 + k * 0.05
                w.set(heave_velocity=math.sin(0.7 * t), theta=0.4 * math.cos(0.7 * t))
                w.slave.doStep(t, 0.05)  # fmpy raises on a status above fmi2Warning
                rows.append(w.get(*outputs))
            return rows

        rows = run(0.0, 120)
        state = w.slave.getFMUstate()
        later = run(6.0, 40)
        w.slave.setFMUstate(state)
        again = run(6.0, 40)
        w.slave.freeFMUstate(state)
        assert again == later
        return np.array(rows + later)
    finally:
        w.close()


a, b = drive(sys.argv[2], "lean"), drive(sys.argv[3], "prebuilt")
assert a.shape == b.shape and np.isfinite(a).all() and np.ptp(a, axis=0).max() > 0, a
print("OUTPUTS", a.shape[1], "STEPS", a.shape[0], "SAME" if np.array_equal(a, b) else f"DIFFER {np.abs(a - b).max()!r}")
'''

CONTROLLER = r'''
import math, sys
sys.path.insert(0, sys.argv[1])
from fmu_helpers import Unit
c = Unit(sys.argv[2], "ctl")
c.start(law=0, feathering=0.5, wing_arm=15.0, theta_max=math.radians(10), theta_rate_max=math.radians(1000))
c.set(heave_velocity=1.0, pitch_velocity=0.02, speed=5.0)
c.slave.doStep(0.0, 0.05)
print("THETA", repr(c.get("theta")[0]))
c.close()
'''


def child(script, *args):
    done = subprocess.run([sys.executable, "-c", script, str(Path(__file__).parent), *map(str, args)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout.split()


@needs_cxx
def test_the_lean_bridge_gives_the_numbers_of_pythonfmus_prebuilt_library_bit_for_bit(wings):
    lean, prebuilt = backend(wings["lean"], "Wing"), backend(wings["prebuilt"], "Wing")
    assert prebuilt == prebuilt_library()
    assert lean != prebuilt and lean == build.compile_lean_bridge("Wing")
    assert pythonfmu_fix.is_patched(lean) and pythonfmu_fix._finalizer_offset(lean) is not None
    # different content hashes: both load in one process, each its own embedded package
    assert read_model_description(str(wings["lean"])).version != read_model_description(str(wings["prebuilt"])).version
    out = child(DRIVE, wings["lean"], wings["prebuilt"])
    assert out[:4] == ["OUTPUTS", out[1], "STEPS", "160"] and int(out[1]) >= 4 and out[4] == "SAME", out


@needs_cxx
def test_the_lean_bridge_is_the_default(tmp_path, monkeypatch):
    monkeypatch.delenv(build.BRIDGE_VARIABLE, raising=False)
    assert build.pythonfmu_bridge() == "lean"
    fmu = build.build_fmu("controller", tmp_path)
    assert backend(fmu, "PitchController") == build.compile_lean_bridge("PitchController")


def test_with_cxx_naming_a_missing_compiler_the_fmu_gets_the_prebuilt_library_and_a_warning(tmp_path, monkeypatch):
    monkeypatch.setenv(build.BRIDGE_VARIABLE, "lean")
    with pytest.warns(RuntimeWarning, match=r"no C\+\+ compiler \(\$CXX = '/nonexistent/c\+\+'.*prebuilt library"):
        fmu = build_with("controller", tmp_path / "missing", monkeypatch, CXX="/nonexistent/c++")
    assert backend(fmu, "PitchController") == prebuilt_library()
    # the FMU a build that asks for the prebuilt library makes: the same content hash, so one cache entry
    asked = build_with("controller", tmp_path / "asked", monkeypatch, FLAPFOIL_PYTHONFMU_BRIDGE="prebuilt")
    assert read_model_description(str(fmu)).version == read_model_description(str(asked)).version
    out = child(CONTROLLER, fmu)
    assert out[0] == "THETA" and float(out[1]) == pytest.approx(0.5 * math.atan((1.0 - 15.0 * 0.02) / 5.0))


def test_a_compiler_that_fails_gives_the_prebuilt_library_and_a_warning_naming_the_command(tmp_path, monkeypatch):
    monkeypatch.setenv(build.BRIDGE_VARIABLE, "lean")
    with pytest.warns(RuntimeWarning, match=r"pythonfmu's export library did not compile \(false -std=c\+\+17"):
        fmu = build_with("controller", tmp_path, monkeypatch, CXX="false")
    assert backend(fmu, "PitchController") == prebuilt_library()


def test_an_unknown_bridge_is_refused_naming_the_variable_the_value_and_what_is_expected(tmp_path, monkeypatch):
    monkeypatch.setenv(build.BRIDGE_VARIABLE, "fast")
    with pytest.raises(ValueError, match=r"FLAPFOIL_PYTHONFMU_BRIDGE='fast': expected one of lean, prebuilt"):
        build.build_fmu("controller", tmp_path)
