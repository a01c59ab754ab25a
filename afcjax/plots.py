"""Figures: the paper's comparisons (figs 10-14) and robustness heatmaps."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"pd": dict(color="tab:red", label="PD"), "afc": dict(color="tab:blue", label="AFC + PD (ILC)"),
         "passive": dict(color="0.5", ls=":", label="passive")}

# name, quantity, y label, time window (s)
PAPER_FIGURES = [
    ("fig10_body_travel", "zs", "body travel $z_s$ (m)", None),
    ("fig11_body_accel_closeup", "accel", "body acceleration $\\ddot z_s$ (m/s$^2$)", (0.0, 2.0)),
    ("fig12_body_accel_road", "accel", "body acceleration $\\ddot z_s$ (m/s$^2$)", (4.0, 11.0)),
    ("fig13_actuator_force", "fa", "actuator force $F_a$ (N)", None),
    ("fig14_track_error", "e", "track error $e = r - z_s$ (m)", None),
]
TITLES = {
    "fig10_body_travel": "Fig. 10: body travel, PD vs AFC",
    "fig11_body_accel_closeup": "Fig. 11: body acceleration, close-up",
    "fig12_body_accel_road": "Fig. 12: body acceleration over the bump and hole",
    "fig13_actuator_force": "Fig. 13: actuator force",
    "fig14_track_error": "Fig. 14: track error",
}


def paper_figure(name, key, ylabel, window, t, trajs: dict, reference=None, road=None):
    """One paper-style figure comparing controllers; trajs: controller -> {quantity: (n_t,)}."""
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    sel = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    for ctrl in ("pd", "afc"):
        if ctrl in trajs:
            ax.plot(t[sel], trajs[ctrl][key][sel], lw=1.2, **STYLE[ctrl])
    if key == "zs" and reference is not None:
        ax.axhline(reference, color="k", ls="--", lw=0.8, label="reference 0.04 m")
    if key == "zs" and road is not None:
        ax.plot(t[sel], road[sel], color="0.6", lw=0.8, label="road $z_r$")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(TITLES.get(name, name))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig
