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
