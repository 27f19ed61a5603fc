"""Scenario files: the YAML a user writes, its schema (pydantic), ``extends:`` and ``--set``.

Keys are SI unless their name says otherwise (``speed_kn``, ``*_deg``).
A scenario may ``extends: other.yaml`` (a path relative to the file) and
override any key; ``--set section.key=value`` overrides after that.
YAML is loaded by a ``yaml.SafeLoader`` (no object construction) that refuses a key written
twice in one mapping (plain YAML keeps the last one and drops the other block silently).
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
from pathlib import Path
from typing import Literal, Optional

import numpy as np
import yaml
from pydantic import BaseModel, Field, ValidationError, create_model, field_validator, model_validator

from flapfoil.models.constants import KNOT

from . import kinds
from .fuel_summary import FuelSection
from .sections import ScenarioError
from .sections import Section as _Section

#: the FMUs take the seed as an FMI Integer (32-bit signed): larger seeds would wrap or fail inside them
SEED_MAX = 2**31 - 1


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys in a mapping, naming both lines."""


def _construct_unique_mapping(loader, node, deep=False):
    loader.flatten_mapping(node)
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key: SafeLoader's own error follows
            continue
        if first is not None:
            raise ScenarioError(f"line {key_node.start_mark.line + 1}: key {key!r} is written twice (lines "
                                f"{first} and {key_node.start_mark.line + 1}); expected each key once")
        seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping)


def load_yaml(text: str, source: str):
    """YAML text -> data, duplicate keys refused; errors as ScenarioError naming ``source`` and the line."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except ScenarioError as err:
        raise ScenarioError(f"{source} {err}") from None
    except yaml.YAMLError as err:
        where = ""
        mark = getattr(err, "problem_mark", None)
        if mark is not None:
            where = f" line {mark.line + 1}, column {mark.column + 1}"
        raise ScenarioError(f"{source}{where}: not valid YAML ({getattr(err, 'problem', err)})") from None


class ShipForm(_Section):
    """The hull's form as the calm-water resistance method (Holtrop-Mennen) takes it, where it is not the
    mesh's: each key left out is the hull's own (docs/hull_pipeline.md, "Calm-water resistance")."""

    midship_coefficient: Optional[float] = Field(default=None, gt=0, le=1, description="C_M (C_P = C_B / C_M)")
    prismatic_coefficient: Optional[float] = Field(default=None, gt=0, lt=1, description="C_P (C_M = C_B / C_P)")
    waterplane_coefficient: Optional[float] = Field(default=None, gt=0, le=1, description="C_WP")
    wetted_surface: Optional[float | Literal["mesh"]] = Field(
        default=None, description="bare-hull wetted surface [m2], or 'mesh': the mesh's (the paper's ship "
                                  "otherwise takes its published 380 m2)")
    stern_shape: Optional[float] = Field(default=None, ge=-25, le=10, description="Holtrop-Mennen's C_stern: -25 "
                                         "pram with gondola, -10 V sections, 0 normal, +10 U with Hogner stern")

    @field_validator("wetted_surface")
    @classmethod
    def _positive_surface(cls, v):
        if isinstance(v, float) and not v > 0:
            raise ValueError(f"expected a wetted surface > 0 m2 or 'mesh', got {v!r}")
        return v

    @model_validator(mode="after")
    def _one_of_cm_cp(self):
        if self.midship_coefficient is not None and self.prismatic_coefficient is not None:
            raise ValueError("give midship_coefficient or prismatic_coefficient, not both (C_B = C_P C_M is the "
                             "hull's)")
        return self

    def overrides(self) -> dict:
        """The keys given, as calm_water_resistance.with_form takes them."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class Ship(_Section):
    file: Optional[str] = Field(default=None, description="a ship file (docs/own_ship.md): the ship its folder "
                                "holds (flapfoil ship build), its speeds; instead of hull")
    folder: Optional[str] = Field(default=None, description="with file: its ship folder, where not the default")
    hull: str = "paper_ship"
    form: ShipForm = Field(default_factory=ShipForm, description="the form the calm-water resistance takes")
    speed_kn: Optional[float] = Field(default=None, gt=0, description="forward speed [kn]")
    speed_mps: Optional[float] = Field(default=None, gt=0, description="forward speed [m/s]")
    lateral: bool = Field(default=False, description="sway, roll and yaw too (the hull's lateral data set)")
    roll_damping: Literal["ikeda", "linear"] = Field(
        default="ikeda", description="viscous roll damping: Ikeda's (linear + quadratic) or roll_damping_b44 alone")
    roll_damping_b44: float = Field(default=0.0, ge=0, description="linear viscous roll damping [N m s/rad] "
                                    "(added to Ikeda's with roll_damping: ikeda)")
    sway_restoring_period: float = Field(default=100.0, ge=0, description="course keeping: sway alone held "
                                         "with this natural period [s] (0: free)")
    yaw_restoring_period: float = Field(default=20.0, ge=0, description="idealised autopilot: yaw alone held "
                                        "with this natural period [s] (0: free; the bare hull at speed is "
                                        "directionally unstable)")
    restoring_damping_ratio: float = Field(default=0.7, ge=0, description="fraction of critical of both")

    @model_validator(mode="before")
    @classmethod
    def _ship_file(cls, data):
        """``file: SHIP.yaml``: the hull is its built folder's database, the speed by default its design speed."""
        if isinstance(data, dict) and data.get("file") is not None:
            data = _ship_from_file(data)
        return data

    @model_validator(mode="after")
    def _one_speed(self):
        if self.speed_kn is not None and self.speed_mps is not None:
            raise ValueError("give speed_kn or speed_mps, not both")
        if self.speed_kn is None and self.speed_mps is None:
            self.speed_kn = 10.6
        return self

    @property
    def speed(self) -> float:
        """Forward speed [m/s]."""
        return self.speed_mps if self.speed_mps is not None else self.speed_kn * KNOT


def load_ship_file(path):
    """A ship file (models/ship.py's ShipSpec), validated; ScenarioError naming the file, line, key, value and
    what was expected."""
    from flapfoil.models.ship import ShipSpec

    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: ship file not found")
    data = load_yaml(path.read_text(), str(path))
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: expected a mapping of keys (mesh, forward, lpp, draught, displacement_t, ...)")
    try:
        return ShipSpec.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(_explain(err, str(path), path, model=ShipSpec)) from None


def _ship_from_file(ship: dict) -> dict:
    from flapfoil.models.hydrodynamic_database import read_netcdf
    from flapfoil.models.ship import database_path, ship_folder, ship_name, steps_not_built

    path = Path(ship["file"])
    spec = load_ship_file(path)
    folder = Path(ship["folder"]) if ship.get("folder") else ship_folder(path, spec)
    db = database_path(folder, ship_name(path, spec))
    if ship.get("hull") not in (None, str(db)):  # a scenario.json written by a run has both, the same
        raise ValueError("give file (a ship file) or hull (a built-in hull or a database file), not both")
    missing = steps_not_built(folder, path, spec)
    if missing or not db.is_file():
        state = "not built" if not db.is_file() else f"out of date ({', '.join(missing)}: made from another ship " \
                                                     "file or mesh)"
        raise ValueError(f"the ship folder {folder} is {state}; expected `flapfoil ship build {path}` first")
    out = dict(ship, hull=str(db))
    if spec.form and "form" not in ship:  # the ship file's form for Holtrop-Mennen, where the scenario gives none
        out["form"] = dict(spec.form)
    if out.get("speed_kn") is None and out.get("speed_mps") is None:
        out["speed_kn"] = float(read_netcdf(db).attrs["design_speed_kn"])
    return out


class Sea(_Section):
    kind: Literal["irregular", "regular", "calm"] = "irregular"
    spectrum: Literal["jonswap", "pierson-moskowitz"] = "jonswap"
    hs: float = Field(default=5.0, gt=0, le=30, description="significant wave height [m]")
    tp: float = Field(default=11.0, gt=0, le=40, description="peak period [s]")
    gamma: float = Field(default=3.3, ge=1, le=10)
    components: int = Field(default=200, ge=1, le=5000)
    seed: int = Field(default=1, description="seed of the wave phases and frequencies (an FMI Integer: 32-bit)")
    ramp: float = Field(default=20.0, ge=0, description="cosine ramp of the wave forcing [s]")
    omega_min_factor: float = Field(default=0.5, gt=0, lt=1)
    omega_max_factor: float = Field(default=5.0, gt=1, le=20)
    height: float = Field(default=1.0, gt=0, le=30, description="regular wave height [m]")
    wavelength_over_length: float = Field(default=1.0, gt=0, le=50, description="regular wave lambda / L")
    heading_deg: float = Field(default=180.0, ge=0, lt=360, description="wave heading [deg]: 180 head seas, 90 "
                               "beam seas from starboard, 0 following")
    spreading_s: Optional[float] = Field(default=None, gt=0, description="cos-2s spreading exponent (none: "
                                         "long-crested)")

    @field_validator("seed")
    @classmethod
    def _seed_range(cls, v):
        if not 0 <= v <= SEED_MAX:
            raise ValueError(f"expected an integer from 0 to {SEED_MAX}: the FMUs take the seed as an FMI Integer "
                             "(32-bit signed)")
        return v


class Simulation(_Section):
    duration: float = Field(default=10800.0, gt=0, le=1e7, description="simulated time [s]")
    step: float = Field(default=0.05, gt=0, description="macro step [s]")
    output_interval: float = Field(default=0.5, gt=0, description="recording interval [s]")
    algorithm: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"
    compare_without_wing: bool = Field(default=True, description="also run the bare hull for the plots")
    unit_timeout: Optional[float] = Field(default=None, gt=0, description="wall seconds one unit's step may take "
                                          "before the run stops it (off by default)")
    realtime: Optional[float] = Field(default=None, gt=0, le=1000, description="pace the run to the wall clock: "
                                      "simulated seconds per wall second (1: real time), for hardware in the loop; "
                                      "the summary gives the overruns and the step lateness (off by default)")
    # 60 s: much longer than the thrust's correlation time (1.4 s measured), shorter than the slowest beat of the
    # discretised sea (2 pi / spacing of the encounter frequencies, ~300 s for 200 components), beyond which
    # window means scatter less than a real sea's would (docs/paper_case.md, the window study)
    statistics_window: float = Field(default=60.0, gt=0, description="window of the batch means behind the mean "
                                     "thrust's confidence interval [s] (docs/paper_case.md: why 60 s)")

    @model_validator(mode="after")
    def _consistent(self):
        if self.output_interval < self.step:
            raise ValueError(f"output_interval = {self.output_interval} s is shorter than step = {self.step} s")
        ratio = self.output_interval / self.step
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"output_interval = {self.output_interval} s: expected a whole number of steps "
                             f"(step = {self.step} s)")
        if self.step > self.duration:
            raise ValueError(f"step = {self.step} s is longer than duration = {self.duration} s")
        return self


def _kind_sections() -> dict:
    """{section key: (its pydantic model, [the kinds whose units take it])} of the registered kinds, in the
    registry's order (the project's kinds first)."""
    out = {}
    for name, r in kinds.registry().items():
        if r.kind.section_key:
            out.setdefault(r.kind.section_key, (r.kind.section, []))[1].append(name)
    return out


#: the kinds' sections: each is a section of the scenario (the ship template's, the default of every unit of
#: a kind that takes it) and of a ``system.units`` entry of such a kind (that unit's own, the scenario's changed)
KIND_SECTIONS = _kind_sections()


class _SystemUnitFields(_Section):
    """One unit of a ``system:``: a registered ``kind`` or an ``fmu`` file, with parameter values (and, for
    a kind with a section, that unit's own section under the section's key)."""

    kind: Optional[str] = Field(
        default=None, description="a registered unit kind (`flapfoil kinds`; its parameters come from the "
                                  "scenario's sections)")
    fmu: Optional[str] = Field(default=None, description="an FMI 2.0 co-simulation FMU file instead of a kind")
    role: Optional[str] = Field(
        default=None, description="the kind whose place an FMU takes in the ship (hull, wing, controller: the "
                                  "comparison run without the foils drops foils and what drives them)")
    variables: dict[str, str] = Field(default_factory=dict,
                                      description="FMU: name used in the system -> the FMU's own variable name")
    parameters: dict[str, float | int | str | bool] = Field(default_factory=dict,
                                                            description="FMU variable values (parameters, "
                                                                        "or the value of an unconnected input)")
    step: Optional[float] = Field(default=None, gt=0, description="the unit's own communication step [s], a "
                                  "whole multiple of simulation.step (default: simulation.step; OSP's stepSize)")

    @model_validator(mode="before")
    @classmethod
    def _registered_kind(cls, data):
        """An unknown kind is the error, not the keys of its section that no registered kind declares."""
        if isinstance(data, dict) and isinstance(data.get("kind"), str):
            try:
                kinds.get(data["kind"])
            except kinds.UnknownKind as err:
                raise ValueError(str(err)) from None
        return data

    def own_section(self):
        """The unit's own section of its kind (None: the scenario's, or the kind has none)."""
        key = kinds.get(self.kind).section_key if self.kind is not None else None
        return getattr(self, key) if key else None

    @model_validator(mode="after")
    def _kind_or_fmu(self):
        if (self.kind is None) == (self.fmu is None):
            raise ValueError(f"give a unit kind ({', '.join(k for k in kinds.names() if k != 'fmu')}) or an fmu "
                             "file, not both and not neither")
        if self.kind is not None:
            try:
                kind = kinds.get(self.kind)
            except kinds.UnknownKind as err:
                raise ValueError(str(err)) from None
            if kind.name == "fmu":
                raise ValueError("kind 'fmu' is given by an fmu file: give 'fmu: FILE' instead")
        for key, (_, owners) in KIND_SECTIONS.items():
            if getattr(self, key) is not None and self.kind not in owners:
                raise ValueError(f"a {key!r} section belongs to a unit of kind {' or '.join(owners)}")
        if self.kind is not None and (self.variables or self.role):
            raise ValueError("'variables' and 'role' belong to an fmu unit")
        if self.role is not None:
            roles = [k for k in kinds.names() if k != "fmu"]
            if self.role not in roles:
                raise ValueError(f"role {self.role!r}: expected the kind whose place the FMU takes, one of "
                                 f"{', '.join(roles)}")
        if self.kind is not None:
            kind.check_unit(self)
        return self


SystemUnit = create_model(
    "SystemUnit", __base__=_SystemUnitFields, __module__=__name__, __doc__=_SystemUnitFields.__doc__,
    **{key: (Optional[model], Field(default=None, description=f"kind {' or '.join(owners)}: this unit's {key} "
                                    f"section (the scenario's {key} section with these keys changed)"))
       for key, (model, owners) in KIND_SECTIONS.items()})


class SystemSection(_Section):
    """The system as data: units and the connections between them (several outputs into one input are
    summed, as OSP's Sum function), or a system structure file (SSP, OSP) that describes them."""

    units: dict[str, SystemUnit] = Field(default_factory=dict)
    connections: list[str] = Field(default_factory=list,
                                   description="'unit.output -> unit.input', or 'unit -> unit' for every output "
                                               "named like an input")
    file: Optional[str] = Field(default=None, description="an .ssp archive, a .ssd, or an OspSystemStructure.xml")

    @model_validator(mode="after")
    def _units_or_file(self):
        if (self.file is None) == (not self.units):
            raise ValueError("give units (and connections) or a system structure file, not both and not neither")
        for name in self.units:
            if not name.isidentifier():
                raise ValueError(f"unit name {name!r}: expected letters, digits and underscores")
        return self


class Seakeeping(_Section):
    """Where the seakeeping criteria are evaluated (models/seakeeping_criteria.py)."""

    bridge_x: float = Field(default=0.0, description="bridge position from midship, forward + [m]")
    freeboard_fp: Optional[float] = Field(default=None, gt=0, description="freeboard at the forward perpendicular "
                                          "[m]; default: the minimum bow height of the 1966 Load Line Convention")


class Output(_Section):
    directory: Optional[str] = None
    plots: bool = True


#: the settings :meth:`Scenario.digest` leaves out, as dotted keys: they do not change the numbers (an output
#: folder's stored run is not said to differ in them: lifecycle.scenario_differences)
NOT_IN_DIGEST = ("name", "description", "output", "simulation.unit_timeout", "simulation.realtime")


class _ScenarioMethods(_Section):
    """A scenario: the ship, the sea, the kinds' sections (``wing:``, ``controller:``, those of installed
    kinds), the simulation, where the criteria are evaluated, the output, and the system that runs."""

    @model_validator(mode="before")
    @classmethod
    def _unit_sections_from_the_scenario(cls, data):
        """A unit's section (``wing:``, ``controller:``) changes the scenario's section of that name (written
        once); the keys a section says a unit does not inherit (a controller's ``fmu``) are not taken."""
        system = data.get("system") if isinstance(data, dict) else None
        units = system.get("units") if isinstance(system, dict) else None
        if isinstance(units, dict):
            for unit in units.values():
                for key, (model, _) in KIND_SECTIONS.items():
                    if isinstance(unit, dict) and isinstance(unit.get(key), dict):
                        base = data.get(key) if isinstance(data.get(key), dict) else {}
                        kept = getattr(model, "not_inherited_by_units", ())
                        base = {k: v for k, v in base.items() if k not in kept}
                        unit[key] = _deep_merge(base, unit[key])
        return data

    @model_validator(mode="after")
    def _kinds_accept_the_scenario(self):
        for r in kinds.registry().values():
            r.kind.check_scenario(self)
        return self

    def digest(self) -> str:
        """Hash of what determines the numbers (not the name, description or output folder).  A file the
        scenario names (a hull database, an FMU, a system file) counts by its name and content, not by where
        it lies: the same scenario on a machine that keeps the file elsewhere (a sweep's worker) has the same
        digest, and a file rebuilt in place gives another."""
        exclude = {}
        for key in NOT_IN_DIGEST:
            top, _, inner = key.partition(".")
            exclude[top] = exclude.get(top, set()) | {inner} if inner else True
        content = self.model_dump(mode="json", exclude=exclude)
        # a kind's section no unit of the system takes, left at its defaults, says nothing of the numbers (and
        # leaves the digests of scenarios written before that kind existed as they were)
        if content["ship"].get("form") == ShipForm().model_dump(mode="json"):  # the hull's own form
            content["ship"].pop("form")
        for key in ("file", "folder"):  # no ship file: the digests of the scenarios written before it as they were
            if content["ship"].get(key) is None:
                content["ship"].pop(key, None)
        if content.get("fuel") == FuelSection().model_dump(mode="json"):  # the default fuel: digests as before it
            content.pop("fuel")
        used = {kind.section_key for _, kind, _ in unit_sections(self)}
        for key, (model, _) in KIND_SECTIONS.items():
            if key not in used and content.get(key) == model().model_dump(mode="json"):
                content.pop(key)
            for unit in ((content.get("system") or {}).get("units") or {}).values():
                if unit.get(key, False) is None:  # no section of its own: the scenario's, counted above
                    unit.pop(key)
        for keys, path in scenario_files(content).items():
            _set_in(content, keys, {"file": Path(path).name, "sha256": members_digest(file_members(keys, path))})
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:12]

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


Scenario = create_model(
    "Scenario", __base__=_ScenarioMethods, __module__=__name__, __doc__=_ScenarioMethods.__doc__,
    name=(str, "scenario"), description=(str, ""),
    ship=(Ship, Field(default_factory=Ship)), sea=(Sea, Field(default_factory=Sea)),
    **{key: (model, Field(default_factory=model)) for key, (model, _) in KIND_SECTIONS.items()},
    fuel=(FuelSection, Field(default_factory=FuelSection)),
    simulation=(Simulation, Field(default_factory=Simulation)),
    seakeeping=(Seakeeping, Field(default_factory=Seakeeping)), output=(Output, Field(default_factory=Output)),
    system=(Optional[SystemSection], Field(default=None, description="units and connections; without it the "
                                                                       "built-in ship template")))


def scenario_files(data: dict) -> dict:
    """{key path (a tuple): file path} of every file a scenario (as ``model_dump(mode="json")``) reads: the
    hull database (``ship.hull`` when it names a file), the controller FMU, the system file, the units' FMUs.
    Built-in hulls are names, not files, and are not listed."""
    out = {}

    def take(keys, value):
        if isinstance(value, str) and (Path(value).suffix or Path(value).is_dir()):
            out[keys] = value

    take(("ship", "hull"), (data.get("ship") or {}).get("hull"))
    take(("ship", "file"), (data.get("ship") or {}).get("file"))
    take(("controller", "fmu", "path"), ((data.get("controller") or {}).get("fmu") or {}).get("path"))
    system = data.get("system") or {}
    take(("system", "file"), system.get("file"))
    for name, unit in (system.get("units") or {}).items():
        take(("system", "units", name, "fmu"), (unit or {}).get("fmu"))
        take(("system", "units", name, "controller", "fmu", "path"),
             (((unit or {}).get("controller") or {}).get("fmu") or {}).get("path"))
    return out


def file_members(keys, path) -> list:
    """[(name relative to the file's folder, path)] of what a file the scenario names brings along, the file
    itself first: a hull database its sections file (``<name>_sections.nc`` beside it: the added resistance
    reads it); an ``.ssd`` or an OspSystemStructure.xml the other files of its folder (the FMUs it names
    beside it); an OSP folder every file in it.  An ``.ssp`` archive and an FMU are whole by themselves."""
    path = Path(path)
    if path.is_dir():
        return [(f"{path.name}/{f.name}", f) for f in sorted(path.iterdir()) if f.is_file()]
    members = [(path.name, path)]
    if keys == ("ship", "hull") and path.suffix == ".nc":
        from flapfoil.models.added_resistance import sections_path_for
        from flapfoil.models.hydrodynamic_database import database_source

        sections = sections_path_for(database_source(str(path))[0], path)
        if sections.is_file():
            members.append((sections.name, sections))
    elif keys == ("system", "file") and path.suffix.lower() in (".ssd", ".xml") and path.parent.is_dir():
        members += [(f.name, f) for f in sorted(path.parent.iterdir()) if f.is_file() and f != path]
    return members


def members_digest(members) -> str:
    """sha256 over the names and contents of a file's members (:func:`file_members`)."""
    h = hashlib.sha256()
    for name, path in members:
        h.update(name.encode())
        h.update(file_digest(path).encode())
    return h.hexdigest()


def _set_in(data: dict, keys, value):
    for k in keys[:-1]:
        data = data[k]
    data[keys[-1]] = value


def with_files(data: dict, paths: dict) -> dict:
    """A copy of the scenario data with the files at ``paths`` ({key path: new path}) instead."""
    data = copy.deepcopy(data)
    for keys, path in paths.items():
        _set_in(data, keys, str(path))
    return data


_FILE_DIGESTS = {}


def file_digest(path) -> str:
    """sha256 of a file's content (cached while its size and modification time stay); a file that cannot be
    read counts by its path (the run itself reports it missing)."""
    path = Path(path)
    try:
        st = path.stat()
    except OSError:
        return f"unreadable:{path}"
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _FILE_DIGESTS:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        _FILE_DIGESTS[key] = h.hexdigest()
    return _FILE_DIGESTS[key]


def _deep_merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_yaml(path: Path, chain=()):
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file not found")
    text = path.read_text()
    data = load_yaml(text, str(path))
    if data is None:
        raise ScenarioError(f"{path}: the scenario file is empty (no keys{', only comments' if text.strip() else ''}); "
                            f"expected at least a name or an 'extends:'")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: expected a mapping of sections at the top level, got {type(data).__name__}")
    _resolve_files(data, path.parent)
    parent = data.pop("extends", None)
    if parent is not None:
        if not isinstance(parent, str):
            raise ScenarioError(f"{path}: key 'extends' = {parent!r}: expected a file path")
        parent_path = (path.parent / parent).resolve()
        if parent_path in chain:
            raise ScenarioError(f"{path}: 'extends' makes a loop through {parent_path}")
        data = _deep_merge(_read_yaml(parent_path, chain + (path.resolve(),)), data)
    return data


def _parse_set(item: str):
    if "=" not in item:
        raise ScenarioError(f"--set {item!r}: expected section.key=value")
    key, value = item.split("=", 1)
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = value
    return key.strip(), parsed


def _apply_set(data: dict, key: str, value):
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ScenarioError(f"--set {key}: {p!r} is not a section")
    node[parts[-1]] = value


def _line_of(path: Path, loc):
    """Line of a key path in the YAML file, when it is written there directly (best effort)."""
    try:
        node = yaml.compose(path.read_text())
    except Exception:
        return None
    for part in loc:
        if node is None or not hasattr(node, "value") or not isinstance(node.value, list):
            return None
        found = None
        for item in node.value:
            if isinstance(item, tuple) and getattr(item[0], "value", None) == part:
                found = item
                break
        if found is None:
            return None
        node = found[1]
        line = found[0].start_mark.line + 1
    return line if loc else None


def _known_keys(model, loc):
    cls = model
    for part in loc[:-1]:
        field = cls.model_fields.get(part)
        if field is None:
            return []
        ann = field.annotation
        args = getattr(ann, "__args__", None)
        cls = next((a for a in (args or (ann,)) if isinstance(a, type) and issubclass(a, BaseModel)), None)
        if cls is None:
            return []
    return list(cls.model_fields)


def _explain(err: ValidationError, source: str, path: Optional[Path], overrides=None, model=None) -> str:
    """One line per error: the file and line (or the ``--set`` argument) of the key, its value, what was expected.
    ``model``: the schema the data were validated against (default the scenario's; a ship file's)."""
    lines = []
    overrides = overrides or {}
    for e in err.errors():
        loc = tuple(str(p) for p in e["loc"])
        key = ".".join(loc) or "(top level)"
        where = ""
        given = next((arg for k, arg in overrides.items() if key == k or key.startswith(k + ".")), None)
        if given is not None:  # the value came from the command line, not from the file
            where = f" (--set {given})"
        elif path is not None:
            line = _line_of(path, loc)
            if line:
                where = f" line {line}"
        value = e.get("input")
        if e["type"] == "extra_forbidden":
            near = difflib.get_close_matches(loc[-1], _known_keys(model or Scenario, loc), n=1)
            hint = f"; did you mean '{'.'.join(loc[:-1] + (near[0],))}'?" if near else ""
            lines.append(f"{source}{where}: unknown key '{key}'{hint}")
        else:
            shown = "" if isinstance(value, dict) else f" = {value!r}"
            msg = e["msg"].removeprefix("Value error, ")
            if e["type"] == "finite_number":
                msg = "not a finite number; expected a finite value"
            lines.append(f"{source}{where}: key '{key}'{shown}: {msg}")
    return "\n".join(lines)


def load_scenario(path, overrides=()) -> Scenario:
    """Read, merge (``extends``), override (``--set``) and validate a scenario file."""
    path = Path(path)
    data = _read_yaml(path)
    given = {}
    for item in overrides:
        key, value = _parse_set(item)
        _apply_set(data, key, value)
        given[key] = item
    data.setdefault("name", path.stem)
    return scenario_from_dict(data, str(path), path, given)


def _resolve_files(data: dict, folder: Path):
    """File paths written in a scenario file (a hull database, a controller FMU) are relative to that
    file's folder (also through ``extends``); one that exists only relative to the working directory is
    kept as given, as are paths from ``--set``."""
    def resolve(section, key):
        value = section.get(key) if isinstance(section, dict) else None
        if isinstance(value, str) and Path(value).suffix and not Path(value).is_absolute() \
                and (folder / value).exists():
            section[key] = str((folder / value).resolve())

    ship, controller, system = data.get("ship"), data.get("controller"), data.get("system")
    resolve(ship, "hull")
    resolve(ship, "file")
    if isinstance(ship, dict) and isinstance(ship.get("folder"), str) and (folder / ship["folder"]).is_dir():
        ship["folder"] = str((folder / ship["folder"]).resolve())
    resolve(controller.get("fmu") if isinstance(controller, dict) else None, "path")
    if isinstance(system, dict):
        resolve(system, "file")
        for unit in (system.get("units") or {}).values():
            resolve(unit, "fmu")


def scenario_from_dict(data: dict, source="scenario", path=None, overrides=None) -> Scenario:
    """overrides: {key: the ``--set`` argument} that set it, cited instead of the file's line."""
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(_explain(err, source, path, overrides)) from None
    return scenario


def unit_sections(scenario: Scenario):
    """(key, kind, section) of every unit of the scenario's system whose kind has a section: the key where the
    user writes it (``wing``, ``system.units.NAME.wing``), the unit's kind, the section it runs with."""
    if scenario.system is None:  # the ship template: its units take the scenario's sections
        from .system import ship_system

        units = [(None, kinds.get(u.kind)) for u in ship_system(scenario).units.values()]
    else:
        units = [(name, kinds.get(u.kind)) for name, u in scenario.system.units.items() if u.kind is not None]
    out = []
    for name, kind in units:
        key = kind.section_key
        if key is None:
            continue
        own = getattr(scenario.system.units[name], key) if name is not None else None
        out.append((key if name is None else f"system.units.{name}.{key}", kind,
                    own if own is not None else getattr(scenario, key)))
    return out


#: recorded samples after the ramp a run needs for its statistics and plots (the plots want > 10 samples)
STATISTICS_MIN_SAMPLES = 10
def check_statistics_window(scenario: Scenario, source="scenario"):
    """A run that writes results (``flapfoil run``, a sweep's case, ``scenario check``) lasts long enough
    for its statistics and plots; a co-simulation by itself (the API's CoSimulation) may be shorter."""
    sea, sim = scenario.sea, scenario.simulation
    if sim.duration < sea.ramp + STATISTICS_MIN_SAMPLES * sim.output_interval:
        raise ScenarioError(
            f"{source}: key 'simulation.duration' = {sim.duration:g} s: the statistics and plots start after the "
            f"wave ramp (sea.ramp = {sea.ramp:g} s) and need {STATISTICS_MIN_SAMPLES} recorded samples after it; "
            f"expected duration >= {sea.ramp + STATISTICS_MIN_SAMPLES * sim.output_interval:g} s")


def _check_step_resolves_the_sea(scenario, source, w_top, U):
    """The step must resolve the shortest encounter period of the sea (a tenth of it).  The sea is what set
    that period, so the message names the sea's key first and says which sea would fit the step."""
    step = scenario.simulation.step
    g = 9.81
    te = 2 * math.pi / (w_top + w_top**2 / g * U)
    if step <= te / 10:
        return
    # the highest absolute frequency whose encounter period is 10 steps: w + w^2 U / g = 2 pi / (10 step)
    we_max = 2 * math.pi / (10 * step)
    w_max = we_max if U <= 0 else (math.sqrt(1 + 4 * U / g * we_max) - 1) / (2 * U / g)
    sea = scenario.sea
    if sea.kind == "irregular":
        what = (f"key 'sea.tp' = {sea.tp} s: the sea's shortest component ({sea.omega_max_factor:g} x its peak "
                f"frequency: {w_top:.3f} rad/s) is met every {te:.3f} s at {U / KNOT:.3g} kn, and the step "
                f"{step} s resolves encounter periods down to {10 * step:.3g} s only; expected sea.tp >= "
                f"{2 * math.pi * sea.omega_max_factor / w_max:.2f} s at this step")
    else:
        what = (f"key 'sea.wavelength_over_length' = {sea.wavelength_over_length}: the wave ({w_top:.3f} rad/s) is "
                f"met every {te:.3f} s at {U / KNOT:.3g} kn, and the step {step} s resolves encounter periods down "
                f"to {10 * step:.3g} s only; expected a wave of at most {w_max:.3f} rad/s at this step")
    step_key = (f"key 'simulation.step' = {step} s: expected at most a tenth of the shortest encounter period "
                f"({te:.3f} s), i.e. step <= {te / 10:.4f} s")
    if step != type(scenario.simulation).model_fields["step"].default:
        # the step was chosen: it is what to change, the sea is why
        raise ScenarioError(f"{source}: {step_key}; the sea sets that period: {what.split(': ', 1)[1]}")
    raise ScenarioError(f"{source}: {what} (or simulation.step <= {te / 10:.4f} s: a tenth of the shortest "
                        f"encounter period)")


def check_against_hull(scenario: Scenario, source="scenario"):
    """Checks that need the hull's data: speed in the database, frequency grid, wing placement, step.

    Returns the hydrodynamic database (the caller needs it anyway).
    """
    from flapfoil.models.hull_geometry import BUILTIN_HULLS, PAPER_HYDROSTATICS
    from flapfoil.models.hydrodynamic_database import default_database_path, load_database

    hull = scenario.ship.hull
    if hull not in BUILTIN_HULLS and not Path(hull).suffix:
        raise ScenarioError(f"{source}: key 'ship.hull' = {hull!r}: expected one of {', '.join(BUILTIN_HULLS)} "
                            "or a hydrodynamic database file (.nc)")
    db_path = Path(hull) if Path(hull).suffix == ".nc" else default_database_path(hull)
    try:
        db = load_database(db_path)
    except (FileNotFoundError, ValueError) as err:
        raise ScenarioError(f"{source}: key 'ship.hull' = {hull!r}: {err}") from None
    U = scenario.ship.speed
    try:  # a stored speed, or any speed between the stored ones (HydrodynamicDatabase.at_speed)
        db.resolve_speed(U, "key 'ship.speed_kn'")
    except ValueError as err:
        raise ScenarioError(f"{source}: {err}") from None
    form = scenario.ship.form.overrides()
    if form:  # a form the hull cannot have (C_P below its C_B and the like) is the scenario's error
        from flapfoil.models.resistance_balance import hull_particulars

        try:
            if hull_particulars(db, form=form) is None:
                raise ValueError("the hull has no particulars for the calm-water resistance to change (rebuild its "
                                 "database with flapfoil hydro build)")
        except ValueError as err:
            given = ", ".join(f"{k} = {v!r}" for k, v in form.items())
            raise ScenarioError(f"{source}: key 'ship.form' ({given}): {err}") from None
    L = float(db.dataset.attrs.get("length_m", PAPER_HYDROSTATICS["length_m"]))
    T = float(db.dataset.attrs.get("draught_m", PAPER_HYDROSTATICS["draught_m"]))
    sea = scenario.sea
    w_db = db.omega
    if sea.kind == "irregular":
        wp = 2 * math.pi / sea.tp
        lo, hi = sea.omega_min_factor * wp, sea.omega_max_factor * wp
        if lo < w_db[0] * 0.999:
            # components below the database's grid are allowed while they carry next to no energy: there
            # the hull follows the waves and the excitation is held at its long-wave value
            from flapfoil.models.waves import SeaState

            comps = SeaState.from_parameters(sea.spectrum, sea.hs, sea.tp, sea.gamma, sea.components, sea.seed,
                                             sea.ramp, sea.omega_min_factor, sea.omega_max_factor).components()
            below = comps.omega < w_db[0]
            fraction = float(np.sum(comps.amplitude[below] ** 2) / np.sum(comps.amplitude**2))
            if fraction > 1e-3:
                raise ScenarioError(
                    f"{source}: key 'sea.tp' = {sea.tp} s: {100 * fraction:.2f} % of the sea's energy lies below the "
                    f"hull database's lowest frequency ({w_db[0]:.3f} rad/s, lambda/L = "
                    f"{2 * math.pi * 9.81 / w_db[0] ** 2 / L:.0f}); expected at most 0.1 % (a shorter tp, or a "
                    f"database built to longer waves)")
        if wp > w_db[-1]:
            raise ScenarioError(
                f"{source}: key 'sea.tp' = {sea.tp} s: the spectral peak ({wp:.3f} rad/s) lies above the hull "
                f"database's frequencies (up to {w_db[-1]:.3f} rad/s); expected tp >= {2 * math.pi / w_db[-1]:.2f} s")
        w_top = hi
    elif sea.kind == "regular":
        w_top = math.sqrt(2 * math.pi * 9.81 / (sea.wavelength_over_length * L))
        if not (w_db[0] <= w_top <= w_db[-1]):
            raise ScenarioError(
                f"{source}: key 'sea.wavelength_over_length' = {sea.wavelength_over_length}: the wave frequency "
                f"{w_top:.3f} rad/s is outside the hull database ({w_db[0]:.3f} to {w_db[-1]:.3f} rad/s)")
    else:
        w_top = None
    if w_top is not None:
        _check_step_resolves_the_sea(scenario, source, w_top, U)
    B = float(db.dataset.attrs.get("beam_m", PAPER_HYDROSTATICS["beam_m"]))
    for key, kind, section in unit_sections(scenario):
        kind.check_against_ship(key, section, length=L, beam=B, draught=T, source=source)
    from .ship_foil import check_scenario_foils

    check_scenario_foils(unit_sections(scenario), scenario, db, source)
    return db
