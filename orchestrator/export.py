"""Export a scenario's system for other simulators: OSP (libcosim) and SSP 1.0.

The exported system is the same one the master runs: the same FMUs (from the
cache), the same parameter values (from :class:`master.CoSimulation`) and the
same connections.  libcosim's fixed-step algorithm steps all units in
parallel, so an export runs like the master's ``jacobi`` coupling.
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from fmpy import read_model_description

from flapfoil.files import atomic_write

from . import kinds
from .master import CoSimulation
from .native import native_export_units
from .scenario import Scenario, ScenarioError, check_against_hull

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
OSP_MD_NS = "https://open-simulation-platform.com/OspModelDescription/1.0.0"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
#: the system-level parameter set inside an exported .ssp
PARAMETERS_SSV = "resources/parameters.ssv"

#: FMI unit name -> OSP BaseUnit exponents (FMI style)
OSP_UNITS = {"N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2}, "m": {"m": 1},
             "rad": {"rad": 1}, "m/s": {"m": 1, "s": -1}, "rad/s": {"rad": 1, "s": -1}}

#: where an exported FMU carries the files its parameters name (the hull's fit at a speed the database lacks)
CARRIED_FILES = "exported"


def carry_files(units, folder):
    """The units with every file a parameter names (``hull_fit_file``, a path into this machine's cache)
    put inside a copy of the unit's FMU, under resources/, and the parameter made relative to it: the export
    runs on a machine without the cache.  The copies are written to ``folder``."""
    out = {}
    for instance, (model, fmu, params, groups) in units.items():
        fit = params.get("hull_fit_file")
        if fit:
            member = f"{CARRIED_FILES}/{Path(fit).name}"
            copy = Path(folder) / f"{model}.fmu"
            with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(copy, "w", zipfile.ZIP_DEFLATED) as dst:
                for item in src.infolist():
                    dst.writestr(item, src.read(item.filename))
                dst.write(fit, arcname=f"resources/{member}")
            fmu, params = copy, {**params, "hull_fit_file": member}
        out[instance] = (model, fmu, params, groups)
    return out


def system_of(scenario: Scenario, source="scenario"):
    """(units: {instance: (model name, fmu path, parameters, OSP variable groups)}, connections: [(from, var, to, var)], step),
    with the FMUs' own variable names: the system the master runs (the template or ``system:``), resolved
    by :meth:`CoSimulation.plan` (so its checks and parameter values are the master's)."""
    db = check_against_hull(scenario, source)
    sim = CoSimulation(scenario, db)
    if sim.system.units.keys() == {"hull"}:
        raise ScenarioError(f"{source}: the export couples hull, controller and wing; key 'wing.enabled' is false")
    plans, connections, _ = sim.plan(sim.system)
    units = {}
    for name, p in plans.items():
        model = read_model_description(str(p.fmu)).coSimulation.modelIdentifier
        units[name] = (model, p.fmu, p.parameters, kinds.kind_of(p.unit).osp_groups)

    def fmu_name(unit, var):
        return plans[unit].interface[var].name

    conns = [(c.source, fmu_name(c.source, c.output), c.target, fmu_name(c.target, c.input)) for c in connections]
    targets = [(b, vb) for _, _, b, vb in conns]
    summed = sorted({f"{b}.{vb}" for b, vb in targets if targets.count((b, vb)) > 1})
    if summed:  # one connection per input in both formats; a sum needs a function unit this export lacks
        raise ScenarioError(f"{source}: the system sums several outputs into {', '.join(summed)}; OSP and SSP "
                            "connect one output to an input (a sum needs a function block, not written here); "
                            "expected a system with one source per input")
    return units, conns, scenario.simulation.step


def unit_step_sizes(scenario: Scenario, source="scenario"):
    """{unit: its own communication step [s]} of the units that have one (Unit.step: a whole multiple of the
    base step, libcosim's decimation factor; OSP's Simulator stepSize)."""
    from .system_files import scenario_system

    return {name: u.step for name, u in scenario_system(scenario, source).units.items() if u.step is not None}


def fmpy_prefix_clashes(names):
    """(a, b) pairs of unit names where a is a prefix of b.  fmpy's ``simulate_ssp`` gives unit a every
    parameter whose name starts with a (without the dot), so 'foil' takes 'foil_controller.feathering' as
    its own 'controller.feathering' and stops with a KeyError: such an archive is valid SSP that fmpy's
    runner cannot apply its parameter set to (fmpy 0.3.x, fmpy/ssp/simulation.py set_parameters)."""
    names = sorted(names)
    return [(a, b) for a in names for b in names if a != b and b.startswith(a)]


def _typed_value(md_vars, name, value):
    var = md_vars[name]
    if var.type == "Real":
        return "Real", repr(float(value))
    if var.type == "Integer":
        return "Integer", str(int(value))
    if var.type == "Boolean":
        return "Boolean", "true" if value else "false"
    return "String", str(value)


def export_osp(scenario: Scenario, out_dir, source="scenario", native=False):
    """Write the FMUs, OspSystemStructure.xml and one <Model>_OspModelDescription.xml per FMU of
    flapfoil's (a foreign FMU gets none: its interface is its author's to describe).  ``native``: the Hull,
    PitchController and Wing as native FMUs (fmus/native_build.py)."""
    import tempfile

    units, connections, step = system_of(scenario, source)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scratch = tempfile.TemporaryDirectory(prefix="flapfoil-export-")
    units = native_export_units(units, step, scratch.name) if native else units
    units = carry_files(units, scratch.name)
    root = ET.Element(f"{{{OSP_NS}}}OspSystemStructure", version="0.1")
    ET.SubElement(root, f"{{{OSP_NS}}}StartTime").text = "0.0"
    ET.SubElement(root, f"{{{OSP_NS}}}BaseStepSize").text = repr(step)
    ET.SubElement(root, f"{{{OSP_NS}}}Algorithm").text = "fixedStep"
    sims = ET.SubElement(root, f"{{{OSP_NS}}}Simulators")
    own_steps = unit_step_sizes(scenario, source)
    written = set()
    for instance, (model, fmu, params, groups) in units.items():
        md_vars = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
        if model not in written:
            shutil.copy2(fmu, out / f"{model}.fmu")
            if groups:  # the unit's kind declares its OSP interface
                _write_osp_model_description(out / f"{model}_OspModelDescription.xml", groups, md_vars)
            written.add(model)
        s = ET.SubElement(sims, f"{{{OSP_NS}}}Simulator", name=instance, source=f"{model}.fmu",
                          **({"stepSize": repr(own_steps[instance])} if instance in own_steps else {}))
        init = ET.SubElement(s, f"{{{OSP_NS}}}InitialValues")
        for key, value in params.items():
            kind, text = _typed_value(md_vars, key, value)
            iv = ET.SubElement(init, f"{{{OSP_NS}}}InitialValue", variable=key)
            ET.SubElement(iv, f"{{{OSP_NS}}}{kind}", value=text)
    conns = ET.SubElement(root, f"{{{OSP_NS}}}Connections")
    for a, va, b, vb in connections:
        c = ET.SubElement(conns, f"{{{OSP_NS}}}VariableConnection")
        ET.SubElement(c, f"{{{OSP_NS}}}Variable", simulator=a, name=va)
        ET.SubElement(c, f"{{{OSP_NS}}}Variable", simulator=b, name=vb)
    _write_xml(root, out / "OspSystemStructure.xml", OSP_NS)
    scratch.cleanup()
    return out


def _write_xml(root, path, default_ns):
    """Write with ``default_ns`` as the default namespace (no ns0: prefixes: libcosim's reader wants none)."""
    ET.register_namespace("", default_ns)
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def _write_osp_model_description(path, osp_groups, md_vars):
    root = ET.Element(f"{{{OSP_MD_NS}}}ospModelDescription", version="1.0")
    units = ET.SubElement(root, f"{{{OSP_MD_NS}}}UnitDefinitions")
    used = set()
    groups = ET.SubElement(root, f"{{{OSP_MD_NS}}}VariableGroups")

    def group(parent, kind, name, content):
        g = ET.SubElement(parent, f"{{{OSP_MD_NS}}}{kind}", name=name)
        for item in content:
            if isinstance(item, tuple):
                group(g, *item)
            else:
                unit = md_vars[item].unit
                used.add(unit)
                ET.SubElement(g, f"{{{OSP_MD_NS}}}Variable", ref=item, unit=unit)

    for kind, name, content in osp_groups:
        group(groups, kind, name, content)
    for unit in sorted(used):
        u = ET.SubElement(units, f"{{{OSP_MD_NS}}}Unit", name=unit)
        ET.SubElement(u, f"{{{OSP_MD_NS}}}BaseUnit", {**{k: str(v) for k, v in OSP_UNITS[unit].items()},
                                                      "factor": "1", "offset": "0"})
    _write_xml(root, path, OSP_MD_NS)


def export_ssp(scenario: Scenario, path, source="scenario", native=False):
    """Write an SSP 1.0 archive: SystemStructure.ssd (components, connectors, connections, parameter
    values inline per component) and the FMUs under resources/, with the same values once more as a
    system-level parameter set (resources/parameters.ssv, names ``unit.variable``): the form fmpy's
    ``simulate_ssp(parameter_set=...)`` applies.  Connectors are the outputs and the connected inputs only:
    a runner that sets every input connector each step (fmpy does, to 0 when unconnected) leaves the other
    inputs at their values, and parameters reach the units through the bindings."""
    import tempfile

    units, connections, step = system_of(scenario, source)
    scratch = tempfile.TemporaryDirectory(prefix="flapfoil-export-")
    units = native_export_units(units, step, scratch.name) if native else units
    units = carry_files(units, scratch.name)
    connected = {(b, vb) for _, _, b, vb in connections}
    path = Path(path)
    for ns, prefix in ((SSD_NS, "ssd"), (SSC_NS, "ssc"), (SSV_NS, "ssv")):
        ET.register_namespace(prefix, ns)
    root = ET.Element(f"{{{SSD_NS}}}SystemStructureDescription", version="1.0", name=scenario.name)
    system = ET.SubElement(root, f"{{{SSD_NS}}}System", name="flapfoil")
    ET.SubElement(ET.SubElement(system, f"{{{SSD_NS}}}ParameterBindings"), f"{{{SSD_NS}}}ParameterBinding",
                  source=PARAMETERS_SSV)
    system_set = ET.Element(f"{{{SSV_NS}}}ParameterSet", version="1.0", name="flapfoil_parameters")
    system_list = ET.SubElement(system_set, f"{{{SSV_NS}}}Parameters")
    elements = ET.SubElement(system, f"{{{SSD_NS}}}Elements")
    files = {}
    for instance, (model, fmu, params, _) in units.items():
        md = read_model_description(str(fmu))
        md_vars = {v.name: v for v in md.modelVariables}
        comp = ET.SubElement(elements, f"{{{SSD_NS}}}Component", name=instance, source=f"resources/{model}.fmu",
                             type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(comp, f"{{{SSD_NS}}}Connectors")
        for v in md.modelVariables:
            # parameters are set by the bindings below, not through connectors: a runner that records every
            # connector (fmpy) would show a parameter connector as a column of zeros
            if v.causality == "output" or (v.causality == "input" and (instance, v.name) in connected):
                c = ET.SubElement(connectors, f"{{{SSD_NS}}}Connector", name=v.name, kind=v.causality)
                ET.SubElement(c, f"{{{SSC_NS}}}{v.type}")
        bindings = ET.SubElement(comp, f"{{{SSD_NS}}}ParameterBindings")
        binding = ET.SubElement(bindings, f"{{{SSD_NS}}}ParameterBinding")
        values = ET.SubElement(binding, f"{{{SSD_NS}}}ParameterValues")
        pset = ET.SubElement(values, f"{{{SSV_NS}}}ParameterSet", version="1.0", name=f"{instance}_parameters")
        plist = ET.SubElement(pset, f"{{{SSV_NS}}}Parameters")
        for key, value in params.items():
            kind, text = _typed_value(md_vars, key, value)
            p = ET.SubElement(plist, f"{{{SSV_NS}}}Parameter", name=key)
            ET.SubElement(p, f"{{{SSV_NS}}}{kind}", value=text)
            if kind != "String":  # fmpy's simulate_ssp sets Real, Integer and Boolean only
                p = ET.SubElement(system_list, f"{{{SSV_NS}}}Parameter", name=f"{instance}.{key}")
                ET.SubElement(p, f"{{{SSV_NS}}}{kind}", value=text)
        files[f"resources/{model}.fmu"] = fmu
    conns = ET.SubElement(system, f"{{{SSD_NS}}}Connections")
    for a, va, b, vb in connections:
        ET.SubElement(conns, f"{{{SSD_NS}}}Connection", startElement=a, startConnector=va, endElement=b,
                      endConnector=vb)
    annotations = ET.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment", startTime="0.0",
                                stopTime=repr(scenario.simulation.duration))
    del annotations
    ET.indent(root)
    path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp):
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="utf-8", xml_declaration=True))
            ET.indent(system_set)
            z.writestr(PARAMETERS_SSV, ET.tostring(system_set, encoding="utf-8", xml_declaration=True))
            for arc, src in files.items():
                z.write(src, arcname=arc)

    atomic_write(path, write)
    scratch.cleanup()
    return path


def read_ssp(path):
    """Read an exported .ssp back: {instance: (fmu member, {parameter: value})}, connections, stop time."""
    from .system_files import parse_ssd

    with zipfile.ZipFile(path) as z:
        return parse_ssd(ET.fromstring(z.read("SystemStructure.ssd")), z.read, str(path))
