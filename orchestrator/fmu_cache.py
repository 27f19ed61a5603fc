"""Built FMUs, kept in a cache keyed by the content hash of what they embed.

An FMU is rebuilt when its sources (the embedded models, the slave, the
support code) or its data (the hull's database: a built-in one or the
user's .nc file) change: the key is their
hash, so a stale FMU is never used.  Each FMU is extracted once, beside it.
Builds are atomic (a folder renamed into place), so parallel workers that
race for the same FMU never see half of one.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from flapfoil.fmus.build import UNITS, build_fmu, hull_database, source_hash


def cache_dir() -> Path:
    """$FLAPFOIL_CACHE, else ~/.cache/flapfoil."""
    return Path(os.environ.get("FLAPFOIL_CACHE", Path.home() / ".cache" / "flapfoil"))


def _data_hash(unit, hulls):
    if unit != "hull":
        return ""
    h = hashlib.sha256()
    for hull in hulls:
        name, path = hull_database(hull)
        h.update(name.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()[:10]


def fmu_key(unit, hulls=("paper_ship",)):
    return f"{unit}-{source_hash(UNITS[unit])}{('-' + _data_hash(unit, hulls)) if unit == 'hull' else ''}"


def ensure_fmu(unit, hulls=("paper_ship",), root=None):
    """(path to the .fmu, path to its extracted folder), building it if missing or stale."""
    root = Path(root or cache_dir()) / "fmus"
    key = fmu_key(unit, tuple(hulls))
    folder = root / key
    fmu = folder / f"{UNITS[unit].class_name}.fmu"
    unzipped = folder / "unzipped"
    if not (fmu.is_file() and (unzipped / "modelDescription.xml").is_file()):
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=root))
        try:
            built = build_fmu(unit, tmp, hulls=tuple(hulls))
            with zipfile.ZipFile(built) as z:
                z.extractall(tmp / "unzipped")
            try:
                tmp.rename(folder)
            except OSError:  # another process got there first
                if not folder.exists():
                    raise
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    return fmu, unzipped
