"""Unit kinds: what one kind of unit is, in one place, and the registry that finds them.

A system (orchestrator/system.py) is units and connections; each unit names a ``kind``.  Everything the
rest of the project needs to know of a kind is declared by one :class:`UnitKind` subclass: its scenario
section, its FMU (how to get it, and the values of its parameters for a scenario), the ports a connection
may name, what the master records of it, what it stands for in the ship (a foil, what drives a foil, the
ship's hull), its OSP model description, its frequency-domain counterpart where it has one, and its line
in the summary's ``system``.  The master, the results and the command line ask the kind; none of them
names one.

Kinds are found through the entry point group ``flapfoil.unit_kinds`` (as xarray finds its backends):
the project registers its own in its pyproject.toml, and an installed package adds one by declaring an
entry point ``name = "package.module:KindClass"`` in that group (docs/architecture.md walks through it).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import metadata

GROUP = "flapfoil.unit_kinds"

#: the project's own kinds, as its pyproject.toml declares them in GROUP (read from there when the
#: installed metadata predates them: a source checkout installed before the kinds had entry points)
BUILT_IN = {
    "hull": "flapfoil.orchestrator.kinds.hull:Hull",
    "wing": "flapfoil.orchestrator.kinds.wing:Wing",
    "controller": "flapfoil.orchestrator.kinds.controller:PitchController",
    "vertical_foil": "flapfoil.orchestrator.kinds.vertical_foil:VerticalFoil",
    "foil_controller": "flapfoil.orchestrator.kinds.foil_controller:FoilController",
    "prescribed_motion": "flapfoil.orchestrator.kinds.prescribed_motion:PrescribedMotion",
    "fmu": "flapfoil.orchestrator.kinds.foreign_fmu:ForeignFMU",
    "sensor": "flapfoil.orchestrator.kinds.sensor:Sensor",
    "actuator": "flapfoil.orchestrator.kinds.actuator:Actuator",
    "surge": "flapfoil.orchestrator.kinds.propulsion:SurgeKind",
    "propeller": "flapfoil.orchestrator.kinds.propulsion:PropellerKind",
    "machinery": "flapfoil.orchestrator.kinds.propulsion:MachineryKind",
    "propulsion_controller": "flapfoil.orchestrator.kinds.propulsion:PropulsionControllerKind",
}


class UnknownKind(ValueError):
    """A unit names a kind no installed package registers."""


class UnitKind:
    """What a unit kind declares.  Subclass it, set the class attributes, override what differs.

    The defaults are those of a unit that is only an FMU: no scenario section, every Real output
    recorded, no role in the ship, no frequency-domain counterpart.
    """

    #: the name a scenario's ``kind:`` gives
    name: str = ""
    #: the key of the unit's own scenario section (``wing``, ``controller``) and its pydantic model, if any
    section_key: str | None = None
    section = None
    #: the FMU's build inputs (flapfoil.fmus.build.UnitSpec), for kinds built by flapfoil's FMU builder
    fmu_spec = None
    #: the connection roles: the inputs and the outputs a connection may name
    inputs: tuple = ()
    outputs: tuple = ()
    #: outputs the master records of every unit of this kind (empty: every Real output of its FMU)
    recorded: tuple = ()
    #: outputs depend on inputs within the step (steps after the units that feed it)
    direct_feedthrough: bool = True
    #: what the unit stands for in the ship: a foil (thrust and forces on the hull), what drives a foil
    #: (both are left out of the comparison run without the foils), the ship's rigid-body motions, and
    #: whether that ship is the one whose hydrodynamic database is ``ship.hull`` (resistance, RAOs)
    foil: bool = False
    drives_foils: bool = False
    ship: bool = False
    ship_database: bool = False
    #: the scenario's ``sea:`` keys, where the FMU has them, are given over the FMU's own values
    takes_given_sea: bool = False
    #: OSP model description variable groups: (group type, name, [variables or nested groups])
    osp_groups: tuple = ()
    #: one line for the docs' table of FMUs
    description: str = ""

    # --- naming ----------------------------------------------------------------
    @property
    def title(self):
        """The kind in a sentence: 'a vertical foil'."""
        return f"a {self.name.replace('_', ' ')}"

    def acts_as(self, unit):
        """The kind whose place the unit takes in the ship (its own; a foreign FMU's role)."""
        return self.name

    # --- scenario ------------------------------------------------------------------
    def section_of(self, unit, scenario):
        """The section a unit of this kind runs with: its own, else the scenario's (None: the kind has none)."""
        if self.section_key is None:
            return None
        return unit.section if unit.section is not None else getattr(scenario, self.section_key)

    def check_unit(self, unit_section):
        """Refuse a ``system.units`` entry of this kind that cannot run (raise ValueError saying why)."""

    def check_scenario(self, scenario):
        """Refuse a scenario this kind cannot take (raise ValueError saying why): called for every registered
        kind on every scenario, whether or not its system has a unit of this kind."""

    def check_against_ship(self, key, section, *, length, beam, draught, source):
        """Refuse a unit's section that does not fit the ship (raise ScenarioError naming ``key``): the hull
        database's length, beam and draught [m]."""

    # --- the FMU ---------------------------------------------------------------------
    def fmu(self, unit, sim, label):
        """(fmu path, extracted folder or None, extract for this run only, model description)."""
        from fmpy import read_model_description

        from ..fmu_cache import ensure_fmu

        if self.fmu_spec is None:
            raise UnknownKind(f"{label}: kind {self.name!r} declares no FMU")
        fmu, unzip = ensure_fmu(self.name, self.fmu_hulls(sim), sim.cache_root, spec=self.fmu_spec)
        return fmu, unzip, False, read_model_description(str(fmu))

    def fmu_hulls(self, sim):
        """The hulls whose data the FMU embeds (only the hull's FMU embeds any)."""
        return ("paper_ship",)

    def parameters(self, unit, sim, system, interface, connections):
        """The FMU parameter values (names in the system) this kind takes from the scenario."""
        return {}

    def recorded_outputs(self, unit, sim, interface):
        """The outputs the master records of this unit (besides those connected)."""
        if self.recorded:
            return list(self.recorded)
        return [n for n, v in interface.items() if v.causality == "output" and v.type == "Real"]

    # --- results -----------------------------------------------------------------------
    def describe(self, name, unit, scenario):
        """The unit in the summary's one-line ``system``."""
        return f"{name} ({self.name.replace('_', ' ')})"

    #: {output: (unit, description)} for outputs whose FMU's model description gives no unit or description
    #: (a foreign FMU's kind, say); what the model description gives is taken as it is
    attributes: dict = {}

    def variable_attributes(self, name, variable):
        """(unit, description) of one recorded output (``variable``: a :class:`~..foreign.Variable`, from the
        FMU's model description), as the record's NetCDF attributes give them: the model description's,
        completed by the kind's :attr:`attributes` where it says nothing."""
        unit, description = self.attributes.get(name, ("", ""))
        return variable.unit or unit or "", variable.description or description or name

    def statistics(self, name, unit, scenario, columns):
        """What a unit of this kind adds to the summary: {key: value} from the run's recorded columns after the
        ramp ({variable: values}; the system's, with one foil; the unit's own, with several)."""
        return {}

    def run_statistics(self, name, unit, sim, columns, bare):
        """What a unit of this kind adds to the summary from the whole run: ``columns`` the run's recorded
        columns after the ramp ({variable: values}), ``bare`` the run without the foils' (None: no such run),
        ``sim`` the run's CoSimulation (its scenario and database).  Called for every unit of every system."""
        return {}

    def reference_foil(self, name, unit, scenario):
        """(this foil's section, [why the linear reference cannot model it]) for the frequency-domain
        reference (models/coupled_frequency_domain.py); a kind without a counterpart there says why."""
        return None, [f"unit {name!r} is {self.title}: the reference models horizontal wings only"]

    def reference_law(self, unit, scenario):
        """The controller section the reference models for a unit driving a foil, or None if none."""
        return None

    def frequency_domain(self, section, sim):
        """The frequency-domain counterpart of a foil section this kind's :meth:`reference_foil` gave."""
        raise NotImplementedError(f"kind {self.name!r} has no frequency-domain counterpart")


#: a foreign FMU in no role: it stands for nothing in the ship
NO_ROLE = UnitKind()


@dataclass(frozen=True)
class Registered:
    kind: UnitKind
    origin: str  # "distribution version: module:object"


_REGISTRY: dict | None = None
#: {kind name: why it did not register}: an installed package's kind that fails to load is left out, so that
#: it breaks only the scenarios that name it (``get`` says why), not every run
_BROKEN: dict = {}


def _entry_points():
    eps = list(metadata.entry_points(group=GROUP))
    names = {ep.name for ep in eps}
    own = [metadata.EntryPoint(name, value, GROUP) for name, value in BUILT_IN.items() if name not in names]
    return own + eps


def _origin(ep):
    dist = getattr(ep, "dist", None)
    where = f"{dist.name} {dist.version}" if dist is not None else "flapfoil (source tree)"
    return f"{where}: {ep.value}"


def registry(reload=False) -> dict:
    """{kind name: Registered}, the project's kinds first, then those of installed packages."""
    global _REGISTRY
    if _REGISTRY is None or reload:
        found = {}
        _BROKEN.clear()
        eps = _entry_points()
        eps.sort(key=lambda ep: (ep.name not in BUILT_IN, list(BUILT_IN).index(ep.name) if ep.name in BUILT_IN
                                 else 0))
        for ep in eps:
            if ep.name in found:
                raise UnknownKind(f"unit kind {ep.name!r} is registered twice in entry point group {GROUP!r}: "
                                  f"{found[ep.name].origin} and {_origin(ep)}; expected one")
            try:
                obj = ep.load()
                kind = obj() if isinstance(obj, type) else obj
            except Exception as err:
                why = f"unit kind {ep.name!r} ({_origin(ep)}) does not load: {type(err).__name__}: {err}"
            else:
                why = None
                if not isinstance(kind, UnitKind):
                    why = (f"unit kind {ep.name!r} ({_origin(ep)}) is {type(kind).__name__}; expected a "
                           "flapfoil.orchestrator.kinds.UnitKind")
                elif kind.name != ep.name:
                    why = (f"unit kind {ep.name!r} ({_origin(ep)}) calls itself {kind.name!r}; expected the entry "
                           "point's name")
                else:
                    same_key = [r for r in found.values() if kind.section_key and r.kind.section_key ==
                                kind.section_key and r.kind.section is not kind.section]
                    if same_key:
                        why = (f"unit kind {ep.name!r} ({_origin(ep)}) declares section {kind.section_key!r}, "
                               f"which kind {same_key[0].kind.name!r} declares as another model; expected a "
                               "section key of its own")
            if why is not None:
                if ep.name in BUILT_IN:  # the project's own: nothing runs without it
                    raise UnknownKind(why)
                _BROKEN[ep.name] = why
                continue
            found[ep.name] = Registered(kind, _origin(ep))
        _REGISTRY = found
    return _REGISTRY


def listing():
    """One line a registered kind: its name, where it comes from, its ports (what ``flapfoil kinds`` prints)."""
    lines = []
    for name, r in registry().items():
        k = r.kind
        ports = (f"in: {', '.join(k.inputs) or '-'}; out: {', '.join(k.outputs) or '-'}" if k.inputs or k.outputs
                 else "ports: those of its FMU")
        lines.append(f"{name}\t{r.origin}\t{ports}")
    lines += [f"{name}\tnot registered: {why}" for name, why in _BROKEN.items()]
    return lines


def names():
    return list(registry())


def get(name) -> UnitKind:
    """The registered kind ``name``; UnknownKind (one line, the known kinds) if none is."""
    reg = registry()
    if name in _BROKEN:
        raise UnknownKind(_BROKEN[name])
    if name not in reg:
        raise UnknownKind(f"unknown unit kind {name!r}; expected one of {', '.join(reg)}")
    return reg[name].kind


def kind_of(unit) -> UnitKind:
    return get(unit.kind)


def role_of(unit) -> UnitKind:
    """The kind whose place the unit takes in the ship (NO_ROLE for a foreign FMU in no role)."""
    role = kind_of(unit).acts_as(unit)
    return get(role) if role else NO_ROLE


def osp_port(mode, linear, force, velocity, force_dir, velocity_dir):
    """An OSP mechanical port of one rigid-body mode: a force (or moment) and a velocity."""
    kinds = ("LinearMechanicalPort", "Force", "LinearVelocity") if linear else \
        ("AngularMechanicalPort", "Torque", "AngularVelocity")
    load = "force" if linear else "moment"
    return (kinds[0], f"{mode}_port", [(kinds[1], f"{mode}_{load}_{force_dir}", [force]),
                                       (kinds[2], f"{mode}_velocity_{velocity_dir}", [velocity])])


def osp_displacement(mode, linear):
    return ("LinearDisplacement" if linear else "AngularDisplacement", f"{mode}_displacement", [mode])


#: the hull's modes: (name, linear?) -- a force/velocity port each (surge held, so none for it)
MODES = (("sway", True), ("heave", True), ("roll", False), ("pitch", False), ("yaw", False))
