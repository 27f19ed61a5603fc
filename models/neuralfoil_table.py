"""Tabulate NACA 0012 section polars over Reynolds number with NeuralFoil (offline, once).

Writes ``models/data/airfoils/naca0012_neuralfoil_polars.csv``, the table
:mod:`lift_curves` interpolates in Re at run time.  NeuralFoil (Sharpe &
Hansman, a physics-informed network trained on XFoil) is an optional
dependency, needed only here:

    pip install -e ".[neuralfoil]"
    python -m flapfoil.models.neuralfoil_table            # rewrites the committed table

Free transition with n_crit = 9 (XFoil's clean-tunnel default; a towing tank
is more turbulent, which would move transition forward: an assumption, said
in the docs).  Angles 0..25 deg: NeuralFoil's own confidence is high there
for most Re and falls to zero past about 27 deg, so the post-stall range
comes from Sheldahl & Klimas (see :func:`lift_curves.naca0012_section_table`).
Not embedded in any FMU.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from .lift_curves import AIRFOIL_DIR, NEURALFOIL

#: Reynolds numbers of the table (denser where the low-Re NACA 0012 changes fastest)
REYNOLDS = (1e4, 2e4, 3e4, 4e4, 6e4, 1e5, 1.5e5, 2e5, 3.6e5, 7e5, 1e6, 2e6, 3e6, 6e6, 1e7)
ALPHA_DEG = tuple(0.5 * i for i in range(51))  # 0 .. 25 deg
N_CRIT = 9.0
MODEL_SIZE = "xxxlarge"


def tabulate(reynolds=REYNOLDS, alpha_deg=ALPHA_DEG, n_crit=N_CRIT, model_size=MODEL_SIZE):
    """Rows (Re, alpha_deg, C_l, C_d, C_m(c/4), confidence) from NeuralFoil."""
    import aerosandbox as asb
    import neuralfoil as nf

    airfoil = asb.Airfoil("naca0012")
    a = np.asarray(alpha_deg, dtype=float)
    rows = []
    for re in reynolds:
        r = nf.get_aero_from_airfoil(airfoil, alpha=a, Re=float(re), n_crit=n_crit, model_size=model_size)
        for i in range(a.size):
            cl = 0.0 if a[i] == 0 else float(r["CL"][i])  # the section is symmetric
            cm = 0.0 if a[i] == 0 else float(r["CM"][i])
            rows.append((float(re), float(a[i]), cl, float(r["CD"][i]), cm, float(r["analysis_confidence"][i])))
    return rows


def write(path=None, n_crit=N_CRIT):
    import importlib.metadata

    path = path or os.path.join(AIRFOIL_DIR, NEURALFOIL)
    rows = tabulate(n_crit=n_crit)
    version = importlib.metadata.version("neuralfoil")
    header = (f"# NACA 0012 section polars from NeuralFoil {version} (model_size {MODEL_SIZE}, n_crit {n_crit:g}, "
              "free transition), tabulated by flapfoil.models.neuralfoil_table\n"
              "# Regenerate: pip install -e \".[neuralfoil]\"; python -m flapfoil.models.neuralfoil_table\n"
              "# C_m about the quarter chord, nose up +; confidence is NeuralFoil's analysis_confidence\n"
              "Re,alpha_deg,CL,CD,CM,confidence\n")
    with open(path, "w") as f:
        f.write(header)
        for re, a, cl, cd, cm, conf in rows:
            f.write(f"{re:.6g},{a:g},{cl:.5f},{cd:.5f},{cm:.5f},{conf:.3f}\n")
    return path


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=None, help="output CSV (default: the committed table)")
    p.add_argument("--n-crit", type=float, default=N_CRIT,
                   help="XFoil's transition amplification exponent (9: quiet tunnel; lower: more turbulent water)")
    args = p.parse_args(argv)
    print(f"wrote {write(args.out, args.n_crit)}")


if __name__ == "__main__":
    main()
