"""Swapping in a controller FMU the user brings: check its variables against the roles it is mapped to.

A controller FMU needs a Real output for ``theta`` and may take any subset of
the inputs heave, pitch, heave_velocity, pitch_velocity, speed and
wing_vertical_velocity (the last from the wing's previous step).  The scenario
maps each role to the FMU's own variable name; unmapped roles use the role
name if the FMU has such an input.
"""

from __future__ import annotations

from pathlib import Path

from fmpy import extract, read_model_description

from .scenario import ScenarioError


def controller_unit(spec, roles):
    from .master import FMUUnit

    path = Path(spec.path)
    label = f"controller FMU {str(path)!r}"
    if not path.is_file():
        raise ScenarioError(f"{label}: file not found (key 'controller.fmu.path')")
    try:
        md = read_model_description(str(path))
    except Exception as err:
        raise ScenarioError(f"{label}: not a readable FMU ({type(err).__name__}: {err})") from None
    if md.coSimulation is None:
        raise ScenarioError(f"{label}: not a co-simulation FMU; expected FMI 2.0 co-simulation")
    variables = {v.name: v for v in md.modelVariables}
    unknown_roles = set(spec.variables) - set(roles) - {"theta"}
    if unknown_roles:
        raise ScenarioError(f"{label}: key 'controller.fmu.variables' maps unknown roles {sorted(unknown_roles)}; "
                            f"expected theta and some of {', '.join(roles)}")

    def check(role, causality):
        name = spec.variables.get(role, role)
        var = variables.get(name)
        if var is None:
            if role in spec.variables or role == "theta":
                raise ScenarioError(f"{label}: variable {name!r} (mapped to role {role!r}) not found; expected a "
                                    f"Real {causality} named {name!r}")
            return None
        if var.type != "Real" or var.causality != causality:
            raise ScenarioError(f"{label}: variable {name!r} (role {role!r}) is a {var.type} {var.causality}; "
                                f"expected a Real {causality}")
        return name

    theta = check("theta", "output")
    used = [(r, n) for r in roles if (n := check(r, "input")) is not None]
    for key in spec.parameters:
        var = variables.get(key)
        if var is None or var.causality not in ("parameter", "input"):
            raise ScenarioError(f"{label}: key 'controller.fmu.parameters.{key}': the FMU has no parameter {key!r}")
    # extracted for this run only, where a pythonfmu FMU can find its code (an ASCII path: see fmu_cache)
    import tempfile

    from .fmu_cache import extraction_root

    try:
        root = extraction_root(tempfile.gettempdir())
    except ValueError as err:
        raise ScenarioError(f"{label}: {err}") from None
    unzip = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="flapfoil-controller-", dir=root))
    from flapfoil.fmus.pythonfmu_fix import patch_extracted_fmu

    patch_extracted_fmu(unzip)  # a pythonfmu FMU's double release at exit, in this copy (see pythonfmu_fix)
    names = {r: n for r, n in used}
    names["theta"] = theta
    unit = FMUUnit("controller", path, unzip, [r for r, _ in used], ["theta"], role_names=names)
    unit.roles = [r for r, _ in used]
    unit.foreign = True
    unit.cleanup_dir = unzip  # extracted for this run only
    unit.fixed_parameters = dict(spec.parameters)
    return unit
