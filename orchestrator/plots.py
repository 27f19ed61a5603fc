"""Figures: matplotlib, written to PNG files, never shown on screen."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_raos(raos, path, title="", overlay=None, overlay_label="with wing"):
    """Heave |xi3|/A and pitch |xi5|/(kA) against lambda/L, one curve per Froude number (paper's Fig. 2a, b).

    raos: list of RAO datasets from :func:`models.seakeeping.response_amplitude_operators`.
    overlay: optional list of the same length drawn dashed (Fig. 2c, d).
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, r in enumerate(raos):
        c = colours[n % len(colours)]
        label = f"Fn = {r.attrs['froude_number']:.3f}"
        mask = (r.lambda_over_L >= 0.4) & (r.lambda_over_L <= 3.2)
        r = r.where(mask, drop=True)
        axes[0].plot(r.lambda_over_L, r.heave_rao, color=c, label=label)
        axes[1].plot(r.lambda_over_L, r.pitch_rao, color=c, label=label)
        if overlay is not None:
            o = overlay[n].where(mask, drop=True)
            axes[0].plot(o.lambda_over_L, o.heave_rao, "--", color=c, label=f"{label}, {overlay_label}")
            axes[1].plot(o.lambda_over_L, o.pitch_rao, "--", color=c)
    axes[0].set_ylabel(r"heave $|\xi_3|/A$")
    axes[1].set_ylabel(r"pitch $|\xi_5|/(kA)$")
    for ax in axes:
        ax.set_xlabel(r"$\lambda/L$")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.4, 3.2)
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_radiation_fit(fit, omega_e, added_mass, damping, path):
    """Fitted vs BEM A(w_e) and B(w_e), the four heave-pitch entries (DESIGN.md: the state-space fit)."""
    import numpy as np

    w = np.asarray(omega_e)
    fine = np.linspace(w.min(), w.max(), 600)
    a_fit, b_fit = fit.added_mass_and_damping(fine)
    names = ("Heave", "Pitch")
    fig, axes = plt.subplots(2, 4, figsize=(15, 6.5), constrained_layout=True)
    for n, (i, j) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        ax_a, ax_b = axes[0, n], axes[1, n]
        ax_a.plot(w, added_mass[:, i, j], "o", ms=3, label="BEM")
        ax_a.plot(fine, a_fit[:, i, j], "-", label=f"fit ({fit.report['entries'][f'{names[i]}-{names[j]}']['states']} states)")
        ax_a.axhline(fit.added_mass_infinite[i, j], color="grey", lw=0.8, ls=":", label=r"$A_\infty$")
        ax_b.plot(w, damping[:, i, j], "o", ms=3)
        ax_b.plot(fine, b_fit[:, i, j], "-")
        ax_a.set_title(f"{names[i]}-{names[j]}")
        ax_b.set_xlabel(r"encounter frequency $\omega_e$ [rad/s]")
        for ax in (ax_a, ax_b):
            ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("added mass A")
    axes[1, 0].set_ylabel("damping B")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{fit.hull}: radiation state-space fit at U = {fit.speed:.3f} m/s "
                 f"({fit.report['states']} memory states)")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_tank(rows, path, title=""):
    """C_T and efficiency against Strouhal number (towing-tank mode)."""
    st = [r["strouhal"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(st, [r["thrust_coefficient"] for r in rows], "o-", label=r"$C_T$")
    ax.set_xlabel("Strouhal number St = 2 f h0 / U")
    ax.set_ylabel(r"thrust coefficient $C_T$")
    ax2 = ax.twinx()
    ax2.plot(st, [r["efficiency"] for r in rows], "s--", color="C1", label=r"$\eta$")
    ax2.set_ylabel(r"efficiency $\eta$")
    ax2.set_ylim(0, 1.1)
    ax.grid(True, alpha=0.3)
    fig.legend(loc="upper left", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
