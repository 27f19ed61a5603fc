"""Cost of one FMI call through pythonfmu's export library, prebuilt and lean (fmus/pythonfmu_export/), on a
trivial slave: fmi2SetReal and fmi2GetReal with n values, fmi2DoStep.

    python benchmarks/fmi_call_cost.py [--calls 20000] [--repeats 7] [--values 1,3,10]

A pythonfmu slave whose do_step returns True and whose n inputs and n outputs are plain attributes (pythonfmu's
own set_real / get_real) is built once, and its FMU written twice, its Linux binary (flapfoil's shim) forwarding to
pythonfmu's prebuilt library in one and to the lean one in the other.  Both are loaded in this process and
called as flapfoil's master calls a unit (ctypes.PyDLL, the GIL held, the arrays made once), the two
interleaved batch by batch; the figure is the fastest batch's mean (the least disturbed by the machine's other
work).  Beside them, the floors: the slave's Python method called directly, its lists made once (the Python
work no bridge avoids), and fmi2GetRealStatus, a call that stays in C (ctypes and the shim).  What is left
("bridge" columns: the call less both floors) is the library's.

The machine is likely shared: a figure from one run alone means little; the ratios within a run do.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.util
import os
import sys
import tempfile
import time
import warnings
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

MODEL = "CallCost"
MAX_VALUES = 10
SLAVE = f'''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {MODEL}(Fmi2Slave):
    """Inputs u0..u{MAX_VALUES - 1} and outputs y0..y{MAX_VALUES - 1}, plain attributes; a step does nothing."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range({MAX_VALUES}):
            setattr(self, f"u{{i}}", 0.0)
            setattr(self, f"y{{i}}", float(i))
            self.register_variable(Real(f"u{{i}}", causality=Fmi2Causality.input))
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        return True
'''


def build(folder: Path) -> dict:
    """{bridge: unzipped FMU folder} of the trivial slave, one per bridge."""
    from pythonfmu.builder import FmuBuilder

    from flapfoil.fmus import build as fmu_build

    script = folder / "call_cost_slave.py"
    script.write_text(SLAVE)
    built = Path(FmuBuilder.build_FMU(script, dest=folder / "built", needsExecutionTool=False))
    out = {}
    with zipfile.ZipFile(built) as z:
        prebuilt = z.read(f"binaries/linux64/{MODEL}.so")
        for bridge in ("prebuilt", "lean"):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                binaries = fmu_build.linux_binaries(MODEL, prebuilt, bridge=bridge)
            for w in caught:
                print(f"warning ({bridge}): {w.message}")
            unzipped = folder / bridge
            z.extractall(unzipped)
            for name, data in binaries.items():
                (unzipped / name).write_bytes(data)
            out[bridge] = unzipped
    return out


class Unit:
    """One instance of the FMU in ``folder``, initialised, its functions opened as the master opens them."""

    def __init__(self, folder: Path, name: str):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(folder / "modelDescription.xml"))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier=MODEL, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.vr_of = {v.name: v.valueReference for v in md.modelVariables}
        pydll = ctypes.PyDLL(self.slave.dll._name)
        self.functions = {}
        for f in ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2GetRealStatus"):
            fn, loaded = getattr(pydll, f), getattr(self.slave.dll, f)
            fn.argtypes, fn.restype = loaded.argtypes, loaded.restype
            self.functions[f] = fn
        self.component = self.slave.component

    def calls(self, n):
        """{call name: a function of no arguments making that one FMI call}"""
        c = self.component
        inputs = (ctypes.c_uint * n)(*[self.vr_of[f"u{i}"] for i in range(n)])
        outputs = (ctypes.c_uint * n)(*[self.vr_of[f"y{i}"] for i in range(n)])
        values = (ctypes.c_double * n)(*[0.5 * i for i in range(n)])
        read = (ctypes.c_double * n)()
        status = ctypes.c_double()
        set_real, get_real = self.functions["fmi2SetReal"], self.functions["fmi2GetReal"]
        do_step, real_status = self.functions["fmi2DoStep"], self.functions["fmi2GetRealStatus"]
        out = {f"fmi2SetReal n={n}": lambda: set_real(c, inputs, n, values),
               f"fmi2GetReal n={n}": lambda: get_real(c, outputs, n, read)}
        if n == 1:
            out["fmi2DoStep"] = lambda: do_step(c, 0.0, 0.05, 1)
            out["fmi2GetRealStatus (C only)"] = lambda: real_status(c, 2, ctypes.byref(status))
        return out

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def python_floor(folder: Path, counts):
    """{call name: a function calling the slave's Python method as the bridge does (its lists made once)}"""
    resources = folder / "resources"
    spec = importlib.util.spec_from_file_location("call_cost_slave", resources / "call_cost_slave.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    slave = getattr(module, MODEL)(instance_name="floor", resources=str(resources))
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    out = {}
    for n in counts:
        inputs = [vr[f"u{i}"] for i in range(n)]
        outputs = [vr[f"y{i}"] for i in range(n)]
        values = [0.5 * i for i in range(n)]
        out[f"fmi2SetReal n={n}"] = lambda i=inputs, v=values: slave.set_real(i, v)
        out[f"fmi2GetReal n={n}"] = lambda o=outputs: slave.get_real(o)
    out["fmi2DoStep"] = lambda: slave.do_step(0.0, 0.05)
    return out


def per_call_us(fn, calls):
    t = time.perf_counter()
    for _ in range(calls):
        fn()
    return 1e6 * (time.perf_counter() - t) / calls


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=20000, help="calls per timed batch")
    p.add_argument("--repeats", type=int, default=7, help="batches per call and library, interleaved")
    p.add_argument("--values", default="1,3,10", help=f"value counts n (1..{MAX_VALUES})")
    args = p.parse_args()
    counts = [int(x) for x in args.values.split(",")]
    if not counts or min(counts) < 1 or max(counts) > MAX_VALUES:
        p.error(f"--values {args.values!r}: expected counts between 1 and {MAX_VALUES}, comma-separated")
    if 1 not in counts:
        counts.insert(0, 1)
    os.environ.setdefault("FLAPFOIL_CACHE", str(Path.home() / ".cache" / "flapfoil"))
    with tempfile.TemporaryDirectory(prefix="flapfoil_call_cost_") as tmp:
        folders = build(Path(tmp))
        units = {b: Unit(f, b) for b, f in folders.items()}
        calls = {b: {} for b in units}
        for b, unit in units.items():
            for n in counts:
                calls[b].update(unit.calls(n))
        calls["python method"] = python_floor(folders["prebuilt"], counts)
        names = list(calls["prebuilt"])
        times = {b: {name: [] for name in names} for b in calls}
        for fns in calls.values():  # warm every path once (first-call caches, the slave's own)
            for fn in fns.values():
                fn()
        for _ in range(args.repeats):
            for name in names:
                for b in calls:
                    if name in calls[b]:
                        times[b][name].append(per_call_us(calls[b][name], args.calls))
        for unit in units.values():
            unit.free()
    med = {b: {k: min(v) for k, v in t.items() if v} for b, t in times.items()}
    print(f"us per call, fastest of {args.repeats} interleaved batches of {args.calls} calls "
          f"(ctypes.PyDLL, GIL held; Python {sys.version.split()[0]})")
    print(f"{'call':28s} {'prebuilt':>9s} {'lean':>9s} {'lean/pre':>9s} {'py method':>10s} "
          f"{'bridge pre':>11s} {'bridge lean':>12s}")
    c_only = "fmi2GetRealStatus (C only)"
    floor_c = med["prebuilt"][c_only]
    for name in names:
        pre, lean = med["prebuilt"][name], med["lean"][name]
        py = med["python method"].get(name)
        row = f"{name:28s} {pre:9.2f} {lean:9.2f} {lean / pre:9.2f}"
        if py is not None:
            # what the library adds on top of the slave's Python and the C-only call (ctypes + shim)
            row += f" {py:10.2f} {pre - py - floor_c:11.2f} {lean - py - floor_c:12.2f}"
        print(row)
    step_names = ["fmi2SetReal n=1", "fmi2GetReal n=1", "fmi2DoStep"]
    pre = sum(med["prebuilt"][k] for k in step_names)
    lean = sum(med["lean"][k] for k in step_names)
    print(f"one unit's step (SetReal n=1, DoStep, GetReal n=1): prebuilt {pre:.2f} us, lean {lean:.2f} us "
          f"({100 * (1 - lean / pre):.0f} % less)")


if __name__ == "__main__":
    main()
