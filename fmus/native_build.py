"""Native FMUs: the Hull, PitchController and Wing in C99 (fmus/native/), for hosts without Python.

The physics stays defined once.  At export, the pythonfmu FMU's own slave (the same embedded models/ code,
from the FMU being replaced) is instantiated in this process with the unit's exported parameter values and
initialised; every matrix and table its models step is then read off the model objects and written into the
native FMU's ``resources/native.txt``: the hull's exact discretisation for the exported step and its wave
excitation coefficients, the wing's planform constants and section table, the wave probes' coefficients.
The C code only steps them.  The model description is the pythonfmu FMU's (the same names, value
references, causalities, variabilities, units, start values and ranges) with a new GUID and generation tool.

A native FMU is the exported configuration: a parameter its tables depend on is *fixed* (listed in the
resources with its exported value) and another value is refused at fmi2ExitInitializationMode, naming the
parameter, the value and the exported one; the PitchController's law, gains, limits and speed stay
parameters the C reads.  The hull is discretised for the exported step; another step is refused.


Binaries: linux64 with the C compiler of :func:`build.c_compiler` (gcc), win64 with the mingw-w64 cross
compiler (``x86_64-w64-mingw32-gcc``; Debian: ``apt-get install gcc-mingw-w64-x86-64``); -std=c99, libc and
libm only, no fused multiply-adds (the same rounding as numpy's scalar path).
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import shutil
import subprocess
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from flapfoil import __version__
from flapfoil.files import atomic_write

from . import build

NATIVE_DIR = Path(__file__).resolve().parent / "native"
COMMON_SOURCES = ("flapfoil_fmu.c", "flapfoil_fmu.h")
FMI_HEADERS = Path(__file__).resolve().parent / "pythonfmu_export" / "src" / "fmi"
#: model identifier -> the unit's C source
SOURCES = {"Hull": "hull.c", "PitchController": "pitch_controller.c", "Wing": "wing.c"}
PLATFORMS = ("linux64", "win64")
WIN64_COMPILER = "x86_64-w64-mingw32-gcc"
#: the first line of resources/native.txt (flapfoil_fmu.c checks it)
FORMAT_LINE = "flapfoil-native-fmu 1"
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off")

SEA = ("sea_state_kind", "significant_wave_height", "peak_period", "gamma", "n_components", "seed", "ramp_duration",
       "omega_min_factor", "omega_max_factor", "regular_wave_height", "regular_wave_frequency", "heading_deg",
       "spreading_s")
#: the Hull's parameters its tables do not depend on: read by the C (the initial displacements), the fit file
#: (the fit is in the resources); and those of the lateral modes when it has none
HULL_FREE = ("initial_heave", "initial_pitch", "initial_roll", "hull_fit_file")
HULL_LATERAL = ("roll_damping_model", "roll_damping_b44", "sway_restoring_period", "yaw_restoring_period",
                "restoring_damping_ratio")


class NativeExportError(ValueError):
    """A unit or a host this export cannot make a native FMU of (one line: what, and what to do)."""


def compilers(platforms=PLATFORMS):
    """{platform: compiler command (a list)}; NativeExportError naming the first one missing."""
    out = {}
    for platform in platforms:
        if platform == "linux64":
            command = build.c_compiler()
            if command is None:
                raise NativeExportError("--native: no C compiler for the linux64 binaries ($CC, cc or gcc); "
                                        "install gcc")
        elif platform == "win64":
            command = [WIN64_COMPILER] if shutil.which(WIN64_COMPILER) else None
            if command is None:
                raise NativeExportError(f"--native: no win64 cross compiler ({WIN64_COMPILER}); on Debian: apt-get "
                                        "install gcc-mingw-w64-x86-64")
        else:
            raise NativeExportError(f"platform {platform!r}: expected one of {', '.join(PLATFORMS)}")
        out[platform] = command
    return out


def compile_binary(model_identifier, platform, command, out_dir) -> Path:
    """The unit's FMI library for ``platform`` compiled into ``out_dir`` (.so or .dll)."""
    suffix = ".so" if platform == "linux64" else ".dll"
    out = Path(out_dir) / f"{model_identifier}{suffix}"
    sources = [str(NATIVE_DIR / "flapfoil_fmu.c"), str(NATIVE_DIR / SOURCES[model_identifier])]
    flags = list(CFLAGS) + ["-shared", "-I", str(FMI_HEADERS), "-I", str(NATIVE_DIR)]
    if platform == "linux64":
        flags += ["-fPIC", "-fvisibility=hidden"]
    else:
        flags += ["-static-libgcc"]
    full = command + flags + ["-o", str(out)] + sources + ["-lm"]
    done = subprocess.run(full, capture_output=True, text=True, timeout=300)
    if done.returncode != 0 or not out.is_file():
        raise NativeExportError(f"{model_identifier}.fmu ({platform}): the C sources did not compile: "
                                f"{done.stderr.strip().splitlines()[-1] if done.stderr.strip() else done.returncode}")
    return out


# --- the Python slave, the one the pythonfmu FMU runs ------------------------------------------------------------

def python_slave(fmu, parameters, folder):
    """The pythonfmu FMU's slave, instantiated from its own resources (extracted into ``folder``), with
    ``parameters`` set and initialised.  Returns (slave, embedded package name) or raises NativeExportError
    with the slave's own message for a value it refuses."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    resources = Path(folder) / "resources"
    module = (resources / "slavemodule.txt").read_text().strip()
    md = ET.parse(Path(folder) / "modelDescription.xml").getroot()
    class_name = md.find("CoSimulation").get("modelIdentifier")
    package = module[:-len("_slave")] if module.endswith("_slave") else module
    # its own resources' modules: not those of an earlier instance in this process (the same content hash, the
    # same names), whose extraction may be gone with its data files
    build._forget_modules(package)
    sys.path.insert(0, str(resources))
    try:
        spec = importlib.util.spec_from_file_location(module, resources / f"{module}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        slave = getattr(mod, class_name)(instance_name="native export", resources=str(resources))
        slave._report = lambda message, status: None  # its error comes back as the NativeExportError below
        for name, value in parameters.items():
            if not hasattr(slave, name):
                raise NativeExportError(f"{class_name}: no parameter {name!r}")
            setattr(slave, name, value)
        slave.exit_initialization_mode()
    finally:
        sys.path.remove(str(resources))
    if slave.error:
        build._forget_modules(package)
        raise NativeExportError(f"{class_name}.fmu (native): {slave.error}")
    return slave, package


# --- the tables ------------------------------------------------------------------------------------------------

def _matrix(value):
    import numpy as np

    a = np.atleast_2d(np.asarray(value, dtype=float))
    return a


def _column(value):
    import numpy as np

    return np.asarray(value, dtype=float).reshape(-1, 1)


def _complex_columns(columns):
    """(re, im) tables (n, m) of complex columns (n,) each."""
    import numpy as np

    c = np.column_stack([np.asarray(x, dtype=complex) for x in columns])
    return c.real, c.imag


def hull_tables(slave, step):
    """The Hull's tables, per plane (heave-pitch; with lateral_modes = 1 also sway-roll-yaw): the step matrix
    and the wave part's maps for ``step``, the quadratic damping; the excitation sums' coefficients (each
    plane's forces and the elevation at the origin, side by side)."""
    import numpy as np

    hull = slave._hull
    hull._discretise(float(step))
    planes = (hull.vertical, hull.lateral) if getattr(slave, "_lateral", False) else (hull,)
    out = {"planes": _matrix(len(planes)), "step": _matrix(float(step)),
           "ramp_duration": _matrix(planes[0].waves.ramp_duration),
           "rotation_centre_x": _matrix(float(slave.rotation_centre_x))}
    for prefix, plane in zip(("vertical.", "lateral."), planes):
        quadratic = plane._quadratic if plane._quadratic is not None else np.zeros(plane._d)
        out.update({f"{prefix}{name}": table for name, table in (
            ("states", _matrix(plane.model.n_states)), ("step_matrix", _matrix(plane._step_matrix)),
            ("g0_minus_g1", _matrix(plane._g0_minus_g1)), ("g1", _matrix(plane._g1)),
            ("acc_rows", _matrix(plane._acc_rows)), ("acc_input", _matrix(plane._acc_input)),
            ("quadratic_damping", _column(quadratic)))})
    sums = hull._sums
    out["omega_e"] = _column(sums.omega_e)
    out["wave_re"], out["wave_im"] = _complex_columns(list(np.asarray(sums.coefficients).T))
    return out


def _probe_tables(probe, columns):
    re, im = _complex_columns(columns)
    return {"omega_e": _column(probe.omega_e), "wave_re": re, "wave_im": im,
            "ramp_duration": _matrix(probe.components.ramp_duration)}


def controller_tables(slave, step):
    del step
    return {} if slave._probe is None else _probe_tables(slave._probe, [slave._probe._w])


def wing_tables(slave, step):
    del step
    w = slave._wing
    curve = w.lift_curve
    # the nominal speed: the C computes what follows the current one (ship_speed) as set_speed does
    scalars = {"speed": w.nominal_speed, "arm": w.arm, "z_r": w.z_r, "z_mean": w.z_mean, "rho": w.rho,
               "area": w._area, "mean_chord": w._mean_chord, "semichord": w._semichord, "theodorsen_a": w._a,
               "added_mass": w._added_mass,
               "wagner_direct": w._wagner_direct, "pivot_fraction": w.geometry.pivot_fraction,
               "relative_inflow": float(w._relative_inflow), "lift_normal_to_chord": float(w._lift_normal_to_chord),
               "inflow_pressure": float(w._inflow_pressure), "unsteady": float(w.unsteady),
               "include_thrust_moment": float(w.include_thrust_moment),
               "lift_model": float(("linear", "naca0012_static", "naca0012_dynamic_stall").index(curve.model)),
               "parametric_drag": float(curve._parametric), "chi": curve.chi, "span_factor": curve.span_factor,
               "profile_drag": curve.profile_drag, "induced_drag_factor": curve.induced_drag_factor,
               "aspect_ratio": curve.aspect_ratio, "stall_angle": curve.stall_angle}
    out = {k: _matrix(float(v)) for k, v in scalars.items()}
    out["wagner_b"] = _column(w._wagner_b)
    out["wagner_gain"] = _column(w._wagner_gain)
    ds = w.dynamic_stall
    if ds is not None:  # models/dynamic_stall.py's constants and the tables it inverted from the section data
        for name in ("T_P", "T_f", "T_v", "T_vl", "K0", "K1", "K2", "normal_slope", "critical_normal_force",
                     "stall_angle", "vortex_pitch_up_only"):
            out[f"lb_{name}"] = _matrix(float(getattr(ds, name)))
        for name in ("alpha", "cn", "cc", "f"):
            out[f"lb_{name}"] = _column(getattr(ds, f"_{name}"))
        if ds.state != [0.0, 1.0, 0.0, 0.0, 0.0]:
            raise NativeExportError("Wing.fmu (native): the dynamic-stall states do not start from rest")
    if curve.model != "linear":
        out["section_alpha"] = _column(curve._alpha_list)
        out["section_cl"] = _column(curve._cl_list)
        out["section_cd"] = _column(curve._cd_list)
    out.update(_probe_tables(slave._probe, [slave._probe._w, slave._probe._eta]))
    return out


TABLES = {"Hull": hull_tables, "PitchController": controller_tables, "Wing": wing_tables}


def fixed_parameters(model_identifier, slave, names):
    """The parameters whose exported values the tables were computed for (the rest the C reads)."""
    if model_identifier == "Hull":
        free = HULL_FREE + (() if slave._lateral else HULL_LATERAL)
        return [n for n in names if n not in free]
    if model_identifier == "PitchController":
        # the inflow sensor's sea and position; the wing's depth sets the range of heave it watches
        probe = ("measures", "wing_x_position", "speed") + SEA if slave._probe is not None else ("measures",)
        return [n for n in names if n in probe or n == "wing_depth"]
    return list(names)


# --- the resources file ---------------------------------------------------------------------------------------

def _escape(text):
    """A string value as one word: %XX for '%', spaces, control and non-ASCII bytes."""
    out = []
    for byte in str(text).encode("utf-8"):
        out.append(chr(byte) if 33 <= byte < 127 and byte != 0x25 else f"%{byte:02X}")
    return "".join(out)


def _number(value):
    return float(value).hex()


def _value_word(kind, value):
    """A value as one word; a string after '=' (so that the empty string is a word too)."""
    if kind == "Real":
        return _number(value)
    if kind == "Integer":
        return str(int(value))
    return "=" + _escape(value)


def resources_text(md, slave, fixed, tables) -> str:
    """resources/native.txt (the format: docs/interoperability.md, flapfoil_fmu.c read_resources)."""
    lines = [FORMAT_LINE]
    kinds = {}
    for sv in md.find("ModelVariables").findall("ScalarVariable"):
        kind = next(iter(sv)).tag
        typed = sv.find(kind)
        kinds[sv.get("name")] = kind
        value = getattr(slave, sv.get("name"))
        start = typed.get("start")
        if start is None:
            start = value if kind != "String" else ""
        word = _value_word(kind, float(start) if kind == "Real" else start)
        lines.append(f"variable {sv.get('name')} {sv.get('valueReference')} {kind[0]} {sv.get('causality')[0]} "
                     f"{word} {_escape(typed.get('unit', '1'))}")
    for name, (lowest, highest, above) in slave.ranges.items():
        words = ["-" if b is None else _number(b) for b in (lowest, highest, above)]
        lines.append(f"range {name} {' '.join(words)}")
    for name in fixed:
        lines.append(f"fixed {name} {_value_word(kinds[name], getattr(slave, name))}")
    for name, (limit, reason) in slave._input_limits.items():
        if name not in kinds:  # a range the slave watches for an input it does not have
            continue
        lines.append(f"limit {name} {_number(limit)} {_escape(reason)}")
    for name, table in tables.items():
        rows, cols = table.shape
        lines.append(f"table {name} {rows} {cols} " + " ".join(_number(v) for v in table.ravel()))
    return "\n".join(lines) + "\n"


# --- the FMU ----------------------------------------------------------------------------------------------------

def sources_digest():
    h = hashlib.sha256()
    for name in COMMON_SOURCES + tuple(SOURCES.values()):
        h.update(name.encode())
        h.update((NATIVE_DIR / name).read_bytes())
    return h.hexdigest()[:10]


def native_model_description(md, resources, platforms):
    """The pythonfmu FMU's model description for the native FMU: a GUID of its own (the native FMU's content),
    the generation tool, and what it needs on the host in place of Python."""
    digest = hashlib.sha256(resources.encode() + sources_digest().encode()).hexdigest()
    md.set("guid", "{" + str(uuid.UUID(digest[:32])) + "}")
    md.set("generationTool", f"flapfoil {__version__} (native C99)")
    md.set("version", digest[:10])
    annotations = md.find("VendorAnnotations")
    if annotations is not None:
        md.remove(annotations)
    annotations = ET.Element("VendorAnnotations")
    tool = ET.SubElement(annotations, "Tool", name="flapfoil")
    ET.SubElement(tool, "Requires", {p: "the C library only" for p in platforms})
    children = list(md)
    md.insert(children.index(md.find("ModelVariables")), annotations)
    return md


def build_native_fmu(fmu, parameters, step, out_dir, platforms=PLATFORMS) -> Path:
    """The native FMU of the pythonfmu FMU ``fmu`` for the unit's exported ``parameters`` {name: value} and
    the co-simulation ``step`` [s], written to ``out_dir`` under the same file name."""
    commands = compilers(platforms)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="flapfoil-native-") as tmp:
        slave, package = python_slave(fmu, parameters, Path(tmp) / "fmu")
        try:
            md = ET.parse(Path(tmp) / "fmu" / "modelDescription.xml").getroot()
            model = md.find("CoSimulation").get("modelIdentifier")
            if model not in TABLES:
                raise NativeExportError(f"{model}.fmu: no native version (native units: {', '.join(TABLES)})")
            names = [sv.get("name") for sv in md.find("ModelVariables").findall("ScalarVariable")
                     if sv.get("causality") == "parameter"]
            tables = TABLES[model](slave, step)
            text = resources_text(md, slave, fixed_parameters(model, slave, names), tables)
        finally:
            build._forget_modules(package)
        native_model_description(md, text, platforms)
        binaries = Path(tmp) / "binaries"
        built = {}
        for platform, command in commands.items():
            (binaries / platform).mkdir(parents=True)
            built[platform] = compile_binary(model, platform, command, binaries / platform)
        target = out_dir / f"{model}.fmu"
        buf = ET.tostring(md, encoding="UTF-8", xml_declaration=True)

        def pack(partial):
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", buf)
                z.writestr("resources/native.txt", text)
                for platform, path in built.items():
                    z.write(path, f"binaries/{platform}/{path.name}")
                for name in COMMON_SOURCES + (SOURCES[model],):  # the sources, for a host on another platform
                    z.write(NATIVE_DIR / name, f"sources/{name}")

        atomic_write(target, pack)
    return target



def native_units(units, step, folder, platforms=PLATFORMS):
    """An export's units ({instance: (model, fmu, parameters, OSP groups)}, orchestrator/export.py) with the
    native FMU in place of each pythonfmu one that has a native version, built into ``folder``; the others
    (other kinds, foreign FMUs) are left as they are.  The Hull's ``hull_fit_file`` is dropped: its fit is in
    the native FMU's tables.  Two instances of one model need one set of parameter values (one FMU file)."""
    out, built = {}, {}
    for instance, (model, fmu, params, groups) in units.items():
        if model not in SOURCES:
            out[instance] = (model, fmu, params, groups)
            continue
        if model in built and built[model][1] != params:
            raise NativeExportError(f"--native: units {built[model][0]!r} and {instance!r} are both {model} with "
                                    "different parameter values; a native FMU holds one unit's tables (export "
                                    "without --native)")
        if model not in built:
            target = Path(folder) / "native" / model
            built[model] = (instance, params, build_native_fmu(fmu, params, step, target, platforms))
        kept = {k: v for k, v in params.items() if not (model == "Hull" and k == "hull_fit_file")}
        out[instance] = (model, built[model][2], kept, groups)
    return out

