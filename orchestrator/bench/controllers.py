"""The controller under test and the laws it is compared with: what each puts into a case's scenario.

CONTROLLER on the command line is a built-in law's name (``paper``, ``state_feedback``), a controller FMU file
(its variables mapped by name: ``theta`` and any of the roles in :data:`~..foreign.CONTROLLER_ROLES`), or a
YAML file with a ``controller:`` section exactly as a scenario takes it (a law with its keys, or ``fmu:`` with
``path``, ``variables`` and ``parameters``; a relative path is taken from the YAML file's folder).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from pydantic import ValidationError

from ..scenario import ScenarioError, load_yaml
from .battery import BatteryError

BUILT_IN = ("paper", "state_feedback")
#: what the vertical foil's controller measures (kind foil_controller's inputs)
VERTICAL_FOIL_INPUTS = ("roll", "sway_velocity", "roll_velocity", "yaw_velocity")


class ControllerError(BatteryError):
    """A bad controller (exit 2)."""


class Controller:
    """label: how the report names it; law: its ``controller:`` section as a dict (a built-in law's keys, or
    ``fmu``)."""

    def __init__(self, label, section: dict, source: str):
        self.label, self._section, self.source = label, section, source
        self.fmu = section.get("fmu")

    @property
    def is_fmu(self):
        return self.fmu is not None

    def section(self) -> Optional[dict]:
        """The bow wing's ``controller:`` section, or None (:meth:`skips` says why)."""
        if not self.is_fmu and self._section.get("law") in ("anti_roll", "anti_roll_lqr"):
            return None
        return dict(self._section)

    def vertical_foil_unit(self) -> Optional[dict]:
        """The system unit in the place of the vertical foil's controller, or None."""
        if self.is_fmu:
            from .. import foreign

            md = foreign.model_description(self.fmu["path"], f"controller FMU {self.fmu['path']!r}")
            names = {v.name for v in md.modelVariables if v.causality == "input"}
            mapped = {self.fmu.get("variables", {}).get(r, r) for r in VERTICAL_FOIL_INPUTS}
            if not names & mapped:
                return None
            unit = {"fmu": self.fmu["path"], "role": "foil_controller"}
            if self.fmu.get("variables"):
                unit["variables"] = dict(self.fmu["variables"])
            if self.fmu.get("parameters"):
                unit["parameters"] = dict(self.fmu["parameters"])
            return unit
        law = self._section.get("law", "paper")
        if law == "state_feedback":
            return None
        return {"kind": "foil_controller", "controller": dict(self._section)}

    def skips(self, kind):
        """Why the controller takes no part in a group of this kind (None: it does)."""
        if kind == "oblique" and self.vertical_foil_unit() is None:
            if self.is_fmu:
                return (f"{self.label} reads none of the vertical foil's inputs ({', '.join(VERTICAL_FOIL_INPUTS)}): "
                        "it drives the bow wing only")
            return f"{self.label}: the {self._section.get('law')} law is the bow wing's (heave and pitch feedback)"
        if kind != "oblique" and self.section() is None:
            return f"{self.label}: the {self._section.get('law')} law is the vertical foil's"
        return None


def _check_section(section, source):
    from ..kinds.controller import ControllerSection

    try:
        ControllerSection.model_validate(section)
    except ValidationError as err:
        lines = []
        for e in err.errors():
            key = ".".join(["controller", *map(str, e["loc"])])
            value = e.get("input")
            shown = "" if isinstance(value, dict) else f" = {value!r}"
            if e["type"] == "extra_forbidden":
                lines.append(f"{source}: unknown key '{key}'")
            else:
                lines.append(f"{source}: key '{key}'{shown}: {e['msg'].removeprefix('Value error, ')}")
        raise ControllerError("\n".join(lines)) from None
    if section.get("fmu") is not None:
        from .. import foreign
        from ..kinds.controller import ControllerFMU

        try:
            foreign.controller_inputs(ControllerFMU.model_validate(section["fmu"]))
        except ScenarioError as err:
            raise ControllerError(f"{source}: {err}") from None


def controller_from_arg(arg: str) -> Controller:
    """The controller named on the command line; a bad one raises :class:`ControllerError` in one line."""
    if arg in BUILT_IN:
        section = {"law": arg}
        if arg == "paper":
            section["feathering"] = 0.5
        return Controller(arg, section, f"the built-in {arg.replace('_', ' ')} law")
    path = Path(arg)
    if path.suffix == ".fmu":
        if not path.is_file():
            raise ControllerError(f"CONTROLLER {arg!r}: file not found; expected a controller FMU")
        section = {"fmu": {"path": str(path.resolve())}}
        _check_section(section, arg)
        return Controller(path.stem, section, str(path))
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ControllerError(f"CONTROLLER {arg!r}: file not found; expected a YAML file with a controller: "
                                  "section")
        data = load_yaml(path.read_text(), str(path))
        if not isinstance(data, dict) or not isinstance(data.get("controller"), dict):
            raise ControllerError(f"{arg}: key 'controller': expected a mapping (a law with its keys, or fmu: with "
                                  "path, variables, parameters)")
        unknown = set(data) - {"controller", "name", "description"}
        if unknown:
            raise ControllerError(f"{arg}: unknown keys {sorted(unknown)}; expected controller (and name, "
                                  "description)")
        section = dict(data["controller"])
        if isinstance(section.get("fmu"), dict):
            fmu = dict(section["fmu"])
            p = fmu.get("path")
            if isinstance(p, str) and not Path(p).is_absolute():
                fmu["path"] = str((path.parent / p).resolve())
            section["fmu"] = fmu
        _check_section(section, arg)
        return Controller(str(data.get("name") or path.stem), section, arg)
    raise ControllerError(f"CONTROLLER {arg!r}: expected {', '.join(BUILT_IN)}, a controller FMU (.fmu) or a YAML "
                          "file (.yaml) with a controller: section")
