"""The controller's sensors between the ship and the controller (Sensor.fmu): noise, bias, delay, faults.

Its section is ``sensor:``.  :func:`insert_sensor` puts one into a scenario's system: every measurement a
unit that drives a foil (a controller) takes from the ship or from a foil goes through it.
"""

from __future__ import annotations

import copy
from typing import Optional

from pydantic import Field, field_validator, model_validator

from flapfoil.fmus.build import UNITS
from flapfoil.models.sensors import CHANNEL_NAMES

from ..sections import ScenarioError, Section
from . import UnitKind

#: the FMU's seed of the noise when the section gives none: the sea's seed plus this (another stream than
#: the sea's phases, and the same noise for every controller tested on the same sea)
SEED_OFFSET = 1


class ChannelFault(Section):
    signal: str = Field(description="the channel: " + ", ".join(CHANNEL_NAMES))
    from_s: float = Field(ge=0, description="the time it fails [s]")

    @field_validator("signal")
    @classmethod
    def _a_channel(cls, v):
        if v not in CHANNEL_NAMES:
            raise ValueError(f"signal {v!r}: expected one of {', '.join(CHANNEL_NAMES)}")
        return v


class SensorSection(Section):
    """The sensors' errors (``sensor:``), per signal in the signal's unit (m, rad, m/s, rad/s)."""

    noise_std: dict[str, float] = Field(default_factory=dict, description="signal -> standard deviation of its "
                                        "noise")
    noise_correlation_time: dict[str, float] = Field(default_factory=dict, description="signal -> correlation time "
                                                     "of its noise [s] (absent or 0: white)")
    bias: dict[str, float] = Field(default_factory=dict, description="signal -> constant offset")
    delay_steps: int = Field(default=0, ge=0, le=10000, description="readings are the true values of this many "
                             "macro steps before")
    dropout: Optional[ChannelFault] = Field(default=None, description="a channel that reads 0 from a time on")
    stuck: Optional[ChannelFault] = Field(default=None, description="a channel that holds its reading from a "
                                          "time on")
    seed: Optional[int] = Field(default=None, ge=0, le=2**31 - 1, description="seed of the noise (default: the "
                                f"sea's seed + {SEED_OFFSET})")

    @model_validator(mode="after")
    def _channels_and_values(self):
        for key in ("noise_std", "noise_correlation_time", "bias"):
            for signal, value in getattr(self, key).items():
                if signal not in CHANNEL_NAMES:
                    raise ValueError(f"{key}: signal {signal!r}: expected one of {', '.join(CHANNEL_NAMES)}")
                if key != "bias" and value < 0:
                    raise ValueError(f"{key}.{signal} = {value}: expected a value >= 0")
        return self


class Sensor(UnitKind):
    name = "sensor"
    section_key, section = "sensor", SensorSection
    fmu_spec = UNITS["sensor"]
    inputs = CHANNEL_NAMES
    outputs = tuple(f"measured_{n}" for n in CHANNEL_NAMES)
    # part of the loop that drives the foils: left out with them in the run without the foils
    drives_foils = True
    description = "the controller's sensors: white or coloured noise, bias, delay, a dropped or stuck channel"
    osp_groups = tuple(("Generic", f"{n}_channel", [n, f"measured_{n}"]) for n in CHANNEL_NAMES)

    def parameters(self, unit, sim, system, interface, connections):
        s = self.section_of(unit, sim.scenario)
        params = {"delay_steps": s.delay_steps,
                  "seed": s.seed if s.seed is not None else (sim.scenario.sea.seed + SEED_OFFSET) % 2**31}
        for signal, value in s.noise_std.items():
            params[f"{signal}_noise_std"] = value
        for signal, value in s.noise_correlation_time.items():
            params[f"{signal}_correlation_time"] = value
        for signal, value in s.bias.items():
            params[f"{signal}_bias"] = value
        for key in ("dropout", "stuck"):
            fault = getattr(s, key)
            if fault is not None:
                params.update({f"{key}_channel": CHANNEL_NAMES.index(fault.signal), f"{key}_from": fault.from_s})
        return params

    def describe(self, name, unit, scenario):
        s = self.section_of(unit, scenario)
        parts = [f"noise on {', '.join(s.noise_std)}" if s.noise_std else "",
                 f"bias on {', '.join(s.bias)}" if s.bias else "",
                 f"delay {s.delay_steps} steps" if s.delay_steps else "",
                 f"{s.dropout.signal} dropped at {s.dropout.from_s:g} s" if s.dropout else "",
                 f"{s.stuck.signal} stuck at {s.stuck.from_s:g} s" if s.stuck else ""]
        return f"{name} (sensor: {'; '.join(p for p in parts if p) or 'ideal'})"


def _explicit(connection, units, source):
    """A connection as [(source, output, target, input)]: 'a -> b' expanded by the kinds' declared ports."""
    from flapfoil.orchestrator import kinds
    from flapfoil.orchestrator.system import parse_connection

    a, out, b, inp = parse_connection(connection, source)
    if out is not None:
        return [(a, out, b, inp)]
    ka, kb = (kinds.get(units[n]["kind"]) if "kind" in units[n] else None for n in (a, b))
    if ka is None or kb is None or not ka.outputs or not kb.inputs:
        raise ScenarioError(f"{source}: connection {connection!r}: a unit without declared ports (an FMU) is in it; "
                            "expected its variables written out ('unit.output -> unit.input') to insert a sensor "
                            "or an actuator")
    return [(a, v, b, v) for v in ka.outputs if v in kb.inputs]


def system_data(data, source="scenario"):
    """(a copy of the scenario dict, its ``system:`` as data): the ship template written out when it has none,
    every connection explicit."""
    from flapfoil.orchestrator.master import scenario_system
    from flapfoil.orchestrator.scenario import scenario_from_dict

    data = copy.deepcopy(data)
    if not data.get("system"):
        data["system"] = scenario_system(scenario_from_dict(data, source), source).as_data()
    system = data["system"]
    if system.get("file"):
        raise ScenarioError(f"{source}: key 'system.file': a system structure file's units are its own; expected "
                            "units and connections to insert a sensor or an actuator into")
    units = system["units"]
    system["connections"] = [f"{a}.{out} -> {b}.{inp}" for text in system.get("connections", [])
                             for a, out, b, inp in _explicit(text, units, source)]
    return data, system


def _role(entry):
    """The kind whose place a ``system.units`` entry takes in the ship (kinds.role_of of it)."""
    from flapfoil.orchestrator import kinds

    return kinds.role_of(_AsUnit(entry))


class _AsUnit:
    """A unit entry of a system section, as kinds.role_of reads a unit."""

    def __init__(self, entry):
        self.role = entry.get("role")
        self.kind = entry.get("kind", "fmu")


def _unique(name, units):
    n, i = name, 2
    while n in units:
        n, i = f"{name}_{i}", i + 1
    return n


def insert_sensor(data: dict, section: dict, name: str = "sensor", source: str = "scenario") -> dict:
    """The scenario dict with a sensor unit (``section`` its ``sensor:`` section) between what a controller
    measures and the controller: every connection of a channel's signal from a unit that does not drive a foil
    (the hull, a foil) into one that does (a controller) goes through it.  The system's other units and
    connections are kept."""
    from flapfoil.orchestrator.system import parse_connection

    data, system = system_data(data, source)
    units = system["units"]
    rerouted, feeds, kept = [], {}, []
    for a, out, b, inp in (parse_connection(text, source) for text in system["connections"]):
        into_controller = _role(units[b]).drives_foils and not _role(units[a]).drives_foils
        if into_controller and inp in CHANNEL_NAMES and out == inp:
            if feeds.setdefault(inp, (a, out)) != (a, out):
                raise ScenarioError(f"{source}: signal {inp!r} reaches the controllers from {feeds[inp][0]!r} and "
                                    f"{a!r}: one sensor has one channel of it; expected one source")
            rerouted.append((b, inp))
        else:
            kept.append((a, out, b, inp))
    if not rerouted:
        raise ScenarioError(f"{source}: no unit driving a foil measures any of {', '.join(CHANNEL_NAMES)}: no "
                            "connection to put a sensor in")
    name = _unique(name, units)
    units[name] = {"kind": "sensor", "sensor": dict(section)}
    kept += [(a, out, name, inp) for inp, (a, out) in feeds.items()]
    kept += [(name, f"measured_{inp}", b, inp) for b, inp in rerouted]
    system["connections"] = [f"{a}.{out} -> {b}.{inp}" for a, out, b, inp in kept]
    return data
