"""The FMUs of the registered unit kinds as `flapfoil fmu build` and `flapfoil fmu docs` make them: built into
a folder, or built into the cache and documented from their model descriptions."""

from __future__ import annotations

from pathlib import Path

from . import kinds


def unit_specs():
    """{kind name: its FMU's build inputs} of every registered kind that builds an FMU of its own."""
    return {n: r.kind.fmu_spec for n, r in kinds.registry().items() if r.kind.fmu_spec is not None}


def hull_data_set_names(hulls):
    """The Hull FMU's data set name of each hull (a built-in name or a database file), after loading its
    database; ValueError naming the hull whose database does not load or whose name comes twice."""
    from flapfoil.fmus.build import hull_database
    from flapfoil.models.hydrodynamic_database import load_database

    names = []
    for hull in hulls:
        name, path = hull_database(hull)
        try:
            load_database(path)
        except (FileNotFoundError, ValueError) as err:
            raise ValueError(f"{hull!r}: {err}") from None
        if name in names:
            raise ValueError(f"{hull!r}: a second database named {name!r} (the Hull FMU's hull_data_set)")
        names.append(name)
    return names


def build_fmus(units, out, specs, hulls):
    """Build each unit's FMU into the folder ``out`` (the hull's embeds ``hulls``); yield each .fmu's path."""
    from flapfoil.fmus.build import build_fmu

    for u in units:
        yield build_fmu(u, out, spec=specs[u], **({"hulls": hulls} if u == "hull" else {}))


def write_fmu_docs(out):
    """Write the variables of every built-in FMU (built into the cache where missing) as Markdown to ``out``."""
    from flapfoil.fmus.docs import fmu_documentation

    from .fmu_cache import ensure_fmu

    text = fmu_documentation([ensure_fmu(n, spec=spec)[0] for n, spec in unit_specs().items()])
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(text)
