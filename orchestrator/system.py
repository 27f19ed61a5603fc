"""The system as data: units, connections, and the step order derived from them.

A system is units (an instance name; a built-in kind or an FMU file; parameter
values) and connections (``unit.output -> unit.input``; several outputs into one
input are summed, as OSP's Sum function).  This module knows nothing of hulls or
wings beyond the names of the built-in kinds: the ship with its foil is one
template of it (:func:`ship_system`), built from a scenario.

Step order (Gauss-Seidel): a unit with direct feedthrough (its outputs at t + h
depend on its inputs at t + h: wing, controller) steps after the units that feed
it; a unit without (the hull: its outputs are states) depends on nobody within a
step and goes first, stepping with its inputs held from t.  The order is a
topological sort of the feedthrough dependencies, ties broken by the order the
units are declared in; if a cycle is left (two feedthrough units feeding each
other), the first remaining unit in declaration order steps with the inputs it
takes from the cycle held from the previous step (:attr:`Order.held` names them).
Jacobi: every unit steps from the outputs of t.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from . import kinds
from .foreign import CONTROLLER_ROLES, controller_inputs
from .kinds.hull import HULL_MOTIONS
from .sections import ScenarioError

#: the kind of a unit that is an FMU file the user brings (``fmu:`` without ``kind:``)
FOREIGN = "fmu"


@dataclass(frozen=True)
class Connection:
    """An output of one unit into an input of another (output and input None: every output of the source
    named like an input of the target, expanded against their interfaces)."""

    source: str
    output: str | None
    target: str
    input: str | None

    def __str__(self):
        if self.output is None:
            return f"{self.source} -> {self.target}"
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


@dataclass
class Unit:
    """One unit of a system: a built-in ``kind`` or an ``fmu`` file, its parameter values, and for an FMU
    a mapping ``variables`` of names used in the system (roles) to the FMU's own variable names."""

    name: str
    kind: str  # a registered unit kind (orchestrator/kinds), FOREIGN for an FMU file
    fmu: str | None = None
    parameters: dict = field(default_factory=dict)
    variables: dict = field(default_factory=dict)
    role: str | None = None  # what a foreign FMU stands in for (hull, wing, controller), if anything
    section: object = None  # the unit's own section of its kind (None: the scenario's; see UnitKind.section_of)
    from_file: bool = False  # read from a system structure file: the scenario's sea overrides its values
    step: float | None = None  # its communication step [s], a whole multiple of the run's (None: the run's)

    @property
    def acts_as(self):
        """The kind whose place the unit takes in the ship (a foreign FMU's role)."""
        return kinds.kind_of(self).acts_as(self)


@dataclass
class System:
    units: dict  # name -> Unit, in declaration order
    connections: list  # Connection, in declaration order
    source: str = "system"  # where it was written (for error messages)
    step: float | None = None  # what a system structure file says (OSP's BaseStepSize, SSP's stop time)
    stop: float | None = None

    def without_wings(self):
        """The same system with its wings and controllers (built-in, or FMUs in those roles) left out:
        the bare hull in the same sea, for the comparison run."""
        gone = {n for n, u in self.units.items() if kinds.role_of(u).foil or kinds.role_of(u).drives_foils}
        return System({n: u for n, u in self.units.items() if n not in gone},
                      [c for c in self.connections if c.source not in gone and c.target not in gone], self.source,
                      self.step, self.stop)

    def wing_of(self, controller, connections):
        """The wing unit a controller drives (None if it drives none), from the checked connections: directly,
        or through units that are part of what drives the foil (an actuator between them)."""
        seen, todo = {controller}, [controller]
        while todo:
            source = todo.pop(0)
            for c in connections:
                if c.source != source or c.target in seen:
                    continue
                role = kinds.role_of(self.units[c.target])
                if role.foil:
                    return c.target
                if role.drives_foils:
                    seen.add(c.target)
                    todo.append(c.target)
        return None

    def as_data(self) -> dict:
        """The system as a scenario's ``system:`` section (units and explicit connections): the ship template
        written out, to be changed (a sensor or an actuator inserted) and run as a scenario's own system."""
        units = {}
        for name, u in self.units.items():
            if u.fmu is not None and u.kind == FOREIGN:
                entry = {"fmu": str(u.fmu), "variables": dict(u.variables), "parameters": dict(u.parameters)}
                if u.role:
                    entry["role"] = u.role
            else:
                entry = {"kind": u.kind, "parameters": dict(u.parameters)}
                key = kinds.kind_of(u).section_key
                if u.section is not None and key:
                    entry[key] = u.section.model_dump(mode="json")
            units[name] = entry
            if u.step is not None:  # its own communication step
                entry["step"] = u.step
        return {"units": units, "connections": [str(c) for c in self.connections]}


_ENDPOINT = r"([A-Za-z_][\w]*)(?:\.([A-Za-z_][\w.\[\]]*))?"
_CONNECTION = re.compile(rf"^\s*{_ENDPOINT}\s*(?:->|→)\s*{_ENDPOINT}\s*$")


def parse_connection(text, where):
    """``'a.x -> b.y'`` -> (a, x, b, y); ``'a -> b'`` (every output of a named as an input of b) -> (a, None, b, None)."""
    m = _CONNECTION.match(str(text))
    if m is None:
        raise ScenarioError(f"{where}: connection {text!r}: expected 'unit.output -> unit.input' "
                            "(or 'unit -> unit' for every output named like an input)")
    a, va, b, vb = m.groups()
    if (va is None) != (vb is None):
        raise ScenarioError(f"{where}: connection {text!r}: name a variable at both ends or at neither")
    return a, va, b, vb


def expand_connections(system: System, interfaces: dict):
    """Check every connection against the units' interfaces ({unit: {role name: Variable}}) and expand the
    ``a -> b`` shorthand.  Errors name the connection and what was expected."""
    out = []
    where = f"{system.source}: key 'system.connections'"
    for conn in system.connections:
        a, va, b, vb = conn.source, conn.output, conn.target, conn.input
        shown = str(conn)
        for name in (a, b):
            if name not in system.units:
                raise ScenarioError(f"{where}: connection {shown!r}: no unit {name!r}; expected one of "
                                    f"{', '.join(system.units)}")
        if a == b:
            raise ScenarioError(f"{where}: connection {shown!r}: a unit connected to itself")
        if va is None:
            pairs = [(n, n) for n, v in interfaces[a].items() if v.causality == "output"
                     and n in interfaces[b] and interfaces[b][n].causality == "input"]
            if not pairs:
                raise ScenarioError(f"{where}: connection {shown!r}: no output of {a!r} is named like an input "
                                    f"of {b!r}; expected at least one")
        else:
            pairs = [(va, vb)]
        for x, y in pairs:
            out.append(check_connection(Connection(a, x, b, y), interfaces, where))
    seen = set()
    for c in out:
        if (c.source, c.output, c.target, c.input) in seen:
            raise ScenarioError(f"{system.source}: key 'system.connections': connection '{c}' is given twice")
        seen.add((c.source, c.output, c.target, c.input))
    return out


def check_connection(c: Connection, interfaces, where):
    def variable(unit, name, causality):
        v = interfaces[unit].get(name)
        if v is None:
            names = sorted(n for n, x in interfaces[unit].items() if x.causality == causality)
            raise ScenarioError(f"{where}: connection '{c}': unit {unit!r} has no variable {name!r}; expected "
                                f"one of its {causality}s: {', '.join(names)}")
        if v.causality != causality:
            raise ScenarioError(f"{where}: connection '{c}': {unit}.{name} is an {v.causality}; expected an "
                                f"{causality} ({'output -> input' })")
        if v.type != "Real":
            raise ScenarioError(f"{where}: connection '{c}': {unit}.{name} is {v.type}; expected Real")
        return v

    out, inp = variable(c.source, c.output, "output"), variable(c.target, c.input, "input")
    if out.unit and inp.unit and out.unit != inp.unit:
        raise ScenarioError(f"{where}: connection '{c}': unit mismatch, {c.source}.{c.output} is in "
                            f"{out.unit!r} and {c.target}.{c.input} in {inp.unit!r}; expected the same unit")
    return c


@dataclass
class Order:
    units: list  # unit names in Gauss-Seidel order
    held: list  # connections whose values a unit takes from the previous step (cycles broken)


def step_order(system: System, connections, feedthrough: dict) -> Order:
    """Gauss-Seidel order from the connections and each unit's direct feedthrough (see the module's doc)."""
    names = list(system.units)
    needs = {n: set() for n in names}  # unit -> units it must step after
    for c in connections:
        if feedthrough[c.target]:
            needs[c.target].add(c.source)
    order, held = [], []
    remaining = list(names)
    while remaining:
        ready = [n for n in remaining if not (needs[n] & set(remaining))]
        if ready:
            pick = ready[0]
        else:  # a cycle of feedthrough units: the first declared unit on it holds its inputs from the cycle
            pick = next(n for n in remaining if _on_cycle(n, needs, set(remaining)))
            held += [c for c in connections if c.target == pick and c.source in remaining]
        order.append(pick)
        remaining.remove(pick)
    # inputs from units later in the order are held too (the hull's forces, today)
    position = {n: i for i, n in enumerate(order)}
    held += [c for c in connections if position[c.source] > position[c.target] and c not in held]
    return Order(order, held)


def _on_cycle(unit, needs, within):
    seen, stack = set(), [m for m in needs[unit] if m in within]
    while stack:
        m = stack.pop()
        if m == unit:
            return True
        if m not in seen:
            seen.add(m)
            stack += [x for x in needs[m] if x in within]
    return False


def ship_system(scenario, source="scenario") -> System:
    """The built-in template: hull -> controller -> wing, the wing's forces back to the hull (or the bare
    hull when the wing is off).  A controller FMU (``controller.fmu``) takes the controller's place."""
    units = {"hull": Unit("hull", "hull")}
    conns = []
    if not scenario.wing.enabled:
        return with_propulsion(scenario, System(units, conns, source))
    fmu = scenario.controller.fmu
    if fmu is None:
        units["controller"] = Unit("controller", "controller")
        measured = CONTROLLER_ROLES[:4]  # the speed is a constant: a parameter (the input's value)
    else:
        units["controller"] = Unit("controller", FOREIGN, fmu=fmu.path, parameters=dict(fmu.parameters),
                                   variables=dict(fmu.variables), role="controller")
        measured = [r for r in controller_inputs(fmu) if r != "speed"]
    units["wing"] = Unit("wing", "wing")
    conns += [Connection("wing" if r == "wing_vertical_velocity" else "hull", r, "controller", r) for r in measured]
    conns += [Connection("hull", v, "wing", v) for v in HULL_MOTIONS]
    conns += [Connection("controller", "theta", "wing", "theta"),
              Connection("wing", "heave_force", "hull", "external_heave_force"),
              Connection("wing", "pitch_moment", "hull", "external_pitch_moment")]
    return with_propulsion(scenario, System(units, conns, source))


#: the ship's propulsion in the template: (unit, kind), and the connections among them and to the hull
PROPULSION_UNITS = (("surge", "surge"), ("machinery", "machinery"), ("propeller", "propeller"),
                    ("propulsion_controller", "propulsion_controller"))
PROPULSION_CONNECTIONS = ("hull.heave -> propeller.heave", "hull.pitch -> propeller.pitch",
                          "machinery.shaft_speed -> propeller.shaft_speed",
                          "surge.ship_speed -> propeller.ship_speed",
                          "propeller.propeller_torque -> machinery.propeller_torque",
                          "propeller.propeller_torque_coefficient -> machinery.propeller_torque_coefficient",
                          "propeller.propeller_thrust -> surge.propeller_thrust",
                          "propulsion_controller.shaft_speed_setpoint -> machinery.shaft_speed_setpoint",
                          "machinery.brake_power -> propulsion_controller.brake_power",
                          "surge.ship_speed -> propulsion_controller.ship_speed")


def with_propulsion(scenario, system: System) -> System:
    """The system with the ship's propulsion when the scenario's ``propulsion.mode`` asks for it (surge,
    machinery, propeller, operating mode; every foil's thrust into the surge), else the system as it is."""
    section = getattr(scenario, "propulsion", None)
    if section is None or section.mode is None:
        return system
    for name, kind in PROPULSION_UNITS:
        system.units[name] = Unit(name, kind, step=section.step)
    for text in PROPULSION_CONNECTIONS:
        system.connections.append(Connection(*parse_connection(text, system.source)))
    for name, unit in list(system.units.items()):
        # the ship's speed, not the nominal constant: the foil's inflow, the pitch law's speed
        if kinds.role_of(unit).foil:
            system.connections.append(Connection(name, "thrust", "surge", "foil_thrust"))
            if "ship_speed" in kinds.kind_of(unit).inputs:
                system.connections.append(Connection("surge", "ship_speed", name, "ship_speed"))
        if unit.kind == "controller":
            system.connections.append(Connection("surge", "ship_speed", name, "measured_speed"))
    return system
