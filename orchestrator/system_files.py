"""Systems described in other tools' files, run by flapfoil's master: SSP 1.0 and OSP's OspSystemStructure.xml.

``flapfoil run system.ssp`` / ``flapfoil run DIR/OspSystemStructure.xml`` (or a scenario with
``system: {file: ...}``): every component becomes an FMU unit with the parameter values the file gives it,
every connection a connection.  The FMUs flapfoil builds are recognised by their model identifier, so the
comparison run without the wing and the results know which unit is the hull and which the wing.

:func:`scenario_system` is where a scenario's system is built, from whichever of the three it names (its
``system:`` units and connections, such a file, or the ship template): once per run, by the run's
:class:`~.master.CoSimulation`, which hands it on.
"""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from flapfoil.files import atomic_write

from .sections import ScenarioError
from .system import FOREIGN, Connection, System, Unit, parse_connection, ship_system

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"

#: flapfoil's FMUs by model identifier -> the role they play
ROLES = {"Hull": "hull", "Wing": "wing", "PitchController": "controller"}

_TYPES = {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1"), "String": str}


def is_system_file(path) -> bool:
    p = Path(path)
    return p.suffix.lower() in (".ssp", ".ssd") or p.name == "OspSystemStructure.xml" or \
        (p.is_dir() and (p / "OspSystemStructure.xml").is_file())


def read_system_file(path) -> System:
    """A System from an .ssp archive, a .ssd file (FMU sources relative to it) or an OSP folder / file."""
    p = Path(path)
    if not p.exists():
        raise ScenarioError(f"{p}: system structure file not found")
    if p.is_dir():
        p = p / "OspSystemStructure.xml"
    try:
        if p.suffix.lower() == ".ssp":
            return _read_ssp_archive(p)
        if p.suffix.lower() == ".ssd":
            return _from_ssd(ET.parse(p).getroot(), p.parent, lambda name: (p.parent / name).read_bytes(), str(p))
        return _read_osp(p)
    except (ET.ParseError, zipfile.BadZipFile, KeyError, ValueError) as err:
        if isinstance(err, ScenarioError):
            raise
        raise ScenarioError(f"{p}: not a readable system structure ({type(err).__name__}: {err})") from None


def _value(element, where):
    (child,) = list(element)
    kind = child.tag.split("}")[1]
    if kind not in _TYPES:
        raise ScenarioError(f"{where}: value of type {kind!r}; expected Real, Integer, Boolean or String")
    return _TYPES[kind](child.get("value"))


def _unit(name, fmu, parameters):
    from fmpy import read_model_description

    role = ROLES.get(read_model_description(str(fmu)).coSimulation.modelIdentifier)
    return Unit(name, "fmu", fmu=str(fmu), parameters=parameters, role=role, from_file=True)


def _number_attribute(text, where):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise ScenarioError(f"{where}: {text!r}; expected a step size > 0 s")
    return value


def _read_osp(path: Path) -> System:
    root = ET.parse(path).getroot()
    ns = {"osp": OSP_NS}
    units = {}
    for sim in root.iterfind("osp:Simulators/osp:Simulator", ns):
        name, fmu = sim.get("name"), path.parent / sim.get("source")
        if not fmu.is_file():
            raise ScenarioError(f"{path}: simulator {name!r}: FMU {str(fmu)!r} not found")
        params = {iv.get("variable"): _value(iv, f"{path}: simulator {name!r}, initial value {iv.get('variable')!r}")
                  for iv in sim.iterfind("osp:InitialValues/osp:InitialValue", ns)}
        units[name] = _unit(name, fmu, params)
        if sim.get("stepSize"):  # its own step, a multiple of the base step (libcosim's decimation factor)
            units[name].step = _number_attribute(sim.get("stepSize"), f"{path}: simulator {name!r}, stepSize")
    if root.find("osp:Connections/osp:VariableGroupConnection", ns) is not None:
        raise ScenarioError(f"{path}: VariableGroupConnection is not supported; expected VariableConnection "
                            "(one output to one input)")
    conns = []
    for c in root.iterfind("osp:Connections/osp:VariableConnection", ns):
        a, b = c.findall("osp:Variable", ns)
        conns.append(Connection(a.get("simulator"), a.get("name"), b.get("simulator"), b.get("name")))
    step = root.find("osp:BaseStepSize", ns)
    return System(units, conns, str(path), step=float(step.text) if step is not None else None)


def _read_ssp_archive(path: Path) -> System:
    """The archive's FMUs go to the cache once, under the archive's content hash."""
    from .fmu_cache import cache_dir

    data = path.read_bytes()
    folder = cache_dir() / "systems" / hashlib.sha256(data).hexdigest()[:16]
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        for member in z.namelist():
            if member.lower().endswith(".fmu") and not (folder / member).is_file():
                target = folder / member
                atomic_write(target, lambda p: p.write_bytes(z.read(member)))
        return _from_ssd(root, folder, z.read, str(path))


def parse_ssd(root, read_member, where):
    """{component: (source, {parameter: value})}, [(from, var, to, var)], stop time of an SSD's top system."""
    ns = {"ssd": SSD_NS, "ssv": SSV_NS}
    system = root.find("ssd:System", ns)
    if system.find("ssd:Elements/ssd:System", ns) is not None:
        raise ScenarioError(f"{where}: nested systems are not supported; expected one system of components")

    def bound(element):
        """Parameter values of an element's bindings: inline parameter sets and .ssv files."""
        values = {}
        for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", ns):
            sets = list(binding.iterfind("ssd:ParameterValues/ssv:ParameterSet", ns))
            if binding.get("source"):
                sets.append(ET.fromstring(read_member(binding.get("source"))))
            prefix = binding.get("prefix") or ""
            for pset in sets:
                for p in pset.iterfind("ssv:Parameters/ssv:Parameter", ns):
                    values[prefix + p.get("name")] = _value(p, f"{where}: parameter {p.get('name')!r}")
        return values

    comps = {}
    for comp in system.iterfind("ssd:Elements/ssd:Component", ns):
        comps[comp.get("name")] = (comp.get("source"), bound(comp))
    for key, value in bound(system).items():  # system-level values name the component: 'unit.variable'
        name, _, var = key.partition(".")
        if name not in comps or not var:
            raise ScenarioError(f"{where}: system parameter {key!r}: expected 'component.variable' of a component")
        comps[name][1].setdefault(var, value)
    conns = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in system.iterfind("ssd:Connections/ssd:Connection", ns)]
    for conn in conns:
        if None in (conn[0], conn[2]):
            raise ScenarioError(f"{where}: connection {conn[1]} -> {conn[3]}: connections to the system's own "
                                "connectors are not supported; expected component to component")
    exp = root.find("ssd:DefaultExperiment", ns)
    stop = float(exp.get("stopTime")) if exp is not None and exp.get("stopTime") else None
    return comps, conns, stop


def _from_ssd(root, folder: Path, read_member, where) -> System:
    comps, conns, stop = parse_ssd(root, read_member, where)
    units = {}
    for name, (source, params) in comps.items():
        fmu = folder / source
        if not fmu.is_file():
            raise ScenarioError(f"{where}: component {name!r}: FMU {source!r} not found")
        units[name] = _unit(name, fmu, params)
    return System(units, [Connection(*c) for c in conns], where, stop=stop)


def scenario_for(path, overrides=()):
    """The scenario that runs a system structure file: flapfoil's defaults, ``--set`` overrides, and the
    file's step and stop time where neither gives them."""
    from .scenario import _apply_set, _parse_set, scenario_from_dict

    data = {"name": Path(path).stem if Path(path).name != "OspSystemStructure.xml" else Path(path).parent.name,
            "system": {"file": str(Path(path).resolve())}}
    for item in overrides:
        _apply_set(data, *_parse_set(item))
    scenario = scenario_from_dict(data, str(path))
    return with_file_timing(scenario, read_system_file(path))


def with_file_timing(scenario, system):
    sim = scenario.simulation
    given = sim.model_fields_set
    changes = {}
    if system.step is not None and "step" not in given:
        changes["step"] = system.step
        if "output_interval" not in given:
            changes["output_interval"] = max(sim.output_interval, system.step)
    if system.stop is not None and "duration" not in given:
        changes["duration"] = system.stop
    if changes:
        from .scenario import scenario_from_dict

        data = scenario.model_dump(mode="json", exclude_unset=True)
        data.setdefault("simulation", {}).update(changes)
        scenario = scenario_from_dict(data, system.source)
    return scenario


def scenario_system(scenario, source="scenario") -> System:
    """The scenario's system: its ``system:`` section, or the built-in ship template."""
    if scenario.system is None:
        return ship_system(scenario, source)
    return system_from_section(scenario, source)


def system_from_section(scenario, source="scenario") -> System:
    sec = scenario.system
    if sec.file is not None:
        return read_system_file(sec.file)
    units = {}
    for name, u in sec.units.items():
        kind = u.kind or FOREIGN
        units[name] = Unit(name, kind, fmu=u.fmu, parameters=dict(u.parameters), variables=dict(u.variables),
                           role=u.role, section=u.own_section(), step=u.step)
    where = f"{source}: key 'system.connections'"
    return System(units, [Connection(*parse_connection(text, where)) for text in sec.connections], source)
