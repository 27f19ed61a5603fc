"""The controller alone: its FMI interface checked, and its frequency response under prescribed sinusoidal
inputs (gain and phase of theta per input against frequency), beside the built-in laws'.

The FMU is stepped as the master steps a controller (inputs for t + h set, then fmi2DoStep(t, h), then theta
for t + h read), one input at a time, the others at 0, with an amplitude small enough that neither the angle
nor the rate limit is reached; gain and phase at each frequency are the least-squares fit of theta after
``SETTLE`` periods over ``FIT`` periods.  The responses are python-control frequency response data.
"""

from __future__ import annotations

import math
import shutil
import tempfile

import numpy as np

from ..scenario import ScenarioError
from .battery import BatteryError, _deep_merge

#: role -> (unit it is measured in, amplitude of the prescribed sine)
INPUTS = {"heave": ("m", 0.1), "pitch": ("rad", 0.005), "heave_velocity": ("m/s", 0.1),
          "pitch_velocity": ("rad/s", 0.005), "wing_vertical_velocity": ("m/s", 0.1),
          "roll": ("rad", 0.005), "sway_velocity": ("m/s", 0.05), "roll_velocity": ("rad/s", 0.005),
          "yaw_velocity": ("rad/s", 0.002)}
#: encounter frequencies of the analysis [rad/s]: the battery's regular waves span the same range
FREQUENCIES = np.geomspace(0.3, 4.0, 10)
SETTLE, FIT = 2, 2
STEP = 0.05
#: an input whose gain stays below this at every frequency [rad per unit] is not read
READ_THRESHOLD = 1e-9


class ResponseError(BatteryError):
    pass


def _base_scenario(battery, section):
    from ..scenario import scenario_from_dict

    data = _deep_merge(dict(battery.base), {"wing": battery.wing})
    data["controller"] = section
    data["name"] = "controller_response"
    return scenario_from_dict(data, f"{battery._path}: base")


def _fmu_and_parameters(controller, battery):
    """(fmu path, unzipped folder, folder to remove or None, parameters, {role: FMU variable}, ship speed)."""
    from ..scenario import check_against_hull

    section = controller.section()
    if section is None:
        return None
    scenario = _base_scenario(battery, section)
    if controller.is_fmu:
        from fmpy import extract

        path = controller.fmu["path"]
        tmp = tempfile.mkdtemp(prefix="flapfoil-response-")
        unzipped = extract(path, unzipdir=tmp)
        mapping = dict(controller.fmu.get("variables") or {})
        return path, unzipped, tmp, dict(controller.fmu.get("parameters") or {}), mapping, scenario.ship.speed
    from ..fmu_cache import ensure_fmu
    from ..kinds.controller import controller_parameters
    from ..master import CoSimulation

    sim = CoSimulation(scenario, check_against_hull(scenario))
    fmu, unzipped = ensure_fmu("controller")
    return fmu, unzipped, None, controller_parameters(sim), {}, scenario.ship.speed


def check_interface(md, mapping, label):
    """Rows (role, FMU variable, causality, type, unit, start, expected unit, note) of the controller's
    interface; a role mapped to a variable the FMU lacks raises (one line)."""
    from .. import foreign

    foreign.check_mapping(md, mapping, label)
    variables = {v.name: v for v in md.modelVariables}
    rows = []
    for role, (unit, _) in {"theta": ("rad", None), **INPUTS, "speed": ("m/s", None)}.items():
        name = mapping.get(role, role)
        v = variables.get(name)
        if v is None:
            continue
        notes = []
        want = "output" if role == "theta" else ("input", "parameter")
        if v.causality not in (want if isinstance(want, tuple) else (want,)):
            notes.append(f"a {v.causality}, expected {' or '.join(want) if isinstance(want, tuple) else want}")
        if v.unit is not None and v.unit != unit:
            notes.append(f"unit {v.unit!r}, the system's is {unit!r}")
        if v.causality == "input" and v.start is None:
            notes.append("no start value (FMI 2.0 asks one of every input)")
        rows.append({"role": role, "variable": name, "causality": v.causality, "type": v.type, "unit": v.unit,
                     "start": v.start, "expected_unit": unit, "note": "; ".join(notes)})
    if not any(r["role"] == "theta" and r["causality"] == "output" for r in rows):
        raise ResponseError(f"{label}: no Real output {mapping.get('theta', 'theta')!r} (role theta); expected the "
                            "wing's self-pitch command, rad, nose up +")
    return rows


def frequency_response(controller, battery):
    """{"interface": rows, "roles": {role: {"omega", "gain", "phase_deg", "reads"}}, "frd": {role: FRD}} of one
    controller (None when it drives the vertical foil only)."""
    import control
    from fmpy import read_model_description

    from ..master import FMUUnit

    got = _fmu_and_parameters(controller, battery)
    if got is None:
        return None
    path, unzipped, tmp, params, mapping, speed = got
    label = f"controller {controller.label} ({path})"
    try:
        md = read_model_description(str(path))
        rows = check_interface(md, mapping, label)
        names = {v.name: v for v in md.modelVariables}
        roles = [r for r in INPUTS if mapping.get(r, r) in names and names[mapping.get(r, r)].causality == "input"]
        speed_var = names.get(mapping.get("speed", "speed"))
        if speed_var is not None and speed_var.causality in ("input", "parameter") and "speed" not in params:
            params["speed"] = speed  # the master sets the constant speed so
        out, frds = {}, {}
        for role in roles:
            unit = FMUUnit(f"{controller.label}_{role}", path, unzipped, inputs=(role,), outputs=("theta",),
                           role_names=mapping)
            try:
                unit.instantiate()
                unit.set_parameters(params)
                unit.exit_initialization()
                response = _sweep(unit, INPUTS[role][1])
            except ScenarioError:
                raise
            except Exception as err:
                raise ResponseError(f"{label}: stepping it with a sine on {role!r} failed: "
                                    f"{type(err).__name__}: {err}") from None
            finally:
                unit.close()
            frd = control.frd(response, FREQUENCIES)
            r = frd.frequency_response(FREQUENCIES)
            gain = np.asarray(r.magnitude).ravel()
            # continuous over frequency, its first point in (-180, 180]
            phase = np.degrees(np.unwrap(np.asarray(r.phase).ravel()))
            phase -= 360.0 * np.ceil((phase[0] - 180.0 - 1e-6) / 360.0)
            out[role] = {"omega_rad_s": FREQUENCIES.tolist(), "gain": gain.tolist(), "phase_deg": phase.tolist(),
                         "unit": f"rad/{INPUTS[role][0]}", "reads": bool(np.max(gain) > READ_THRESHOLD)}
            frds[role] = frd
        return {"label": controller.label, "fmu": str(path), "interface": rows, "roles": out, "frd": frds,
                "parameters": {k: v for k, v in params.items()}}
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


def _sweep(unit, amplitude):
    """theta's complex response per unit input at each of :data:`FREQUENCIES` (one instance, frequencies in
    turn: each settles for SETTLE periods before its fit)."""
    t = 0.0
    out = []
    for w in FREQUENCIES:
        period = 2 * math.pi / w
        n_settle, n_fit = int(round(SETTLE * period / STEP)), int(round(FIT * period / STEP))
        times = np.empty(n_fit)
        theta = np.empty(n_fit)
        t0 = t
        for i in range(n_settle + n_fit):
            unit.inputs[0] = amplitude * math.sin(w * (t + STEP - t0))
            unit.push()
            unit.step(t, STEP)
            t += STEP
            value = unit.pull()[0]
            if i >= n_settle:
                times[i - n_settle], theta[i - n_settle] = t - t0, value
        basis = np.column_stack([np.sin(w * times), np.cos(w * times), np.ones_like(times)])
        (a, b, _), *_ = np.linalg.lstsq(basis, theta, rcond=None)
        out.append(complex(a, b) / amplitude)
    return np.array(out)


def controller_response(under_test, battery, built_in):
    """The response of the controller under test and of each built-in law it is compared with."""
    responses = {}
    for c in [under_test] + [c for c in built_in if c.label != under_test.label]:
        try:
            r = frequency_response(c, battery)
        except ResponseError:
            raise
        except ScenarioError as err:
            raise ResponseError(str(err)) from None
        if r is not None:
            responses[c.label] = r
    return responses
