"""The linear report's standard plots beyond the Bode plot (`python -m afcjax.linear`): the force
disturbance's compliance and the travel transmissibility, the sampled loop's z-plane, the
filtered AFC loop's root loci against M^/m_s and tau_f, and the a_w PSD on a class C road against
the ISO 2631-1 comfort bands. Each drawer takes a table (the data it
draws, written beside the figure) so that it can be redrawn from it."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .. import linear

RATIOS = np.linspace(0.3, 2.5, 45)  # M^ / m_s for the root loci (the wheel-hop damping figure's range)
TAUS = (0.002, 0.005, 0.01, 0.02)  # s, tau_f
Z_RATIOS = (0.5, 1.0, 1.6, 2.2)  # M^_0 / m_s on the z-plane
Z_TS = (0.0005, 0.001, 0.002, 0.005)  # s


def disturbance_figure(frf: pd.DataFrame, vehicles=()):
    """|z_s / F_d| (how far a force on the body moves it) and |(z_s - z_u) / z_r| (travel per unit
    road), with the travel invariant point (m_s + m_u)/m_s at sqrt(k_t/(m_s + m_u)) (docs/MODEL.md
    9.1) of each distinct vehicle."""
    from .plots import finish_axes, plt
    from ..analysis.spectral import invariant_points

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    panels = ((ax[0], "zs", "fd", "body displacement / force on the body (m/N)", "compliance to a force on the body"),
              (ax[1], "travel", "zr", "suspension travel / road (1)", "travel transmissibility"))
    for a, out, inp, ylabel, title in panels:
        sel = frf[(frf.output == out) & (frf.input == inp)]
        top = sel.magnitude.max()
        for label, g in sel.groupby("controller", sort=False):
            mag = g.magnitude.to_numpy()
            if mag.max() > 1e-9 * top:  # below: rounding of an identically zero response (the Bode plot's rule)
                a.loglog(g.f_hz, mag, label=label)
            else:
                a.plot([], [], label=f"{label}: identically 0")
        a.set_xscale("log")
        finish_axes(a, "frequency (Hz)", ylabel, title, legend=False)
        a.grid(alpha=0.3, which="both")
    marks = {(float(q["f2_hz"]), float(q["travel_per_road"])) for q in map(invariant_points, vehicles)}
    for i, (f2, gain) in enumerate(sorted(marks)):
        ax[1].plot(f2, gain, "kD", ms=7, mfc="none", mew=1.5, zorder=5,
                   label=None if i else "invariant point (m_s+m_u)/m_s at sqrt(k_t/(m_s+m_u))/2π Hz: every loop passes through it")
    handles, labels = ax[1].get_legend_handles_labels()
    more = [(h, lab) for h, lab in zip(*ax[0].get_legend_handles_labels()) if lab not in labels]
    fig.legend(handles + [h for h, _ in more], labels + [lab for _, lab in more], loc="outside lower center",
               ncols=4, fontsize=8)
    fig.suptitle("Force disturbance and working space, linearised at the paper's operating point")
    return fig


def z_plane_table(ratios=Z_RATIOS, periods=Z_TS, base=None) -> pd.DataFrame:
    """The sampled AFC loop's (mass fixed) one-period eigenvalues over M^_0/m_s x T_s; base: the
    other parameters (a sweep file's base; default the paper's)."""
    R, T = np.meshgrid(ratios, periods)
    lin, m = linear.analyse("afc", loop="sampled", mass="fixed",
                            overrides={**(base or {}), "afc.mass0_ratio": R.ravel(), "afc.Ts": T.ravel()})
    z = linear.modes(lin)["discrete"]
    rows = [{"mass0_ratio": r, "Ts": t, "re": v.real, "im": v.imag, "growth_rate": g}
            for r, t, zs, g in zip(R.ravel(), T.ravel(), z, m["growth_rate"]) for v in zs]
    return pd.DataFrame(rows)


def z_plane_figure(table: pd.DataFrame):
    """Eigenvalues of the one-period map with the unit circle (outside it the loop diverges), and
    each mode's growth rate ln|z| / T_s against its frequency arg z / (2 pi T_s): the slow modes
    that decide stability sit within 0.1% of the circle, too close to see on the z-plane."""
    import matplotlib.colors as mcolors

    from .plots import finish_axes, plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    t = np.linspace(0, 2 * np.pi, 400)
    axes[0].plot(np.cos(t), np.sin(t), color="0.3", lw=1, label="unit circle")
    axes[1].axhline(0.0, color="0.3", lw=1)
    for i, ts in enumerate(sorted(table.Ts.unique())):
        for j, (r, g) in enumerate(table[table.Ts == ts].groupby("mass0_ratio")):
            z = g.re.to_numpy() + 1j * g.im.to_numpy()
            style = dict(marker="os^vD"[j % 5], s=28, facecolors="none", edgecolors=f"C{i}", lw=1.1)
            label = f"T_s {ts * 1e3:g} ms, M^_0/m_s {r:g}" + (" (diverges)" if g.growth_rate.iloc[0] > 0 else "")
            axes[0].scatter(z.real, z.imag, label=label, **style)
            up = z.imag >= 0
            axes[1].scatter(np.angle(z[up]) / (2 * np.pi * ts), np.log(np.abs(z[up])) / ts, **style)
    axes[0].set_aspect("equal")
    finish_axes(axes[0], "Re z", "Im z", "one-period map, every mode", legend=False)
    axes[1].set_yscale("symlog", linthresh=0.1)
    axes[1].set_xscale("symlog", linthresh=1.0)  # real modes at 0 Hz, the wheel hop near 10, the held force at Nyquist
    finish_axes(axes[1], "mode frequency arg z / (2 pi T_s) (Hz), symlog", "growth rate ln|z| / T_s (1/s), symlog",
                "each mode's growth rate: above 0 it diverges", legend=False)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right", fontsize=7)
    fig.suptitle("Sampled AFC loop (mass fixed): eigenvalues of the exact one-period map")
    return fig


def root_locus_table(ratios=RATIOS, taus=TAUS, base=None) -> pd.DataFrame:
    """The filtered AFC loop's (mass fixed) continuous poles over M^/m_s x tau_f; base as for z_plane_table."""
    R, T = np.meshgrid(ratios, taus)
    lin, _ = linear.analyse("afc", mass="fixed", overrides={**(base or {}), "afc.mass0_ratio": R.ravel(),
                                                              "afc.tau_f": T.ravel()})
    s = linear.modes(lin)["eig"]
    return pd.DataFrame([{"mass0_ratio": r, "tau_f": t, "re": v.real, "im": v.imag}
                         for r, t, ss in zip(R.ravel(), T.ravel(), s) for v in ss])


def root_locus_figure(table: pd.DataFrame):
    """One panel per tau_f: the poles as M^/m_s goes from its smallest to its largest value
    (colour), the upper half-plane, with the imaginary axis."""
    import matplotlib.colors as mcolors

    from .plots import finish_axes, plt

    taus = sorted(table.tau_f.unique())
    fig, axes = plt.subplots(1, len(taus), figsize=(3.4 * len(taus) + 1.2, 4.2), sharey=True, layout="constrained",
                             squeeze=False)
    norm = mcolors.Normalize(table.mass0_ratio.min(), table.mass0_ratio.max())
    for ax, tau in zip(axes[0], taus):
        g = table[(table.tau_f == tau) & (table.im >= 0)]
        sc = ax.scatter(g.re, g.im, c=g.mass0_ratio, cmap="viridis", norm=norm, s=9)
        ax.axvline(0, color="0.3", lw=0.8)
        ax.set_xlim(-80, 5)
        finish_axes(ax, "Re s (1/s)", "Im s (rad/s)" if ax is axes[0][0] else "", f"tau_f = {tau * 1e3:g} ms",
                    legend=False)
    fig.colorbar(sc, ax=axes[0].tolist(), label="M^ / m_s")
    fig.suptitle("Filtered AFC loop (mass fixed): root loci against M^/m_s (poles left of -80 1/s not shown)")
    return fig


PSD_LOOPS = {"passive": dict(controller="passive"), "pd": dict(controller="pd"), "pid": dict(controller="pid"),
             "lqi": dict(controller="lqi"), "hook": dict(controller="hook"),
             "afc (filtered, M^ fixed)": dict(controller="afc", mass="fixed")}
PSD_FREQS = np.logspace(np.log10(0.1), np.log10(80.0), 400)  # Hz: the band at 20 m/s is 0.22-57 Hz


def aw_psd_table(road_class="C", speed=20.0, loops=PSD_LOOPS, freqs=PSD_FREQS, base=None) -> pd.DataFrame:
    """Per loop and frequency: the a_w PSD on the ISO band of a class `road_class` road at `speed`
    (spectral.band_psd), and the a_w RMS accumulated up to that frequency (trapezoid in f); base
    as for z_plane_table."""
    from ..simulation import core
    from ..analysis import spectral
    from ..physics.params import LABELS, resolve_derived

    over = resolve_derived({**(base or {}), "disturbance.road.class": LABELS["disturbance.road.class"].index(road_class),
                            "disturbance.road.speed": speed})
    road = core.batch_params(over)[0].disturbance.road
    rows = []
    for label, kw in loops.items():
        lin, _ = linear.analyse(overrides=over, **kw)
        psd = spectral.band_psd(lin, road, freqs)["aw"][0]
        cum = np.sqrt(np.concatenate([[0.0], np.cumsum(0.5 * (psd[1:] + psd[:-1]) * np.diff(freqs))]))
        rows.append(pd.DataFrame({"controller": label, "road_class": road_class, "speed": speed, "f_hz": freqs,
                                  "psd_aw": psd, "aw_rms_below": cum}))
    return pd.DataFrame(pd.concat(rows, ignore_index=True))


def aw_psd_figure(table: pd.DataFrame):
    """The a_w PSD per loop, and the a_w RMS accumulated up to each frequency against the ISO
    2631-1 Annex C comfort bands (metrics.COMFORT): where a loop crosses into a band, and which
    frequencies put it there."""
    from ..simulation.metrics import COMFORT
    from .plots import finish_axes, plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    for label, g in table.groupby("controller", sort=False):
        line, = a1.loglog(g.f_hz, np.where(g.psd_aw > 0, g.psd_aw, np.nan), lw=1.2, label=label)
        a2.semilogx(g.f_hz, g.aw_rms_below, lw=1.2, color=line.get_color())
    top = table.aw_rms_below.max()
    for name, lo, _ in COMFORT:  # each band's lower edge (they overlap, as the standard gives them)
        if 0 < lo <= 1.3 * top:
            a2.axhline(lo, color="0.55", ls=":", lw=0.9)
            a2.annotate(name, (table.f_hz.min(), lo), xytext=(2, 2), textcoords="offset points", fontsize=7, color="0.35")
    finish_axes(a1, "frequency (Hz)", "a_w PSD ((m/s²)²/Hz)", "Wk-weighted body acceleration on the road's ISO band",
                legend=False)
    a1.grid(alpha=0.3, which="both")
    finish_axes(a2, "frequency (Hz)", "a_w RMS below f (m/s²)", "accumulated a_w against the ISO 2631-1 comfort bands",
                legend=False)
    fig.legend(*a1.get_legend_handles_labels(), loc="outside lower center", ncols=6, fontsize=8)
    fig.suptitle(f"Ride comfort, linearised loops on a class {table.road_class.iloc[0]} road at "
                 f"{table.speed.iloc[0]:g} m/s (spectral, band road)")
    return fig
