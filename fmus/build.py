"""Build the flapfoil FMUs (pythonfmu, FMI 2.0 co-simulation).

Each FMU embeds the ``models/`` modules it needs, numpy-only, as a package
whose name carries the content hash of those sources (``flapfoil_hull_3fa9c0d21e``):
pythonfmu puts every FMU's resources on one ``sys.path`` and all FMUs in a
process share ``sys.modules``, so two FMUs built from different code must
not share a module name, and nothing may be called plain ``models``.

After pythonfmu writes the archive, its linux64 library is fixed (it frees its interpreter
state twice at process exit: :mod:`pythonfmu_fix`) and, where a C compiler is found, put behind a
small library compiled from ``host_shim.c`` (``binaries/linux64/<Model>.so``; pythonfmu's library
beside it as ``<Model>.pythonfmu.so``) that loads the build's libpython for hosts that are not Python
(pythonfmu's library does not name it as needed); where none is, pythonfmu's library is the FMU's
binary as before, and such a host must preload libpython.  pythonfmu's library itself is, by default, built
from its 0.7.0 sources with a leaner call path where a C++ compiler is found (``pythonfmu_export/``, its
README; ``FLAPFOIL_PYTHONFMU_BRIDGE=prebuilt`` keeps pythonfmu's prebuilt one).  The model description is completed:
units (pythonfmu has none), parameters' min/max, ``<InitialUnknowns>`` (pythonfmu omits it, which
``fmpy.validate_fmu`` reports), output dependencies (the hull has no direct
feedthrough), the generation tool, and what the FMU needs to run (a vendor annotation: the
Python x.y and numpy it was built with, the libpython the Linux binary loads).  FMUs are built with
``needsExecutionTool="false"`` and FMU-state support.
"""

from __future__ import annotations

import hashlib
import io
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from flapfoil import __version__, files

FMUS_DIR = Path(__file__).resolve().parent
MODELS_DIR = FMUS_DIR.parent / "models"
PLACEHOLDER = "_flapfoil_embedded"
#: the Linux binary that loads Python for hosts that are not Python (see its header)
HOST_SHIM = "host_shim.c"
#: pythonfmu 0.7.0's export library's sources with a leaner per-call path (pythonfmu_export/README.md)
BRIDGE_DIR = "pythonfmu_export"
BRIDGE_SOURCES = ("src/pythonfmu/fmi2.cpp", "src/pythonfmu/PySlaveInstance.cpp")
BRIDGE_HEADERS = ("src/fmi/fmi2FunctionTypes.h", "src/fmi/fmi2Functions.h", "src/fmi/fmi2TypesPlatform.h",
                  "src/pythonfmu/IPyState.hpp", "src/pythonfmu/Logger.hpp", "src/pythonfmu/PyState.hpp",
                  "src/pythonfmu/SlaveInstance.hpp", "src/pythonfmu/fmu_except.hpp")
#: $FLAPFOIL_PYTHONFMU_BRIDGE: which library the Linux binary forwards to.  "lean": compiled from BRIDGE_DIR where a
#: C++ compiler is found (pythonfmu's prebuilt one otherwise, with a warning); "prebuilt": pythonfmu's own
BRIDGE_VARIABLE = "FLAPFOIL_PYTHONFMU_BRIDGE"
BRIDGES = ("lean", "prebuilt")
DEFAULT_BRIDGE = "lean"
#: The FMU's script (resources/slavemodule.txt names it): the slave class is imported from the embedded
#: package.  pythonfmu 0.7's fmi2Instantiate (findClass in PySlaveInstance.cpp) executes the script's
#: source again at every instantiation and keeps a reference to every class it defines (the list of its
#: MRO, never released): a script that defined the slave class itself left a new class, with the code of
#: all its methods, behind at every instantiation.  findClass also releases a reference to the script
#: module's namespace that it does not own (Py_DECREF of PyModule_GetDict's borrowed result), once per
#: instantiation; those leaked methods' globals used to make up for it, so the script holds one more each
#: time it runs.  And pythonfmu puts the resources folder at the front of sys.path every time, never taking
#: it off: the copies it added before are dropped.
SLAVE_SCRIPT = '''"""The {class_name} slave (in {package}.slave), for pythonfmu."""
import sys as _sys

globals().setdefault("_released_by_pythonfmu", []).append(globals())

# statements, not a comprehension: pythonfmu runs this with separate locals, which a comprehension cannot see
_i = len(_sys.path) - 1
while _i > 0:
    if _sys.path[_i] == _sys.path[0]:
        del _sys.path[_i]
    _i -= 1
del _sys, _i

from {package}.slave import {class_name}  # noqa: E402
'''


@dataclass(frozen=True)
class UnitSpec:
    name: str  # short name used in module names
    template: str  # slave script in fmus/
    class_name: str  # pythonfmu class = modelIdentifier
    models: tuple  # models/ modules embedded
    direct_feedthrough: bool


UNITS = {
    "hull": UnitSpec("hull", "hull_slave.py", "Hull", ("constants.py", "waves.py", "hull_time_domain.py"), False),
    "wing": UnitSpec("wing", "wing_slave.py", "Wing", ("constants.py", "waves.py", "lift_curves.py", "dynamic_stall.py",
                                                       "wing.py"), True),
    "controller": UnitSpec("controller", "controller_slave.py", "PitchController",
                           ("constants.py", "waves.py", "controllers.py"), True),
    "vertical_foil": UnitSpec("vertical_foil", "vertical_foil_slave.py", "VerticalFoil",
                              ("constants.py", "waves.py", "lift_curves.py", "dynamic_stall.py", "wing.py",
                               "oriented_foil.py"), True),
    "foil_controller": UnitSpec("foil_controller", "foil_controller_slave.py", "FoilController",
                                ("constants.py", "controllers.py"), True),
    "prescribed_motion": UnitSpec("prescribed_motion", "prescribed_motion_slave.py", "PrescribedMotion",
                                  ("constants.py", "lift_curves.py", "dynamic_stall.py", "wing.py", "tank.py"),
                                  False),
    "sensor": UnitSpec("sensor", "sensor_slave.py", "Sensor", ("sensors.py",), True),
    "actuator": UnitSpec("actuator", "actuator_slave.py", "Actuator", ("actuators.py",), True),
    "surge": UnitSpec("surge", "surge_slave.py", "Surge", ("constants.py", "waves.py", "calm_water_resistance.py",
                                                            "surge.py"), False),
    "propeller": UnitSpec("propeller", "propeller_slave.py", "Propeller", ("constants.py", "waves.py", "propeller.py"),
                          True),
    "machinery": UnitSpec("machinery", "machinery_slave.py", "Machinery", ("machinery.py",), False),
    "propulsion_controller": UnitSpec("propulsion_controller", "propulsion_controller_slave.py",
                                      "PropulsionController", ("machinery.py",), True),
}
#: data files the embedded models read, relative to models/
DATA_FILES = {"lift_curves.py": ("data/airfoils/naca0012_ladson1988_Re6e6_80grit.csv",
                                 "data/airfoils/naca0012_sheldahl_klimas_Re360k.csv",
                                 "data/airfoils/naca0012_neuralfoil_polars.csv"),
              "dynamic_stall.py": ("data/airfoils/naca0012_leishman_beddoes_params.csv",),
              "propeller.py": ("data/published/wageningen_b_series_kt_kq.csv",
                               "data/published/wageningen_b_series_reynolds_correction.csv")}


def source_hash(spec: UnitSpec, models_dir=MODELS_DIR, fmus_dir=FMUS_DIR) -> str:
    """Content hash of everything whose code runs inside the FMU."""
    h = hashlib.sha256()
    data = [Path(models_dir) / f for m in spec.models for f in DATA_FILES.get(m, ())]
    # pythonfmu_fix.py, host_shim.c: the fix of pythonfmu's library and the binary in front of it (an FMU
    # built without them is stale)
    # and this file: the layout of the FMU (its script, its binaries)
    # and the library the binary forwards to: which one, and the lean one's sources where it is compiled
    bridge = pythonfmu_bridge()
    lean = bridge == "lean" and cxx_compiler() is not None
    h.update(f"bridge={bridge if lean else 'prebuilt'}".encode())
    for path in [Path(fmus_dir) / spec.template, Path(fmus_dir) / "fmu_support.py",
                 Path(fmus_dir) / "pythonfmu_fix.py", Path(fmus_dir) / HOST_SHIM, Path(__file__)] + \
            [Path(models_dir) / m for m in spec.models] + data + \
            ([_bridge_dir(fmus_dir) / f for f in BRIDGE_SOURCES + BRIDGE_HEADERS] if lean else []):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:10]


def pythonfmu_bridge() -> str:
    """The bridge FMUs are built with: $FLAPFOIL_PYTHONFMU_BRIDGE (lean or prebuilt), lean if unset."""
    value = os.environ.get(BRIDGE_VARIABLE, "").strip() or DEFAULT_BRIDGE
    if value not in BRIDGES:
        raise ValueError(f"{BRIDGE_VARIABLE}={value!r}: expected one of {', '.join(BRIDGES)} (the library an FMU's "
                         f"Linux binary forwards to: pythonfmu's export library built from its sources with a "
                         f"leaner call path, or pythonfmu's prebuilt one)")
    return value


def _bridge_dir(fmus_dir=FMUS_DIR) -> Path:
    folder = Path(fmus_dir) / BRIDGE_DIR
    return folder if folder.is_dir() else FMUS_DIR / BRIDGE_DIR


def hull_database(hull, models_dir=MODELS_DIR):
    """(data set name, database path) of a built-in hull (its database in models_dir/data) or of a
    database file (.nc) the user built with ``flapfoil hydro build``."""
    from flapfoil.models.hydrodynamic_database import database_source

    name, path = database_source(hull)
    if Path(hull).suffix != ".nc":
        path = Path(models_dir) / "data" / path.name
    return name, path


def _hull_data_sets(hulls, models_dir):
    """Fit every stored speed of each hull's database (what the Hull FMU embeds)."""
    from flapfoil.models.hydrodynamic_database import load_database
    from flapfoil.models.radiation_fit import fit_all_speeds

    sets = {}
    for hull in hulls:
        name, path = hull_database(hull, models_dir)
        if name in sets:
            raise ValueError(f"hulls {list(hulls)}: two databases would both be embedded as {name!r}")
        sets[name] = fit_all_speeds(load_database(path))
    return sets


def lateral_database_path(name, models_dir=MODELS_DIR):
    """The lateral (sway-roll-yaw) database of a built-in hull, or None if it has none."""
    path = Path(models_dir) / "data" / f"{name}_lateral_hydrodynamics.nc"
    return path if path.is_file() else None


def _lateral_data_sets(names, speeds_of, models_dir):
    """{name: JSON-ready lateral data} for the hulls that have a lateral database (the Hull FMU's lateral modes)."""
    from flapfoil.models.lateral_hydrodynamics import load_lateral_database
    from flapfoil.models.lateral_seakeeping import lateral_hull_data_set

    out = {}
    for name in names:
        path = lateral_database_path(name, models_dir)
        if path is not None:
            out[name] = lateral_hull_data_set(load_lateral_database(path), speeds_of[name])
    return out


def build_fmu(unit: str, out_dir, *, hulls=("paper_ship",), models_dir=MODELS_DIR, fmus_dir=FMUS_DIR,
              hull_fits=None, spec=None) -> Path:
    """Build one unit's FMU into ``out_dir``; returns the .fmu path.  ``spec``: the build inputs of a unit
    that is not in :data:`UNITS` (its template and models may be absolute paths: another package's)."""
    from pythonfmu.builder import FmuBuilder

    from flapfoil.models.radiation_fit import save_fits

    spec = spec or UNITS[unit]
    digest = source_hash(spec, models_dir, fmus_dir)
    package = f"flapfoil_{spec.name}_{digest}"
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="flapfoil_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        pkg = src / package
        pkg.mkdir(parents=True)
        (pkg / "__init__.py").write_text(f'"""flapfoil {spec.name} unit, embedded sources {digest}."""\n')
        for m in spec.models:
            shutil.copy2(Path(models_dir) / m, pkg / m)
            for f in DATA_FILES.get(m, ()):
                (pkg / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(Path(models_dir) / f, pkg / f)
        shutil.copy2(Path(fmus_dir) / "fmu_support.py", pkg / "fmu_support.py")
        (pkg / "slave.py").write_text((Path(fmus_dir) / spec.template).read_text().replace(PLACEHOLDER, package))
        script = src / f"{package}_slave.py"
        script.write_text(SLAVE_SCRIPT.format(package=package, class_name=spec.class_name))
        project = [pkg]
        if unit == "hull":
            data = src / "hulls"
            data.mkdir()
            fits = hull_fits if hull_fits is not None else _hull_data_sets(hulls, models_dir)
            for name, f in fits.items():
                save_fits(f, data / f"{name}.json")
            project.append(data)
            # the lateral modes (sway, roll, yaw) of the hulls that have a lateral database, at the same speeds
            lateral = _lateral_data_sets(list(fits), {n: [x.speed for x in f] for n, f in fits.items()}, models_dir)
            if lateral:
                import json

                folder = src / "hulls_lateral"
                folder.mkdir()
                for name, payload in lateral.items():
                    (folder / f"{name}.json").write_text(json.dumps(payload))
                project.append(folder)
        built = FmuBuilder.build_FMU(script, dest=tmp / "out", project_files=project,
                                     needsExecutionTool=False, canGetAndSetFMUstate=True,
                                     canSerializeFMUstate=True)
        target = out_dir / f"{spec.class_name}.fmu"
        try:
            _complete_model_description(built, target, spec, digest, fmus_dir)
        finally:
            _forget_modules(package)
    return target


def _forget_modules(package):
    """Drop the embedded modules the build imported (from a temporary folder) out of sys.modules.

    Otherwise an FMU instantiated later in this process would find them already imported and run
    them from the deleted build folder instead of its own resources.
    """
    import sys

    for name in [m for m in sys.modules if m == package or m.startswith(package + ".") or m.startswith(package + "_")]:
        del sys.modules[name]


def c_compiler():
    """The command (a list) of the C compiler that builds the host shim: $CC, the compiler Python was built
    with (sysconfig CC), or cc; None where none is installed."""
    for command in (os.environ.get("CC"), sysconfig.get_config_var("CC"), "cc", "gcc"):
        argv = shlex.split(command or "")
        if argv and shutil.which(argv[0]):
            return argv
    return None


def cxx_compiler():
    """The command (a list) of the C++ compiler that builds the lean bridge: $CXX when set (only it: a $CXX that
    is not installed means none), else the compiler Python was built with (sysconfig CXX), c++ or g++; None where
    none is installed."""
    chosen = os.environ.get("CXX")
    for command in ((chosen,) if chosen and chosen.strip() else (sysconfig.get_config_var("CXX"), "c++", "g++")):
        argv = shlex.split(command or "")
        if argv and shutil.which(argv[0]):
            return argv
    return None


@dataclass(frozen=True)
class PythonRuntime:
    """The Python an FMU is built for: what a host must have to run it."""
    version: str  # x.y
    soname: str  # libpython's soname, what the shim looks for on the library path
    path: str  # libpython where the FMU was built ("" if it has none: a Python linked statically)
    numpy: str  # the numpy the FMU was built (and tested) with
    executable: str  # sys.executable of the build: the environment (venv) whose site-packages a host uses


def python_runtime() -> PythonRuntime:
    import numpy

    version = sysconfig.get_config_var("VERSION") or f"{sys.version_info[0]}.{sys.version_info[1]}"
    ldversion = sysconfig.get_config_var("LDVERSION") or version
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    if ".so" not in soname:  # a static build names its archive (libpython3.11.a): the shared one's usual soname
        soname = f"libpython{ldversion}.so.1.0"
    path = ""
    for folder in (sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LIBPL")):
        if folder and (Path(folder) / soname).is_file():
            path = str(Path(folder) / soname)
            break
    return PythonRuntime(version, soname, path, numpy.__version__, sys.executable or "")


def _c_string(text: str) -> str:
    """``text`` as a C string literal (a -D value: paths may hold quotes, backslashes, any byte)."""
    out = []
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        out.append(ch if 32 <= byte < 127 and ch not in '"\\?' else f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def compile_host_shim(model_identifier: str, backend: str, runtime: PythonRuntime, fmus_dir=FMUS_DIR):
    """The host shim compiled for one FMU (bytes), or None where no C compiler is found or it fails
    (then a warning, and the FMU keeps pythonfmu's library as its binary)."""
    compiler = c_compiler()
    if compiler is None:
        warnings.warn(f"{model_identifier}.fmu: no C compiler ($CC, sysconfig CC or cc) for the host shim; the FMU "
                      f"keeps pythonfmu's library as its Linux binary, which hosts that are not Python can load "
                      f"only with libpython preloaded", RuntimeWarning, stacklevel=2)
        return None
    with tempfile.TemporaryDirectory(prefix="flapfoil_shim_") as tmp:
        out = Path(tmp) / f"{model_identifier}.so"
        command = compiler + ["-shared", "-fPIC", "-O2", "-fvisibility=hidden",
                              f"-DFLAPFOIL_BACKEND={_c_string(backend)}",
                              f"-DFLAPFOIL_LIBPYTHON_PATH={_c_string(runtime.path)}",
                              f"-DFLAPFOIL_LIBPYTHON_SONAME={_c_string(runtime.soname)}",
                              f"-DFLAPFOIL_PYTHON_VERSION={_c_string(runtime.version)}",
                              f"-DFLAPFOIL_PYTHON_EXECUTABLE={_c_string(runtime.executable)}",
                              "-o", str(out), str(Path(fmus_dir) / HOST_SHIM), "-ldl", "-lpthread"]
        data, reason = _compiled(command, out, timeout=120)
        if data is None:
            warnings.warn(f"{model_identifier}.fmu: the host shim did not compile ({shlex.join(command)}: {reason}); "
                          f"the FMU keeps pythonfmu's library as its Linux binary, which hosts that are not Python "
                          f"can load only with libpython preloaded", RuntimeWarning, stacklevel=2)
        return data


def _compiled(command, out, timeout):
    """(the bytes the compiler ``command`` wrote to ``out``, None) or (None, why it did not)."""
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as err:
        return None, str(err)
    if done.returncode != 0 or not out.is_file():
        return None, done.stderr.strip()[-2000:]
    return out.read_bytes(), ""


#: {(compiler, sources' hash, Python headers): library bytes}: the lean bridge is the same for every FMU
_compiled_bridges: dict = {}


def compile_lean_bridge(model_identifier: str, fmus_dir=FMUS_DIR):
    """pythonfmu's export library compiled from ``pythonfmu_export/`` (bytes; the same for every FMU), or None where
    no C++ compiler is found or it fails (then a warning: the FMU gets pythonfmu's prebuilt library).

    A compilation takes tens of seconds, so its result is kept, under the hash of what went into it, in this
    process and in $FLAPFOIL_CACHE/bridges/ (the FMU cache's folder)."""
    why = ("the FMU forwards to pythonfmu's prebuilt library instead (the same behaviour, a slower call path; "
           f"{BRIDGE_VARIABLE}=prebuilt asks for it without this warning)")
    compiler = cxx_compiler()
    if compiler is None:
        chosen = f" = {os.environ['CXX']!r}" if os.environ.get("CXX", "").strip() else ""
        warnings.warn(f"{model_identifier}.fmu: no C++ compiler ($CXX{chosen}, sysconfig CXX, c++ or g++) for "
                      f"pythonfmu's export library; {why}", RuntimeWarning, stacklevel=3)
        return None
    folder = _bridge_dir(fmus_dir)
    include = sysconfig.get_paths()["include"]
    flags = ["-std=c++17", "-O2", "-shared", "-fPIC", "-DNDEBUG"]
    command = compiler + flags + ["-I", str(folder / "src"), "-I", str(folder / "src" / "pythonfmu"), "-I", include]
    # the sources' content, not their folder: a copy of them (a test's) is the same library
    h = hashlib.sha256(repr((compiler, flags, include, sys.version, shutil.which(compiler[0]))).encode())
    for name in BRIDGE_SOURCES + BRIDGE_HEADERS:
        h.update(name.encode())
        h.update((folder / name).read_bytes())
    key = h.hexdigest()[:16]
    if key in _compiled_bridges:
        return _compiled_bridges[key]
    cached = Path(os.environ.get("FLAPFOIL_CACHE", Path.home() / ".cache" / "flapfoil")) / "bridges" / \
        f"libpythonfmu-export-lean-{key}.so"
    if cached.is_file():
        _compiled_bridges[key] = cached.read_bytes()
        return _compiled_bridges[key]
    with tempfile.TemporaryDirectory(prefix="flapfoil_bridge_") as tmp:
        out = Path(tmp) / "libpythonfmu-export.so"
        full = command + ["-o", str(out)] + [str(folder / f) for f in BRIDGE_SOURCES] + ["-lpthread"]
        data, reason = _compiled(full, out, timeout=600)
        if data is None:
            warnings.warn(f"{model_identifier}.fmu: pythonfmu's export library did not compile "
                          f"({shlex.join(full)}: {reason}); {why}", RuntimeWarning, stacklevel=3)
            return None
    try:  # a cache that cannot be written costs the next build a compilation, nothing else
        cached.parent.mkdir(parents=True, exist_ok=True)
        files.atomic_write(cached, lambda p: p.write_bytes(data))
    except (OSError, files.WriteFailed):
        pass
    _compiled_bridges[key] = data
    return data


def linux_binaries(model_identifier: str, library: bytes, runtime: PythonRuntime = None, fmus_dir=FMUS_DIR,
                   bridge: str = None) -> dict:
    """{archive name: bytes} of an FMU's Linux binaries from pythonfmu's library: the shim as
    ``<model>.so`` and the library it forwards to beside it, or (no C compiler) that library alone.  That
    library is the lean bridge (``bridge`` "lean", :func:`pythonfmu_bridge` by default) where a C++ compiler
    builds it, else pythonfmu's own with its double release at exit fixed."""
    from . import pythonfmu_fix

    bridge = bridge or pythonfmu_bridge()
    if bridge not in BRIDGES:
        raise ValueError(f"bridge={bridge!r}: expected one of {', '.join(BRIDGES)}")
    lean = compile_lean_bridge(model_identifier, fmus_dir) if bridge == "lean" else None
    # its double release at exit (see pythonfmu_fix); the lean bridge's finaliser does nothing already
    fixed = pythonfmu_fix.patch_library(lean if lean is not None else library)
    folder = "binaries/linux64/"
    backend = f"{model_identifier}.pythonfmu.so"
    shim = compile_host_shim(model_identifier, backend, runtime or python_runtime(), fmus_dir)
    if shim is None:
        return {f"{folder}{model_identifier}.so": fixed}
    return {f"{folder}{model_identifier}.so": shim, f"{folder}{backend}": fixed}


def _missing_libraries(names, model_identifier) -> dict:
    """{platform: installed pythonfmu library} for the binaries pythonfmu left out of the archive.

    pythonfmu's builder copies the libraries from beside its own module: when this process ran a pythonfmu
    FMU before it first imported pythonfmu, ``pythonfmu`` is the copy embedded in that FMU's resources,
    which has none, and the archive comes out without binaries.  The installed distribution has them."""
    from importlib.metadata import PackageNotFoundError, distribution

    wanted = {"linux64": ".so", "win64": ".dll"}
    absent = {p: ext for p, ext in wanted.items() if f"binaries/{p}/{model_identifier}{ext}" not in names}
    if not absent:
        return {}
    try:
        root = Path(distribution("pythonfmu").locate_file("pythonfmu")) / "resources" / "binaries"
    except PackageNotFoundError:
        root = None
    found = {"linux64": "libpythonfmu-export.so", "win64": "pythonfmu-export.dll"}
    out = {p: root / p / found[p] for p in absent if root is not None and (root / p / found[p]).is_file()}
    if "linux64" in absent and "linux64" not in out:
        raise RuntimeError(f"{model_identifier}.fmu: pythonfmu wrote no Linux binary and its installed "
                           f"distribution has none either (looked in {root})")
    return out


def _requirements(md, runtime: PythonRuntime, shimmed: bool):
    """What a host needs, as a vendor annotation (FMI 2.0: after DefaultExperiment, before ModelVariables)."""
    annotations = ET.Element("VendorAnnotations")
    tool = ET.SubElement(annotations, "Tool", name="flapfoil")
    ET.SubElement(tool, "Requires", {
        "python": runtime.version, "numpy": f">={runtime.numpy}",
        "linux64": (f"loads {runtime.soname} itself (built with {runtime.path or 'a static libpython'})" if shimmed
                    else f"a host that is not Python must preload {runtime.soname}")})
    md.insert(list(md).index(md.find("ModelVariables")), annotations)


def _complete_model_description(src_fmu: Path, dst_fmu: Path, spec: UnitSpec, digest: str, fmus_dir=FMUS_DIR):
    import importlib

    from . import pythonfmu_fix

    support = importlib.import_module("flapfoil.fmus.fmu_support")
    with zipfile.ZipFile(src_fmu) as zin:
        md = ET.fromstring(zin.read("modelDescription.xml"))
        units_of, starts, ranges = _declared(zin, spec)
        md.set("generationTool", f"flapfoil {__version__} (pythonfmu)")
        md.set("version", digest)  # the content hash of the embedded sources
        # UnitDefinitions follow CoSimulation (FMI 2.0 schema order)
        used = sorted({u for u in units_of.values()})
        unit_defs = ET.Element("UnitDefinitions")
        for u in used:
            el = ET.SubElement(unit_defs, "Unit", name=u)
            exps = support.UNITS[u]
            if exps:
                ET.SubElement(el, "BaseUnit", {k: repr(v) if isinstance(v, float) else str(v)
                                               for k, v in exps.items()})
        md.insert(list(md).index(md.find("CoSimulation")) + 1, unit_defs)
        variables = md.find("ModelVariables")
        outputs = []
        for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
            real = sv.find("Real")
            if real is not None and sv.get("name") in units_of:
                real.set("unit", units_of[sv.get("name")])
            if real is not None and real.get("start") is not None:
                # pythonfmu writes 16 digits (not always the same double): write what the slave holds
                real.set("start", repr(float(starts[sv.get("name")])))
            lowest, highest, above = ranges.get(sv.get("name"), (None, None, None))
            if real is not None and (lowest if lowest is not None else above) is not None:
                # FMI's min is inclusive: a strict bound (> 0) is written as min = 0 and refused by the unit
                real.set("min", repr(float(lowest if lowest is not None else above)))
            if real is not None and highest is not None:
                real.set("max", repr(float(highest)))
            if sv.get("causality") == "output":
                outputs.append(index)
        structure = md.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        if outputs:
            out_el = ET.SubElement(structure, "Outputs")
            init_el = ET.SubElement(structure, "InitialUnknowns")
            for i in outputs:
                attrs = {"index": str(i)}
                if not spec.direct_feedthrough:
                    attrs["dependencies"] = ""
                ET.SubElement(out_el, "Unknown", attrs)
                ET.SubElement(init_el, "Unknown", {"index": str(i)})
        runtime = python_runtime()
        binaries = {}
        for item in zin.infolist():
            if pythonfmu_fix.is_linux_library(item.filename):
                binaries[item.filename] = linux_binaries(spec.class_name, zin.read(item.filename), runtime, fmus_dir)
        missing = _missing_libraries(zin.namelist(), spec.class_name)
        if "linux64" in missing:
            binaries[None] = linux_binaries(spec.class_name, missing.pop("linux64").read_bytes(), runtime, fmus_dir)
        for platform, library in missing.items():
            binaries.setdefault(None, {})[f"binaries/{platform}/{spec.class_name}{library.suffix}"] = \
                library.read_bytes()
        _requirements(md, runtime, any(name.endswith(".pythonfmu.so") for b in binaries.values() for name in b))
        buf = io.BytesIO()
        ET.ElementTree(md).write(buf, encoding="UTF-8", xml_declaration=True)

        def write(tmp):
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
                for name, data in binaries.get(None, {}).items():
                    zout.writestr(name, data)
                for item in zin.infolist():
                    if item.filename in binaries:
                        for name, data in binaries[item.filename].items():
                            zout.writestr(name, data)
                        continue
                    data = buf.getvalue() if item.filename == "modelDescription.xml" else zin.read(item.filename)
                    zout.writestr(item.filename, data)

        files.atomic_write(dst_fmu, write)


def _declared(zin: zipfile.ZipFile, spec: UnitSpec):
    """Instantiate the slave once (as pythonfmu did) to read the units it declares and its start values."""
    with tempfile.TemporaryDirectory(prefix="flapfoil_units_") as tmp:
        zin.extractall(tmp)
        resources = Path(tmp) / "resources"
        module = (resources / "slavemodule.txt").read_text().strip()
        import importlib.util
        import sys

        sys.path.insert(0, str(resources))
        try:
            mod_spec = importlib.util.spec_from_file_location(module, resources / f"{module}.py")
            mod = importlib.util.module_from_spec(mod_spec)
            mod_spec.loader.exec_module(mod)
            instance = getattr(mod, spec.class_name)(instance_name="units", resources=str(resources))
            return (dict(instance.units), {v.name: getattr(instance, v.name) for v in instance.vars.values()},
                    dict(getattr(instance, "ranges", {})))
        finally:
            sys.path.remove(str(resources))
