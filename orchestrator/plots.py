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
    return _save(fig, path, title)


def plot_added_resistance(curves, path, title=""):
    """R_aw/(rho g zeta^2 B^2/L) against lambda/L: solid without the wing, dashed with it, one colour per speed.

    curves: list of (RAO dataset, R_aw nd without, R_aw nd with)."""
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, (r, bare, wing) in enumerate(curves):
        c = colours[n % len(colours)]
        lam = r.lambda_over_L.values
        keep = (lam >= 0.4) & (lam <= 3.2)
        ax.plot(lam[keep], bare[keep], color=c, label=f"Fn = {r.attrs['froude_number']:.3f}")
        ax.plot(lam[keep], wing[keep], "--", color=c, label=f"Fn = {r.attrs['froude_number']:.3f}, with wing")
    ax.set_xlabel(r"$\lambda/L$")
    ax.set_ylabel(r"$R_{aw} / (\rho g \zeta_a^2 B^2/L)$")
    ax.set_xlim(0.4, 3.2)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    return _save(fig, path, dpi=120)


def plot_radiation_fit(fit, omega_e, added_mass, damping, path):
    """Fitted vs BEM A(w_e) and B(w_e), the four heave-pitch entries (docs/design.md: the state-space fit)."""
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
    return _save(fig, path, dpi=110)


def plot_tank(rows, path, title=""):
    """C_T and efficiency against Strouhal number (towing-tank mode)."""
    st = [r["St"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(st, [r["CT"] for r in rows], "o-", label=r"$C_T$")
    ax.set_xlabel("Strouhal number St = 2 f h0 / U")
    ax.set_ylabel(r"thrust coefficient $C_T$")
    ax2 = ax.twinx()
    ax2.plot(st, [r["eta"] for r in rows], "s--", color="C1", label=r"$\eta$")
    ax2.set_ylabel(r"efficiency $\eta$")
    ax2.set_ylim(0, 1.1)
    ax.grid(True, alpha=0.3)
    fig.legend(loc="upper left", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, path, dpi=120)


def _window(ds, seconds=200.0):
    """The last ``seconds`` of the record (the paper's Fig. 4 shows a 200 s window)."""
    t = ds.time.values
    return ds.where(ds.time >= max(t[0], t[-1] - seconds), drop=True)


def _thrust_axis(ax, t, w, summary):
    ax.plot(t, w.thrust / 1e3, color="C3", lw=0.8)
    ax.axhline(summary.get("mean_thrust_N", 0.0) / 1e3, color="k", ls="--",
               label=f"mean {summary.get('mean_thrust_N', 0.0) / 1e3:.2f} kN")
    ax.set_ylabel("thrust [kN]")
    ax.legend(fontsize=8, loc="upper right")


def _plot_vertical_foil_time_series(w, summary, path):
    """The vertical foil's run: roll with and without the foil, the foil's inflow, its angles, thrust."""
    import numpy as np

    t = w.time.values
    fig, axes = plt.subplots(4, 1, figsize=(11, 9.2), sharex=True, constrained_layout=True)
    axes[0].plot(t, np.degrees(w["roll"]), label="roll with the foil")
    if "roll_without_wing" in w:
        axes[0].plot(t, np.degrees(w.roll_without_wing), "--", label="roll without the foil")
    axes[0].set_ylabel("roll [deg]")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[1].plot(t, w.incident_normal_velocity, color="C2", label="incident transverse velocity")
    axes[1].plot(t, w.foil_normal_velocity, color="C4", lw=0.8, label="foil's transverse velocity")
    axes[1].set_ylabel("[m/s]")
    axes[1].legend(fontsize=8, loc="upper right")
    axes[2].plot(t, np.degrees(w.angle_of_attack), label="angle of attack")
    if "theta" in w:
        axes[2].plot(t, np.degrees(w.theta), lw=0.8, label="theta")
    axes[2].set_ylabel("[deg]")
    axes[2].legend(fontsize=8, loc="upper right")
    _thrust_axis(axes[3], t, w, summary)
    axes[-1].set_xlabel("time [s]")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, path, dpi=110)


def plot_time_series(ds, summary, path, wing_arm=None):
    """Fig. 4 style: vertical motion at the wing with and without wing, incident velocity, pitch and alpha, thrust."""
    import numpy as np

    w = _window(ds)
    t = w.time.values
    if "roll_moment" in w and "roll" in w:
        return _plot_vertical_foil_time_series(w, summary, path)
    has_wing = "thrust" in w
    rows = 4 if has_wing else 2
    fig, axes = plt.subplots(rows, 1, figsize=(11, 2.3 * rows), sharex=True, constrained_layout=True)
    ax = axes[0]
    if has_wing:
        ax.plot(t, w.wing_vertical_displacement, label="with wing")
        if "heave_without_wing" in w and wing_arm is not None:
            ax.plot(t, w.heave_without_wing - wing_arm * w.pitch_without_wing, "--", label="without wing")
        ax.set_ylabel("vertical motion\nat the wing [m]")
    else:
        ax.plot(t, w.heave, label="heave")
        ax.plot(t, w.wave_elevation, ":", label="wave elevation (midship)")
        ax.set_ylabel("[m]")
    ax.legend(fontsize=8, loc="upper right")
    if has_wing:
        axes[1].plot(t, w.incident_vertical_velocity, color="C2")
        axes[1].set_ylabel("incident vertical\nvelocity [m/s]")
        axes[2].plot(t, np.degrees(w.pitch), label="pitch")
        axes[2].plot(t, np.degrees(w.angle_of_attack), label="angle of attack")
        axes[2].set_ylabel("[deg]")
        axes[2].legend(fontsize=8, loc="upper right")
        _thrust_axis(axes[3], t, w, summary)
    else:
        axes[1].plot(t, np.degrees(w.pitch))
        axes[1].set_ylabel("pitch [deg]")
    axes[-1].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{summary.get('scenario', '')}: last {t[-1] - t[0]:.0f} s")
    _save(fig, path, dpi=110)


def plot_response_spectra(ds, summary, path, wing_arm=None):
    """Welch spectra of heave, pitch (and thrust) over the record after the ramp."""
    import numpy as np
    from scipy.signal import welch

    t = ds.time.values
    keep = t >= summary.get("statistics_from_s", 0.0)
    fs = 1.0 / (t[1] - t[0])
    names = [("heave", "heave [m²s/rad]"), ("pitch", "pitch [rad²s/rad]")]
    if "thrust" in ds:
        names.append(("thrust", "thrust [N²s/rad]"))
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), constrained_layout=True)
    nper = min(int(keep.sum()), int(300 * fs))  # 300 s segments: smooth enough to read, 0.02 rad/s resolution
    for ax, (name, label) in zip(np.atleast_1d(axes), names):
        f, p = welch(ds[name].values[keep], fs=fs, nperseg=nper)
        ax.plot(2 * np.pi * f, p / (2 * np.pi), label="with wing" if "thrust" in ds else name)
        if name + "_without_wing" in ds:
            f, p = welch(ds[name + "_without_wing"].values[keep], fs=fs, nperseg=nper)
            ax.plot(2 * np.pi * f, p / (2 * np.pi), "--", label="without wing")
        ax.set_xlim(0, 4)
        ax.set_xlabel(r"encounter frequency $\omega_e$ [rad/s]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path, dpi=110)


def plot_thrust_histogram(ds, summary, path, wing_arm=None):
    t = ds.time.values
    keep = t >= summary.get("statistics_from_s", 0.0)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    import numpy as np

    values = ds.thrust.values[keep]
    values = values[np.isfinite(values)]  # a failed run may end in a non-finite value
    if values.size:
        ax.hist(values / 1e3, bins=80, density=True, color="C3", alpha=0.8)
    ax.axvline(summary.get("mean_thrust_N", 0.0) / 1e3, color="k", ls="--", label="mean")
    ax.set_xlabel("thrust [kN]")
    ax.set_ylabel("probability density [1/kN]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    _save(fig, path, dpi=110)


def sweep_lines(ds, sweep, field):
    """The lines of sweep.png for one summary figure: (label, x, mean, missing, total) per line.

    Cartesian sweeps: against the first axis, one line per value of the second, the mean over the others
    (seeds); ``missing`` counts the cases without a value (failed, interrupted) behind each point, of ``total``.
    """
    import numpy as np

    names = [k.replace(".", "__") for k in sweep.axes]
    x = names[0]
    da = ds[field]
    if sweep.mode != "cartesian":
        have = np.isfinite(da.values)
        return [("", ds[x].values, da.values, (~have).astype(int), np.ones(da.size, int))]
    others = names[2:]
    mean = da.mean(dim=others) if others else da
    missing = da.isnull().sum(dim=others) if others else da.isnull().astype(int)
    total = int(np.prod([da.sizes[n] for n in others])) if others else 1
    if len(names) == 1:
        return [("", mean[x].values, mean.values, missing.values, np.full(mean.size, total))]
    return [(f"{list(sweep.axes)[1]} = {v}", mean[x].values, mean.sel({names[1]: v}).values,
             missing.sel({names[1]: v}).values, np.full(mean[x].size, total)) for v in mean[names[1]].values]


def plot_sweep(ds, sweep, path):
    """Main figures against the swept axes: mean thrust and significant motions vs the first axis,
    one line per value of the second, averaged over the others (seeds).  A point that misses cases is
    an open red marker labelled "k of n missing", left out of its line."""
    import numpy as np

    keys = list(sweep.axes)
    figs = [f for f in ("mean_thrust_N", "heave_significant_m", "pitch_significant_rad") if f in ds]
    fig, axes = plt.subplots(1, len(figs), figsize=(4.6 * len(figs), 3.8), constrained_layout=True)
    for ax, f in zip(np.atleast_1d(axes), figs):
        for label, x, y, missing, total in sweep_lines(ds, sweep, f):
            whole = missing == 0
            line = ax.plot(x[whole], y[whole], "o-" if sweep.mode == "cartesian" else "o", label=label or None)[0]
            partial = ~whole & np.isfinite(y)
            if partial.any():
                ax.plot(x[partial], y[partial], "o", mfc="none", mec="red", ms=9)
                for xi, yi, k, n in zip(x[partial], y[partial], missing[partial], total[partial]):
                    ax.annotate(f"{k} of {n} missing", (xi, yi), fontsize=6, color="red",
                                xytext=(4, 4), textcoords="offset points")
            line.set_label(label or None)
        if any(label for label, *_ in sweep_lines(ds, sweep, f)):
            ax.legend(fontsize=7)
        ax.set_xlabel(keys[0])
        ax.set_ylabel(f)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"sweep {sweep.name}")
    _save(fig, path, dpi=110)


def plot_wing_raos(raos, overlay, path, title=""):
    """The paper's Fig. 2 (c, d): heave and pitch RAO without and with the wing against lambda/L, and the
    reduction the wing gives, one column per quantity, one colour per speed."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [2, 1]})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, (r, o) in enumerate(zip(raos, overlay)):
        c = colours[n % len(colours)]
        mask = (r.lambda_over_L >= 0.4) & (r.lambda_over_L <= 4.0)
        r, o = r.where(mask, drop=True), o.where(mask, drop=True)
        label = f"Fn = {r.attrs['froude_number']:.3f}"
        for j, key in enumerate(("heave_rao", "pitch_rao")):
            axes[0, j].plot(r.lambda_over_L, r[key], color=c, label=f"{label}, no wing")
            axes[0, j].plot(o.lambda_over_L, o[key], "--", color=c, label=f"{label}, with wing")
            shown = r[key] > 0.1 * float(r[key].max())  # the ratio of two near-zero RAOs says nothing
            axes[1, j].plot(r.lambda_over_L[shown], 100 * (1 - o[key] / r[key])[shown], color=c, label=label)
    axes[0, 0].set_ylabel(r"heave $|\xi_3|/A$")
    axes[0, 1].set_ylabel(r"pitch $|\xi_5|/(kA)$")
    axes[1, 0].set_ylabel("reduction by the wing [%]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.4, 4.0)
    for ax in axes[1]:
        ax.set_xlabel(r"$\lambda/L$")
    axes[0, 0].legend(fontsize=8)
    return _save(fig, path, title)


def _save(fig, path, title="", dpi=120):
    """Title, write the PNG (its folder made), close the figure: also when the write fails (a full disk), for
    pyplot keeps every figure not closed."""
    try:
        if title:
            fig.suptitle(title)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    return Path(path)


def plot_benefit_map(ds, states, annual, path, title=""):
    """Contours of the effective power saving fraction over Hs x Tp, one panel per speed; the sea states
    used for the annual mean marked with their occurrence."""
    import numpy as np

    speeds = list(ds["ship__speed_kn"].values) if "ship__speed_kn" in ds.dims else [None]
    fig, axes = plt.subplots(1, len(speeds), figsize=(5.2 * len(speeds), 4.4), constrained_layout=True, squeeze=False)
    for ax, kn, a in zip(axes[0], speeds, annual):
        da = ds["effective_power_saving_fraction"]
        if kn is not None:
            da = da.sel(ship__speed_kn=kn)
        da = da.transpose("sea__hs", "sea__tp")
        tp, hs = da["sea__tp"].values, da["sea__hs"].values
        cs = ax.contourf(tp, hs, 100 * da.values, levels=12, cmap="viridis")
        ax.contour(tp, hs, 100 * da.values, levels=cs.levels, colors="k", linewidths=0.4)
        fig.colorbar(cs, ax=ax, label="effective power saving [%]")
        for s in states:
            ax.plot(s["tp"], s["hs"], "wo", ms=4, mec="k")
            ax.annotate(f"SS{s['sea_state']} {100 * s['probability']:.1f}%", (s["tp"], s["hs"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points", color="w")
        head = "" if kn is None else f"{kn:g} kn: "
        mean, band = a.get("occurrence_weighted_mean_saving"), a.get("occurrence_weighted_mean_saving_over_methods")
        spread = f", {100 * band[0]:.1f} to {100 * band[1]:.1f} % over the R_aw methods" if band else ""
        ax.set_title(head + (f"annual mean {100 * mean:.1f} %{spread} (North Atlantic)" if mean is not None else ""),
                     fontsize=9)
        ax.set_xlabel("Tp [s]")
        ax.set_ylabel("Hs [m]")
    if title:
        fig.suptitle(title)
    return _save(fig, path, dpi=110)
