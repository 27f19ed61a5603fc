"""Dynamic stall and the tank against experiments: the figures and plots of docs/wing_and_controller.md.

    python benchmarks/dynamic_stall_checks.py [--out docs/img]

1. NeuralFoil's committed table against the two measured NACA 0012 tables (Sheldahl & Klimas Re 3.6e5,
   Ladson Re 6e6 tripped);
2. the Leishman-Beddoes section pitching as alpha = 15 + 10 sin(k s) deg at the paper wing's Re (3.4e6):
   C_l,max and C_m,min against k, loop area (static hysteresis closes at k -> 0); plot of the k = 0.1 loop;
3. the towing tank of Schouveiler, Hover & Triantafyllou (2005): c 0.1 m, span 0.6 m, pivot c/3, U 0.4 m/s,
   h0/c 0.75, alpha_max 15 deg, psi 90 deg; C_T and eta against St for each lift model, and the max C_T at
   alpha_max 35 deg (Read, Hover & Triantafyllou 2003 measured up to 2.4); plot.
"""

import argparse
import math
import os
from pathlib import Path

import numpy as np

from flapfoil.models.dynamic_stall import pitching_loop
from flapfoil.models.lift_curves import AIRFOIL_DIR, LADSON, SHELDAHL, LiftCurve, _read_table, neuralfoil_polar
from flapfoil.models.tank import AlphaMaxUnreachable, tank_test
from flapfoil.models.wing import WingGeometry

ROOT = Path(__file__).resolve().parents[1]
TANK_FOIL = WingGeometry(span=0.6, root_chord=0.1, tip_chord=0.1, sweep_le_deg=0.0)
MODELS = (("linear", True), ("linear", False), ("naca0012_static", True), ("naca0012_static", False),
          ("naca0012_dynamic_stall", True), ("naca0012_dynamic_stall", False))


def neuralfoil_against_measured():
    for name, re, label in ((SHELDAHL, 3.6e5, "Sheldahl & Klimas Re 3.6e5"), (LADSON, 6e6, "Ladson Re 6e6 tripped")):
        a, cl, cd = _read_table(os.path.join(AIRFOIL_DIR, name))
        an, cln, cdn = neuralfoil_polar(re)
        keep = (a >= 0.5) & (a <= 10.5)
        dcl = np.interp(a[keep], an, cln) - cl[keep]
        ratio = np.interp(a[keep], an, cdn) / cd[keep]
        m = (a >= 0) & (a <= 25)
        i, j = int(np.argmax(cl[m])), int(np.argmax(cln))
        print(f"  {label}: 0.5-10.5 deg C_l difference {dcl.min():+.3f} to {dcl.max():+.3f}, C_d ratio "
              f"{ratio.min():.2f}-{ratio.max():.2f}; C_l,max {cl[m][i]:.3f} at {a[m][i]:.1f} deg measured, "
              f"{cln[j]:.3f} at {an[j]:.1f} deg NeuralFoil")


def pitching_section(k, mean_deg=15.0, amp_deg=10.0, reynolds=3.4e6):
    rows, lb = pitching_loop(LiftCurve("naca0012_dynamic_stall", 8.0, reynolds=reynolds), k, math.radians(mean_deg),
                             math.radians(amp_deg))
    return np.array(rows), lb


def loops(out_dir):
    print("Leishman-Beddoes section, alpha = 15 + 10 sin(k s) deg, Re 3.4e6:")
    results = {}
    for k in (0.001, 0.01, 0.05, 0.1):
        x, lb = pitching_section(k)
        area = abs(np.trapezoid(np.r_[x[:, 1], x[:1, 1]], np.r_[x[:, 0], x[:1, 0]]))
        results[k] = x
        print(f"  k = {k:5.3f}: C_l,max {x[:, 1].max():.3f}, C_m,min {x[:, 3].min():+.3f}, C_m,max {x[:, 3].max():+.3f}"
              f", lift loop area {area:.4f}")
    static = LiftCurve("naca0012_static", 8.0, reynolds=3.4e6)
    print(f"  static section: C_l,max {max(static._cl[:52]):.3f}, stall {math.degrees(lb.stall_angle):.1f} deg, "
          f"C_N1 {lb.critical_normal_force:.3f}, C_N_alpha {lb.normal_slope:.3f} /rad")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    for k, style in ((0.001, "k-"), (0.05, "C1-"), (0.1, "C0-")):
        x = results[k]
        label = "k = 0.001 (static)" if k == 0.001 else f"k = {k:g}"
        axes[0].plot(np.degrees(x[:, 0]), x[:, 1], style, label=label)
        axes[1].plot(np.degrees(x[:, 0]), x[:, 3], style, label=label)
    axes[0].set_ylabel(r"section $C_l$")
    axes[1].set_ylabel(r"section $C_m$ about c/4 (nose up +)")
    for ax in axes:
        ax.set_xlabel(r"$\alpha$ [deg]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(r"Leishman-Beddoes, NACA 0012 at Re 3.4e6, $\alpha$ = 15 + 10 sin(k s) deg", fontsize=9)
    path = Path(out_dir) / "dynamic_stall_loop.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"  wrote {path}")


def tank(out_dir):
    sts = [round(v, 3) for v in np.linspace(0.1, 0.5, 9)]
    print("Tank (Schouveiler et al. 2005 foil: c 0.1 m, span 0.6 m, pivot c/3, U 0.4 m/s, Re 4.0e4; h0/c 0.75, "
          "alpha_max 15 deg, psi 90 deg); measured at St 0.25: C_T 0.32 +- 0.01, eta 0.73 +- 0.04")
    table = {}
    for model, unsteady in MODELS:
        rows = [tank_test(st, geometry=TANK_FOIL, speed=0.4, lift_model=model, unsteady=unsteady) for st in sts]
        table[(model, unsteady)] = rows
        label = f"{model}, {'Wagner + added mass' if unsteady else 'quasi-steady'}"
        print(f"  {label}:")
        print("    St    " + " ".join(f"{st:6.3f}" for st in sts))
        print("    C_T   " + " ".join(f"{r['thrust_coefficient']:6.3f}" for r in rows))
        print("    eta   " + " ".join(f"{r['efficiency']:6.3f}" for r in rows))
        print("    stall " + " ".join(f"{r['stall_fraction']:6.2f}" for r in rows))
    best = []
    for st in (0.2, 0.3, 0.4, 0.5, 0.6):
        try:
            r = tank_test(st, alpha_max=math.radians(35), geometry=TANK_FOIL, speed=0.4,
                          lift_model="naca0012_dynamic_stall")
            best.append((r["thrust_coefficient"], st, r["efficiency"]))
        except AlphaMaxUnreachable as err:
            print(f"  alpha_max 35 deg, St {st}: {err}")
    ct, st, eta = max(best)
    print(f"  alpha_max 35 deg, dynamic stall, St 0.2-0.6: C_T up to {ct:.2f} (St {st}, eta {eta:.2f}); "
          "Read et al. 2003 measured C_T up to 2.4")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for i, ((model, unsteady), rows) in enumerate(table.items()):
        style = "-" if unsteady else ":"
        label = f"{model}{'' if unsteady else ' (quasi-steady)'}"
        axes[0].plot(sts, [r["thrust_coefficient"] for r in rows], style, color=f"C{i // 2}", marker="o", ms=3,
                     label=label)
        axes[1].plot(sts, [r["efficiency"] for r in rows], style, color=f"C{i // 2}", marker="o", ms=3, label=label)
    axes[0].errorbar([0.25], [0.32], yerr=[0.01], fmt="ks", label="Schouveiler et al. 2005")
    axes[1].errorbar([0.25], [0.73], yerr=[0.04], fmt="ks", label="Schouveiler et al. 2005")
    axes[1].axhline(0.715, color="k", ls="--", lw=0.8, label="Read et al. 2003: max 71.5 %")
    axes[1].axhspan(0.5, 0.6, color="0.85", label="Read et al. 2003: plateau 50-60 %")
    axes[0].set_ylabel(r"$C_T$")
    axes[1].set_ylabel(r"$\eta$")
    axes[1].set_ylim(0, 1.1)
    for ax in axes:
        ax.set_xlabel("St = 2 f h0 / U")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("NACA 0012 c 0.1 m, span 0.6 m, U 0.4 m/s (Re 4e4); h0/c 0.75, alpha_max 15 deg, psi 90 deg",
                 fontsize=9)
    path = Path(out_dir) / "tank_lift_models.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"  wrote {path}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "docs" / "img"))
    args = p.parse_args(argv)
    print("NeuralFoil table against the measured tables:")
    neuralfoil_against_measured()
    loops(args.out)
    tank(args.out)


if __name__ == "__main__":
    main()
