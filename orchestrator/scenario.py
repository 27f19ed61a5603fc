"""Scenario files: the YAML a user writes, its schema (pydantic), ``extends:`` and ``--set``.

Keys are SI unless their name says otherwise (``speed_kn``, ``*_deg``).
A scenario may ``extends: other.yaml`` (a path relative to the file) and
override any key; ``--set section.key=value`` overrides after that.
YAML is loaded with ``yaml.safe_load`` (no object construction).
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
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from flapfoil.models.constants import KNOT


class ScenarioError(ValueError):
    """A scenario the user wrote is wrong: the message names the file, the key, the value and what was expected."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Ship(_Section):
    hull: str = "paper_ship"
    speed_kn: Optional[float] = Field(default=None, gt=0, description="forward speed [kn]")
    speed_mps: Optional[float] = Field(default=None, gt=0, description="forward speed [m/s]")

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


class Sea(_Section):
    kind: Literal["irregular", "regular", "calm"] = "irregular"
    spectrum: Literal["jonswap", "pierson-moskowitz"] = "jonswap"
    hs: float = Field(default=5.0, gt=0, le=30, description="significant wave height [m]")
    tp: float = Field(default=11.0, gt=0, le=40, description="peak period [s]")
    gamma: float = Field(default=3.3, ge=1, le=10)
    components: int = Field(default=200, ge=1, le=5000)
    seed: int = Field(default=1, ge=0)
    ramp: float = Field(default=20.0, ge=0, description="cosine ramp of the wave forcing [s]")
    omega_min_factor: float = Field(default=0.5, gt=0, lt=1)
    omega_max_factor: float = Field(default=5.0, gt=1, le=20)
    height: float = Field(default=1.0, gt=0, le=30, description="regular wave height [m]")
    wavelength_over_length: float = Field(default=1.0, gt=0, le=50, description="regular wave lambda / L")


class Wing(_Section):
    enabled: bool = True
    span: float = Field(default=6.0, gt=0)
    root_chord: float = Field(default=1.0, gt=0)
    tip_chord: float = Field(default=0.5, gt=0)
    sweep_deg: float = Field(default=9.4, gt=-60, lt=60)
    pivot_fraction: float = Field(default=1.0 / 3.0, ge=0, le=1)
    x_position: float = Field(default=15.0, description="pivot x from midship, forward + [m]")
    depth: float = Field(default=7.0, gt=0, description="pivot depth below the calm waterline [m]")
    lift_model: Literal["linear", "naca0012_static"] = "linear"
    unsteady: bool = False
    chi: float = Field(default=1.0, gt=0, le=2)
    include_thrust_moment: bool = True


class ControllerFMU(_Section):
    path: str
    variables: dict[str, str] = Field(default_factory=dict,
                                      description="role -> variable name in the FMU (theta is required)")
    parameters: dict[str, float | int | str | bool] = Field(default_factory=dict)


class Controller(_Section):
    law: Literal["paper", "state_feedback"] = "paper"
    feathering: float = Field(default=0.5, ge=0, le=1, description="w of the paper's law")
    gains: Optional[list[float]] = Field(default=None, description="state feedback K on heave, pitch, rates")
    motion_weight: list[float] = Field(default=[1.0, 100.0], description="LQR weights on heave, pitch")
    theta_weight: float = Field(default=1.0, gt=0, description="LQR weight on theta")
    theta_max_deg: float = Field(default=20.0, gt=0, le=90)
    theta_rate_max_deg: float = Field(default=60.0, gt=0)
    fmu: Optional[ControllerFMU] = None

    @field_validator("gains")
    @classmethod
    def _four_gains(cls, v):
        if v is not None and len(v) != 4:
            raise ValueError(f"expected 4 gains (heave, pitch, heave rate, pitch rate), got {len(v)}")
        return v

    @field_validator("motion_weight")
    @classmethod
    def _two_weights(cls, v):
        if len(v) != 2 or any(w < 0 for w in v):
            raise ValueError("expected two weights >= 0 (heave, pitch)")
        return v


class Simulation(_Section):
    duration: float = Field(default=10800.0, gt=0, le=1e7, description="simulated time [s]")
    step: float = Field(default=0.05, gt=0, description="macro step [s]")
    output_interval: float = Field(default=0.5, gt=0, description="recording interval [s]")
    algorithm: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"
    compare_without_wing: bool = Field(default=True, description="also run the bare hull for the plots")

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


class Seakeeping(_Section):
    """Where the seakeeping criteria are evaluated (models/seakeeping_criteria.py)."""

    bridge_x: float = Field(default=0.0, description="bridge position from midship, forward + [m]")
    freeboard_fp: Optional[float] = Field(default=None, gt=0, description="freeboard at the forward perpendicular "
                                          "[m]; default: the minimum bow height of the 1966 Load Line Convention")


class Output(_Section):
    directory: Optional[str] = None
    plots: bool = True


class Scenario(_Section):
    name: str = "scenario"
    description: str = ""
    ship: Ship = Field(default_factory=Ship)
    sea: Sea = Field(default_factory=Sea)
    wing: Wing = Field(default_factory=Wing)
    controller: Controller = Field(default_factory=Controller)
    simulation: Simulation = Field(default_factory=Simulation)
    seakeeping: Seakeeping = Field(default_factory=Seakeeping)
    output: Output = Field(default_factory=Output)

    def digest(self) -> str:
        """Hash of what determines the numbers (not the name, description or output folder)."""
        content = self.model_dump(mode="json", exclude={"name", "description", "output"})
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:12]

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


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
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        where = ""
        mark = getattr(err, "problem_mark", None)
        if mark is not None:
            where = f" line {mark.line + 1}, column {mark.column + 1}"
        raise ScenarioError(f"{path}{where}: not valid YAML ({getattr(err, 'problem', err)})") from None
    if data is None:
        data = {}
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


def _explain(err: ValidationError, source: str, path: Optional[Path]) -> str:
    lines = []
    for e in err.errors():
        loc = tuple(str(p) for p in e["loc"])
        key = ".".join(loc) or "(top level)"
        where = ""
        if path is not None:
            line = _line_of(path, loc)
            if line:
                where = f" line {line}"
        value = e.get("input")
        if e["type"] == "extra_forbidden":
            near = difflib.get_close_matches(loc[-1], _known_keys(Scenario, loc), n=1)
            hint = f"; did you mean '{'.'.join(loc[:-1] + (near[0],))}'?" if near else ""
            lines.append(f"{source}{where}: unknown key '{key}'{hint}")
        else:
            shown = "" if isinstance(value, dict) else f" = {value!r}"
            lines.append(f"{source}{where}: key '{key}'{shown}: {e['msg']}")
    return "\n".join(lines)


def load_scenario(path, overrides=()) -> Scenario:
    """Read, merge (``extends``), override (``--set``) and validate a scenario file."""
    path = Path(path)
    data = _read_yaml(path)
    for item in overrides:
        key, value = _parse_set(item)
        _apply_set(data, key, value)
    data.setdefault("name", path.stem)
    return scenario_from_dict(data, str(path), path)


def _resolve_files(data: dict, folder: Path):
    """File paths written in a scenario file (a hull database, a controller FMU) are relative to that
    file's folder (also through ``extends``); one that exists only relative to the working directory is
    kept as given, as are paths from ``--set``."""
    def resolve(section, key):
        value = section.get(key) if isinstance(section, dict) else None
        if isinstance(value, str) and Path(value).suffix and not Path(value).is_absolute() \
                and (folder / value).exists():
            section[key] = str((folder / value).resolve())

    ship, controller = data.get("ship"), data.get("controller")
    resolve(ship, "hull")
    resolve(controller.get("fmu") if isinstance(controller, dict) else None, "path")


def scenario_from_dict(data: dict, source="scenario", path=None) -> Scenario:
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(_explain(err, source, path)) from None
    return scenario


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
    speeds = db.speeds
    if min(abs(speeds - U)) > 1e-3:
        raise ScenarioError(
            f"{source}: key 'ship.speed_kn' = {U / KNOT:.4g} kn ({U:.4g} m/s): not a speed of the hull's database; "
            f"expected one of {', '.join(f'{u / KNOT:.2f}' for u in speeds)} kn")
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
        we = w_top + w_top**2 / 9.81 * U
        te = 2 * math.pi / we
        if scenario.simulation.step > te / 10:
            raise ScenarioError(
                f"{source}: key 'simulation.step' = {scenario.simulation.step} s: expected at most a tenth of the "
                f"shortest encounter period ({te:.3f} s), i.e. step <= {te / 10:.4f} s")
    wing = scenario.wing
    if wing.enabled:
        if wing.tip_chord > wing.root_chord:
            raise ScenarioError(f"{source}: key 'wing.tip_chord' = {wing.tip_chord}: expected <= wing.root_chord "
                                f"= {wing.root_chord}")
        if wing.depth <= T:
            raise ScenarioError(f"{source}: key 'wing.depth' = {wing.depth} m: the wing would be above the keel "
                                f"(draught {T} m); expected depth > {T} m")
        if wing.depth > 0.5 * L:
            raise ScenarioError(f"{source}: key 'wing.depth' = {wing.depth} m: deeper than half the ship length "
                                f"({0.5 * L} m) is not a bow wing; expected depth <= {0.5 * L} m")
        if abs(wing.x_position) > 0.75 * L:
            raise ScenarioError(f"{source}: key 'wing.x_position' = {wing.x_position} m: expected within "
                                f"{0.75 * L} m of midship")
    return db
