"""Figures: the paper's comparisons (figs 10-14) and robustness heatmaps."""
from __future__ import annotations

import textwrap

import matplotlib
import matplotlib.ticker
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"pd": dict(color="tab:red", label="PD"), "afc": dict(color="tab:blue", label="AFC + PD (ILC)"),
         "passive": dict(color="0.5", ls=":", label="passive"), "hook": dict(color="tab:green", label="hook")}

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


def wheel_figure(tr, kt: float, nominal_load: float, wheel_load: float):
    """The wheel side of the paper's scenario (trajectories.csv): wheel position with the road,
    the tyre's contact force F0 - k_t (z_u - z_r) over F_st (F0 the nominal load at the states'
    origin, model.static_wheel_load; at 0 a real tyre leaves the road, the paper's is bilateral),
    and the travel z_s - z_u."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8), layout="constrained")
    for ctrl, g in tr.groupby("controller", sort=False):
        style = STYLE.get(ctrl, {"label": ctrl, "color": "0.5"})
        axes[0].plot(g.t, g.zu, lw=1, **style)
        axes[1].plot(g.t, (nominal_load - kt * (g.zu - g.zr)) / wheel_load, lw=1, **style)
        axes[2].plot(g.t, g.zs - g.zu, lw=1, **style)
    g = tr[tr.controller == tr.controller.iloc[0]]
    axes[0].plot(g.t, g.zr, color="0.6", lw=0.8, label="road $z_r$")
    axes[1].axhline(0.0, color="tab:red", ls="--", lw=1, label="lift-off: contact force 0")
    for ax, ylabel, title in zip(axes, ("wheel position $z_u$ (m)", "tyre contact force / $F_{st}$",
                                        "suspension travel $z_s - z_u$ (m)"),
                                 ("wheel", f"tyre load (F_st = {wheel_load:.0f} N)", "working space")):
        finish_axes(ax, "time t (s)", ylabel, title)
    fig.suptitle("The paper's scenario, wheel side: passive, PD and AFC")
    return fig


# ---------------------------------------------------------------- robustness heatmaps

FAILED_COLOR = "#d9d9d9"


# Human names of the usual axes; others read as their last path component (or the derived
# axis's description). The paths themselves appear once, in the figure's caption.
HUMAN = {
    "vehicle.payload": "payload", "disturbance.constant.force": "constant force",
    "disturbance.harmonic.amplitude": "harmonic force amplitude", "disturbance.harmonic.freq": "harmonic frequency",
    "disturbance.road.speed": "speed", "disturbance.road.class": "ISO 8608 road class", "afc.mass0_ratio": "M^_0 / m_s",
    "afc.mass0": "M^_0", "afc.Ts": "sample period T_s", "afc.tau_f": "filter time constant tau_f",
    "actuator.f_max": "saturation F_max", "actuator.tau": "actuator lag tau_a", "actuator.bandwidth": "actuator bandwidth",
    "sensors.accel_bias": "accelerometer bias", "sensors.accel_noise": "accelerometer noise (RMS)",
    "sensors.force_bias": "force-sensor bias", "sensors.force_noise": "force-sensor noise (RMS)",
    "gains.kp": "K_p", "gains.kd": "K_d", "gains.ka": "K_a", "gains.ki": "K_i", "gains.A": "ILC A", "gains.B": "ILC B",
    "trial.A_T": "per-trial gain A_T", "trial.B_T": "per-trial gain B_T", "trial.f_Q": "Q's -3 dB point f_Q",
    "trial.t_l": "learning window start t_l", "trial.gamma": "forgetting factor gamma",
}


def axis_label(path: str) -> str:
    """'payload (kg)': a human name with the unit."""
    from ..physics.params import DERIVED, UNITS

    name = HUMAN.get(path) or (DERIVED[path][1].split(",")[0] if path in DERIVED else path.rpartition(".")[2].replace("_", " "))
    unit = UNITS.get(path, "")
    return f"{name} ({unit})" if unit and unit != "1" else name


def _base_value(base: dict, path: str):
    from ..physics.params import Params, get_path

    return base.get(path, get_path(Params(), path))


def steady_force(base: dict, force=None, payload=None):
    """F* = (F_c + w m_p g)(1 + k_s/k_t) + k_s r: the actuator force that holding the reference
    takes against a constant force F_c and a payload m_p (docs/MODEL.md 8.4); arrays broadcast."""
    v = lambda path: float(_base_value(base, path))
    force = v("disturbance.constant.force") if force is None else np.asarray(force, float)
    payload = v("vehicle.payload") if payload is None else np.asarray(payload, float)
    ks, kt = v("vehicle.ks"), v("vehicle.kt")
    return (force + v("vehicle.payload_weight") * payload * v("vehicle.g")) * (1 + ks / kt) + ks * v("reference.height")


def capacity_force(base: dict, payload):
    """The constant force beyond which no controller holds the reference: F* = F_max solved for F_c
    (F* is linear in F_c with slope 1 + k_s/k_t)."""
    slope = 1 + float(_base_value(base, "vehicle.ks")) / float(_base_value(base, "vehicle.kt"))
    return (float(_base_value(base, "actuator.f_max")) - steady_force(base, 0.0, payload)) / slope


CAPACITY_AXES = ("disturbance.constant.force", "vehicle.payload", "actuator.f_max")


def capacity_margin(base: dict, x: str, y: str, xs, ys):
    """F_max - F* on a map's (len(ys), len(xs)) grid, or None where F_max is infinite or no axis
    moves F* or F_max. Linear in each of its axes, so its 0 contour is the line itself."""
    if not {x, y} & set(CAPACITY_AXES):
        return None
    X, Y = np.meshgrid(np.asarray(xs, float), np.asarray(ys, float))
    at = lambda path: X if path == x else Y if path == y else None
    f_max = at("actuator.f_max")
    f_max = float(_base_value(base, "actuator.f_max")) * np.ones_like(X) if f_max is None else f_max
    if not np.all(np.isfinite(f_max)):
        return None
    return f_max - steady_force(base, at("disturbance.constant.force"), at("vehicle.payload"))


def stability_margin(ctrl, base: dict, x: str, y: str, xs, ys):
    """The linearised loop's growth rate on a map's (len(ys), len(xs)) grid (docs/MODEL.md 8.5,
    M^ fixed at its start): ln(rho)/T_s for the sampled loop, the largest real part of a pole
    otherwise (1/s). Its 0 contour is where the loop becomes unstable."""
    from .. import linear

    X, Y = np.meshgrid(np.asarray(xs, float), np.asarray(ys, float))
    over = {**base, x: X.ravel(), y: Y.ravel()}
    _, m = linear.analyse(ctrl.controller, loop=ctrl.loop, mass="fixed", outer=ctrl.outer, overrides=over)
    rate = m["growth_rate"] if ctrl.sampled else m["max_real_pole"]
    return np.asarray(rate, float).reshape(X.shape)


LOG_SPAN = 30  # a magnitude whose map spans more than this factor gets a log colour scale
MAX_PANELS_PER_ROW = 3  # a map of more controllers wraps onto rows of equal length
DIVERGING = "RdBu_r"
STATE_COLORS = ("#c44e52", "#4c9a5b")  # no, yes
CAPACITY_COLOR, LIMIT_COLOR, STABILITY_COLOR = "#ff7f0e", "#e377c2", "#17becf"


def colour_scale(values, info, clip=None):
    """(norm, cmap, note) chosen for what the values are (metrics.Metric.kind): a log scale for a
    magnitude spanning more than LOG_SPAN, a diverging one about a signed metric's centre when
    the values lie on both sides of it, categorical colours for two states."""
    import matplotlib.colors as mcolors

    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if clip is not None and finite.size:
        hi = float(np.percentile(finite, clip))
    if info.kind == "state" and finite.size and np.all(np.isin(finite, (0.0, 1.0))):
        return mcolors.BoundaryNorm([-0.5, 0.5, 1.5], 2), mcolors.ListedColormap(STATE_COLORS), "two states"
    if info.kind == "ratio" and finite.size and lo > 0:  # symmetric in log about 1: 0.5 and 2 equally strong
        r = max(abs(np.log(lo)), abs(np.log(hi)), 1e-3)
        return mcolors.TwoSlopeNorm(1.0, np.exp(-r), np.exp(r)), DIVERGING, "diverging about 1"
    if info.kind == "signed" and lo < info.centre < hi:
        dev = np.abs(finite - info.centre)
        small = np.percentile(dev[dev > 0], 10) if np.any(dev > 0) else 1.0
        if info.centre == 0 and dev.max() / small > LOG_SPAN ** 2:  # decades on a side: symmetric log about 0
            top = max(-lo, hi)
            return mcolors.SymLogNorm(small, vmin=-top, vmax=top, base=10), DIVERGING, \
                f"diverging symmetric log about 0 (linear within ±{small:.2g})"
        return mcolors.TwoSlopeNorm(info.centre, lo, hi), DIVERGING, f"diverging about {info.centre:g}"
    if info.kind == "fraction" and lo >= 0 and hi <= 1:
        return mcolors.Normalize(0.0, 1.0), "viridis", "linear scale 0 to 1"
    if info.kind == "magnitude" and lo > 0 and hi / lo > LOG_SPAN:
        return mcolors.LogNorm(lo, hi), "viridis", "log scale"
    return mcolors.Normalize(lo, hi if hi > lo else lo + 1), "viridis", "linear scale"


def metric_label(metric: str, note: str = "") -> str:
    """'largest track error after 2 s (m), log scale': words and unit from the declaration."""
    from ..simulation.metrics import declared

    info = declared(metric)
    unit = info.unit.replace("^2", "²") if info.unit not in ("", "1") else ""
    return info.words + (f" ({unit})" if unit else "") + (f", {note}" if note else "")


def cell_table(df, x, y, metric, reduce):
    """Reduce `metric` over all other axes per (x, y) cell; failed: any scenario in the cell not ok."""
    g = df.assign(_bad=df.status != "ok", _v=df[metric].where(df.status == "ok")).groupby([y, x])
    val = getattr(g["_v"], reduce)().unstack()
    bad = g["_bad"].any().unstack().reindex_like(val).fillna(True).astype(bool)  # missing cells count as failed
    return val.columns.to_numpy(), val.index.to_numpy(), val.to_numpy(), bad.to_numpy()


def _contour(ax, xs, ys, field, level, **style):
    """The `level` contour of field where it crosses inside the map; whether it was drawn."""
    f = np.asarray(field, float)
    if not (np.nanmin(f) < level < np.nanmax(f)) or min(len(xs), len(ys)) < 2:
        return False
    ax.contour(xs, ys, f, levels=[level], **style)
    return True


def _colorbar(fig, mesh, ax, clip, bands=()):
    """A colour bar; a diverging one gets ticks on both sides of its centre (the automatic ones can
    leave the short side bare); `bands` (metrics.Metric.bands) are marked at their lower edges, named
    on the bar's left."""
    import matplotlib.colors as mcolors

    cb = fig.colorbar(mesh, ax=ax, shrink=0.9, extend="max" if clip is not None else "neither")
    norm = mesh.norm
    if isinstance(norm, mcolors.TwoSlopeNorm):
        cb.set_ticks(np.unique(np.r_[np.linspace(norm.vmin, norm.vcenter, 3), np.linspace(norm.vcenter, norm.vmax, 4)]))
        cb.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.3g"))
    edges = [(name, lo) for name, lo, _ in bands if norm.vmin < lo < norm.vmax]
    if edges:
        for _, lo in edges:
            cb.ax.axhline(lo, color="white", lw=1.2)
        side = cb.ax.secondary_yaxis("left")
        side.set_yticks([lo for _, lo in edges], [f"{name} > {lo:g}" for name, lo in edges], fontsize=6)
    return cb


def heatmap_figure(spec, df, metric, title=None, ratio_to=None):
    """One panel per controller; ratio_to: a controller label, whose cells divide the others'
    (a ratio map, diverging about 1)."""
    import matplotlib.colors as mcolors
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from ..simulation.metrics import Metric, declared
    from ..physics.params import LABELS

    x, y, red = spec.plot["x"], spec.plot["y"], spec.plot["reduce"]
    df = df.assign(**{a: df[a].map(LABELS[a].index) for a in (x, y) if a in LABELS})  # letters -> positions
    uneven = {a: np.sort(df[a].unique()) for a in (x, y) if a not in LABELS and _uneven(df[a].unique())}
    df = df.assign(**{a: np.searchsorted(v, df[a]) for a, v in uneven.items()})  # uneven values -> positions
    labels = [c.label for c in spec.controllers]
    cells = {lab: cell_table(df[df.controller == lab], x, y, metric, red) for lab in labels}
    info = declared(metric)
    if ratio_to is not None:
        ref = cells[ratio_to]
        cells = {lab: (xs, ys, val / ref[2], bad | ref[3]) for lab, (xs, ys, val, bad) in cells.items() if lab != ratio_to}
        labels = list(cells)
        info = Metric("1", f"{info.words} / {ratio_to}'s", "ratio", centre=1.0)
    clip, per_panel = spec.plot.get("clip"), spec.plot.get("scale") == "panel"
    masked = {lab: np.where(c[3], np.nan, c[2]) for lab, c in cells.items()}
    empty = [lab for lab in labels if (~cells[lab][3]).any() and not np.isfinite(masked[lab]).any()]  # ok, no values
    if empty and len(empty) < len(labels):  # a metric the controller does not have (M^ under PID): no panel
        labels = [lab for lab in labels if lab not in empty]
    shared = colour_scale(np.concatenate([masked[lab].ravel() for lab in labels]), info, clip)
    rows = -(-len(labels) // MAX_PANELS_PER_ROW)  # more panels than fit a row wrap onto even rows
    cols = -(-len(labels) // rows)
    fig, grid = plt.subplots(rows, cols, figsize=(4.6 * cols + 1.2 + 0.8 * per_panel * cols, 4.4 * rows),
                             squeeze=False, sharey=True, layout="constrained")
    for ax in grid.ravel()[len(labels):]:
        ax.remove()
    axes = [list(grid.ravel()[:len(labels)])]  # the panels in reading order
    mesh, drawn = None, set()
    scale_note = ("own scale per panel" if per_panel else "one scale for all panels") + (
        f", clipped at the {clip:g}th percentile" if clip is not None else "")
    label_of = lambda note: textwrap.fill(metric_label(metric, note) if ratio_to is None else f"{info.words}, {note}", 48)
    for ax, lab in zip(axes[0], labels):
        xs, ys, val, bad = cells[lab]
        norm, cmap, note = colour_scale(masked[lab], info, clip) if per_panel else shared
        ax.set_facecolor("white")
        mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(masked[lab]), norm=norm, cmap=cmap, shading="nearest")
        if bad.any():
            ax.pcolor(xs, ys, np.ma.masked_where(~bad, np.ones_like(val)), hatch="xx", cmap=mcolors.ListedColormap(
                [FAILED_COLOR]), edgecolor="0.45", lw=0, shading="nearest")
        zero = (masked[lab] == 0) & ~bad
        if info.kind == "fraction" and zero.any() and (masked[lab] > 0).any():  # none at all, not just little
            X, Y = np.meshgrid(xs, ys)
            ax.scatter(X[zero], Y[zero], s=6, color="white", marker="o", lw=0, zorder=3)
            drawn.add("zero")
        elif info.kind == "fraction" and zero.any() and zero.sum() == (~bad).sum():
            ax.text(0.5, 0.5, "0 in every cell", transform=ax.transAxes, ha="center", va="center", color="white",
                    fontsize=10)
        if info.kind in ("signed", "ratio") and note.startswith("diverging"):
            if _contour(ax, xs, ys, masked[lab], info.centre, colors="k", linewidths=1.2):
                drawn.add("centre")
        thr = spec.plot["threshold"]
        if thr and ratio_to is None:
            tx, ty, tv, tb = cell_table(df[df.controller == lab], x, y, thr[0], red)
            tv = np.where(tb, np.nanmax(tv[np.isfinite(tv)], initial=thr[1]) * 10 + 1, tv)
            if _contour(ax, tx, ty, tv, thr[1], colors="white", linewidths=1.6, linestyles="--"):
                drawn.add("threshold")
        base = {**spec.base, **next(c.base for c in spec.controllers if c.label == lab)}
        value = lambda a, v: uneven[a][np.asarray(v, int)] if a in uneven else v
        margin = capacity_margin(base, x, y, value(x, xs), value(y, ys)) if spec.plot.get("capacity") is not False else None
        if margin is not None and _contour(ax, xs, ys, margin, 0.0, colors=CAPACITY_COLOR, linewidths=1.8):
            drawn.add("capacity")
        if spec.plot.get("stability"):
            ctrl = next(c for c in spec.controllers if c.label == lab)
            rate = stability_margin(ctrl, base, x, y, value(x, xs), value(y, ys))
            if _contour(ax, xs, ys, rate, 0.0, colors=STABILITY_COLOR, linewidths=2.2, linestyles=":"):
                drawn.add("stability")
        if info.limit is not None and ratio_to is None:
            limit = float(_base_value(base, info.limit))
            if np.isfinite(limit) and _contour(ax, xs, ys, masked[lab], limit, colors=LIMIT_COLOR, linewidths=1.6,
                                               linestyles="-."):
                drawn.add(("limit", limit))
        if per_panel and note != "two states":
            cb = _colorbar(fig, mesh, ax, clip, info.bands)
            cb.set_label(label_of(note), fontsize=8)
        ax.set_title(lab if ratio_to is None else f"{lab} / {ratio_to}")
        ax.set_xlabel(axis_label(x))
        for a, v, setscale in ((x, xs, ax.set_xscale), (y, ys, ax.set_yscale)):
            if a not in LABELS and a not in uneven and _geometric(v):  # a logspace axis reads best on a log scale
                setscale("log")
        for a, ticks, setter in ((x, xs, ax.set_xticks), (y, ys, ax.set_yticks)):
            if a in LABELS:
                setter(ticks, [LABELS[a][int(i)] for i in ticks])
            elif a in uneven:  # one column per value, labelled with it
                setter(ticks, [f"{uneven[a][int(i)]:g}" for i in ticks])
    for row in grid:
        row[0].set_ylabel(axis_label(y))
    note = shared[2]
    if not per_panel and note != "two states":
        cb = _colorbar(fig, mesh, axes[0], clip, info.bands)
        cb.set_label(label_of(note) + (f",\n{red} over the other axes" if _n_axes(spec) > 2 else ""))
    failed = sorted(set(df.status[df.status != "ok"])) if "status" in df else []
    handles = [Patch(facecolor=FAILED_COLOR, hatch="xx", edgecolor="0.45", label=f"failed ({', '.join(failed)})")
               ] if any(cells[lab][3].any() for lab in labels) else []
    if note == "two states":  # only the states present
        present = set(np.concatenate([v[np.isfinite(v)] for v in masked.values()]).tolist())
        handles += [Patch(facecolor=STATE_COLORS[int(s)], label=("" if s else "not ") + info.words) for s in (1.0, 0.0)
                    if s in present]
    if "centre" in drawn:
        handles.append(Line2D([], [], color="k", lw=1.2, label=f"{'ratio' if ratio_to else metric} = {info.centre:g}"))
    if "threshold" in drawn:
        m, v = spec.plot["threshold"]
        handles.append(Line2D([], [], color="white", ls="--", lw=1.6, label=f"{m} = {v:g}"))
    if "zero" in drawn:
        handles.append(Line2D([], [], color="white", marker="o", ls="", ms=4, markeredgecolor="0.3",
                              label=f"exactly 0 ({metric})"))
    if "capacity" in drawn:
        handles.append(Line2D([], [], color=CAPACITY_COLOR, lw=1.8, label="actuator capacity F* = F_max"))
    if "stability" in drawn:
        handles.append(Line2D([], [], color=STABILITY_COLOR, ls=":", lw=2.2, label="linear stability edge"))
    for item in sorted(d for d in drawn if isinstance(d, tuple)):
        handles.append(Line2D([], [], color=LIMIT_COLOR, ls="-.", lw=1.6, label=f"{info.limit} = {item[1]:g} {info.unit}"))
    leg = fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8, facecolor="0.8",
                     title=f"colour: {metric}{' ratio' if ratio_to else ''}, {scale_note}; x: {x}, y: {y}", title_fontsize=7)
    leg.get_frame().set_edgecolor("0.5")
    fig.suptitle(f"{spec.name}: {title or declared(metric).words}" + (f", relative to {ratio_to}" if ratio_to else ""))
    return fig


def _uneven(v) -> bool:
    """Axis values neither evenly nor geometrically spaced (gamma = 0, 0.02, 0.05, 0.1, ...): drawn
    one column per value, labelled, since cells centred on them would have unequal widths."""
    v = np.sort(np.asarray(v, float))
    if v.size < 3 or not np.all(np.isfinite(v)):
        return False
    d = np.diff(v)
    return not np.allclose(d, d[0], rtol=1e-6) and not _geometric(v)


def _geometric(v) -> bool:
    v = np.asarray(v, float)
    return v.size > 2 and bool(np.all(v > 0)) and v[-1] / v[0] >= 10 and np.allclose(np.diff(np.log(v)), np.log(v[1] / v[0]))


def _n_axes(spec):
    return len(spec.samples["ranges"]) if spec.samples else len(spec.axes)


def scatter_figure(spec, df, metric):
    """Random or 1-axis sweeps: metric against the first axis, failed points marked."""
    x = spec.plot["x"]
    fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
    for c in spec.controllers:
        g = df[df.controller == c.label]
        ok = g.status == "ok"
        ax.plot(g[x][ok], g[metric][ok], ".", ms=4, label=c.label)
        if (~ok).any():
            ax.plot(g[x][~ok], np.zeros((~ok).sum()), "x", color="k", label=f"{c.label}: failed")
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(metric_label(metric))
    ax.legend(fontsize=8)
    ax.set_title(f"{spec.name}: {metric}")
    return fig


def scenario_label(values: dict) -> str:
    """'payload 300 kg, constant force 5000 N': a scenario by the values of its varying parameters."""
    from ..physics.params import LABELS, UNITS

    def one(path, v):
        name = axis_label(path).split(" (")[0]
        if path in LABELS and not isinstance(v, str):
            v = LABELS[path][int(v)]
        unit = UNITS.get(path, "")
        return f"{name} {v:g}" + (f" {unit}" if unit and unit != "1" else "") if not isinstance(v, str) else f"{name} {v}"
    return ", ".join(one(k, v) for k, v in values.items())


def trajectories_figure(tr, labels=None):
    """Body travel and track error of the scenarios a sweep kept trajectories for, and AFC's mass
    estimate M^(t) where a kept scenario learns one; labels: {scenario index: its parameter values in
    words} for the legend (default: the index)."""
    estimate = "mhat" in tr and any(np.nanmax(g.mhat) > np.nanmin(g.mhat) for _, g in tr.groupby(["controller", "scenario"])
                                    if np.isfinite(g.mhat).any())  # a learned estimate; a fixed one is in the legend
    fig, axes = plt.subplots(1, 2 + estimate, figsize=(11 + 4.5 * estimate, 3.8), layout="constrained")
    a1, a2 = axes[:2]
    for (label, i), g in tr.groupby(["controller", "scenario"], sort=False):
        line, = a1.plot(g.t, g.zs, lw=1, label=f"{label}: " + (labels[i] if labels and i in labels else f"#{i}"))
        a2.plot(g.t, g.e, lw=1)
        if estimate and np.isfinite(g.mhat).any():
            axes[2].plot(g.t, g.mhat, lw=1, color=line.get_color())
    a1.set_ylabel("body travel $z_s$ (m)")
    a2.set_ylabel("track error $e$ (m)")
    if estimate:
        axes[2].set_ylabel("AFC's mass estimate $\\hat M$ (kg)")
    for a in axes:
        a.set_xlabel("time t (s)")
        a.grid(alpha=0.3)
    fig.legend(*a1.get_legend_handles_labels(), loc="outside lower center", fontsize=7,
               ncols=(2 + estimate) if labels else 6)  # one column of long labels per panel
    return fig


def save_heatmap(spec, df, metric, out, title=None, positive=None, written=None):
    """heatmap_<metric>.png/svg; with plot.ratio_to, also heatmap_<metric>_vs_<label>.png/svg for
    a magnitude that controller never has at 0 (the other controllers' cells divided by its own).

    df: the scenarios, or what reduce.sweep makes of them (one row per cell and status; a scatter's
    sample: every failed scenario and about 1 in `df.attrs["stride"]` ok ones); positive: whether the ratio_to controller has
    the metric > 0 in every ok scenario (None: read off df's rows); written: a list the PNGs' paths are appended to."""
    from ..simulation.metrics import declared

    grid = not spec.samples and spec.plot["y"] is not None
    drawer = heatmap_figure if grid else scatter_figure
    fig = heatmap_figure(spec, df, metric, title) if grid else scatter_figure(spec, df, metric)
    if not grid and df.attrs.get("stride", 1) > 1:
        fig.text(0.01, 0.01, f"about 1 in {df.attrs['stride']} ok scenarios drawn, every failed one", fontsize=7,
                 color="0.35")
    command = file_command(spec)
    written = [] if written is None else written
    written.append(_save(fig, out / f"heatmap_{metric}", drawer, command))
    ref = spec.plot.get("ratio_to")
    if positive is None and ref is not None:
        positive = bool((df[(df.controller == ref) & (df.status == "ok")][metric] > 0).all())
    if grid and ref is not None and declared(metric).kind == "magnitude" and positive:
        written.append(_save(heatmap_figure(spec, df, metric, title, ratio_to=ref), out / f"heatmap_{metric}_vs_{ref}",
                             drawer, command))
    return fig


def file_command(spec) -> str:
    """The command that writes a sweep or ILC file's figures."""
    return f"python -m afcjax.{'ilc' if getattr(spec, 'trials', 0) else 'sweep'} {spec.file}"


def _save(fig, stem, drawer, command):
    from .stamp import save_png

    save_png(fig, stem.with_suffix(".png"), drawer, command)
    fig.savefig(stem.with_suffix(".svg"), dpi=110)
    plt.close(fig)
    return stem.with_suffix(".png")



# ---------------------------------------------------------------- tuning

def convergence_figure(hist, names, bounds=None):
    """Objective and gains (over their start, log scale: they are tuned in log space) per
    iteration; bounds {gain: (start, lo, hi)} draws each gain's bounds in its colour, dashed, and
    names in the legend the gains whose best iterate (the tuned gains) sits on one."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    a1.plot(hist.iteration, hist.objective, "o-", ms=3)
    a1.set_yscale("log")
    a1.set_xlabel("iteration")
    a1.set_ylabel("objective")
    a1.set_title("objective")
    a1.grid(alpha=0.3)
    for g in names:
        ratio = hist[g] / hist[g].iloc[0]
        line, = a2.plot(hist.iteration, ratio, label=g)
        if bounds and g in bounds:
            start, lo, hi = bounds[g]
            edges = [b / start for b in (lo, hi)]
            a2.hlines(edges, hist.iteration.iloc[0], hist.iteration.iloc[-1], colors=line.get_color(), linestyles="--",
                      lw=0.9, alpha=0.8)
            end = float(ratio.loc[hist.objective.idxmin()])  # the best iterate: what tuned.yaml holds
            if any(abs(np.log(end / e)) < 1e-6 for e in edges):
                line.set_label(f"{g} (tuned value on its bound)")
    a2.set_yscale("log")
    finish_axes(a2, "iteration", "gain / start (log)", "gains; dashed: each gain's bounds" if bounds else "gains")
    return fig


def finish_axes(ax, xlabel, ylabel, title, legend=True):
    """Labels, title, a light grid and a small legend: the common end of a line figure's axes."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8)


def tune_comparison_figure(runs, cost_paper, cost_tuned, how):
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.4), layout="constrained")
    for (key, label), ax in zip((("zs", "body travel $z_s$ (m)"), ("fa", "actuator force $F_a$ (N)"),
                                 ("e", "track error $e$ (m)")), axes.flat):
        for name, r in runs.items():
            ax.plot(r.t, r.traj[key][0], label=f"{name} gains", lw=1.1)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes.flat[3]
    ax.plot(np.sort(cost_paper)[::-1], "o-", ms=3, label="paper gains")
    ax.plot(np.sort(cost_tuned)[::-1], "o-", ms=3, label="tuned gains")
    ax.set_yscale("log")
    ax.set_xlabel("scenario in the batch (sorted, worst first)")
    ax.set_ylabel("scenario cost")
    ax.set_title(f"robustness over the batch ({how} aggregate)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("nominal scenario: paper vs tuned gains")
    return fig


# ---------------------------------------------------------------- iteration-domain learning

MAX_LINES = 12  # learning curves: one line per scenario up to this many, else a band


def _mass_over_trials(ax, groups, lines):
    """M^_j across trials: per scenario its mean over the run with the band from its minimum to its
    maximum (lines), or per controller the median of the means with their 10-90% band (many) over
    the runs still going: an M^ has no worse direction to count a failed run as."""
    for k, (label, g) in enumerate(groups):
        if lines:
            for i, (s, h) in enumerate(g.groupby("scenario", sort=False)):
                h = h.sort_values("trial")
                n = len(ax.lines)
                line, = ax.plot(h.trial, h.mhat_mean, marker="os^vDx"[n % 6], ms=3.5, mfc="none",
                                ls=("-", "--", "-.", ":")[n % 4], lw=1.2)
                ax.fill_between(h.trial, h.mhat_min, h.mhat_max, color=line.get_color(), alpha=0.12, lw=0)
        else:
            q = g.pivot(index="trial", columns="scenario", values="mhat_mean").quantile([0.1, 0.5, 0.9], axis=1).T
            ax.fill_between(q.index, q[0.1], q[0.9], color=f"C{k}", alpha=0.25, lw=0)
            ax.plot(q.index, q[0.5], "-", color=f"C{k}", lw=1.5)
    ax.axhline(0.0, color="tab:red", ls="--", lw=0.9)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    finish_axes(ax, "trial j", "mass estimate M^_j (kg); dashed: 0", "M^_j: mean over the run, " + (
                "min-max shaded" if lines else "median, 10-90% of runs not failed"), legend=False)


def learning_curves_figure(df, name):
    """Error against trial on a log scale: e_rms and e_max_after_2s, one line per scenario (few
    scenarios) or per controller the median with its 10-90% band (many), a failed run counting as
    the worst value from its failure on, with the share failed (dotted, right axis); failed trials
    end a line."""
    mass = {"mhat_mean", "mhat_min", "mhat_max"} <= set(df)  # learning.parquet has them
    fig, axes = plt.subplots(1, 2 + mass, figsize=(10.5 + 5 * mass, 3.8), layout="constrained")
    from ..simulation.metrics import declared

    groups = list(df.groupby("controller", sort=False))
    lines = sum(g.scenario.nunique() for _, g in groups) <= MAX_LINES
    if mass:
        _mass_over_trials(axes[2], groups, lines)
    axes = axes[:2]
    failed_axes = {}
    for ax, metric in zip(axes, ("e_rms", "e_max_after_2s")):
        for k, (label, g) in enumerate(groups):
            wide = g.pivot(index="trial", columns="scenario", values=metric)
            color = f"C{k}"
            if lines:
                status = g.pivot(index="trial", columns="scenario", values="status")
                for s in wide.columns:
                    text = label if wide.shape[1] == 1 else f"{label} #{s}"
                    bad = status[s] != "ok"
                    if bad.any():  # mark where learning failed, at the last trial that ran
                        first = int(bad.idxmax())
                        text += f" ({status[s][first]} at trial {first})"
                    n_drawn = len(ax.lines)  # a style per line, so that equal curves stay visible
                    line, = ax.plot(wide.index, wide[s], marker="os^vDx"[n_drawn % 6], ms=3.5, mfc="none",
                                    ls=("-", "--", "-.", ":")[n_drawn % 4], lw=1.2, label=text)
                    last = wide[s].last_valid_index()  # the failing trial itself where it has values (M^ <= 0)
                    if bad.any() and last is not None:
                        ax.plot(last, wide[s][last], "X", ms=9, color=line.get_color())
            else:  # a failed run counts as the worst value from its failure on (no survivor bias)
                worst = wide.fillna(np.inf)
                with np.errstate(invalid="ignore"):  # interpolating next to inf: inf - inf
                    q = worst.quantile([0.1, 0.5, 0.9], axis=1).T.replace(np.inf, np.nan)
                share = wide.isna().mean(axis=1)
                ax.fill_between(q.index, q[0.1], q[0.9], color=color, alpha=0.25, lw=0)
                ax.plot(q.index, q[0.5], "-", color=color, lw=1.5, label=f"{label}: median, 10-90% of {wide.shape[1]}"
                        + (f" (a failed run counts as worst; {share.iloc[-1]:.0%} failed by the last trial)"
                           if share.iloc[-1] > 0 else ""))
                if share.iloc[-1] > 0:
                    failed_axes = failed_axes if failed_axes.get(ax) else {**failed_axes, ax: ax.twinx()}
                    failed_axes[ax].step(share.index, 100 * share, where="post", color=color, ls=":", lw=1.2)
                    failed_axes[ax].set_ylabel("failed runs (%, dotted)")
                    failed_axes[ax].set_ylim(0, 100)
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        finish_axes(ax, "trial j", f"{declared(metric).words} (m)", metric, legend=lines and ax is axes[0])
    if lines and len(axes[0].get_legend_handles_labels()[0]) > 6:
        axes[0].legend(fontsize=6, ncols=2)
    if not lines:  # the bands' legend below both panels, clear of the failed-share axes
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", fontsize=8)
    fig.suptitle(f"{name}: learning over trials (mass ilc-trial)")
    return fig


# ---------------------------------------------------------------- trade-off fronts

FRONT_LABELS = {"spectral_aw": "comfort: a_w RMS (m/s²)", "spectral_accel_rms": "body acceleration RMS (m/s²)",
                "spectral_tyre_load_rms": "road holding: dynamic tyre load RMS / F_st",
                "spectral_travel_rms": "working space: travel RMS (m)", "power_mean": "actuator power, mean (W)"}


def front_figure(points, settings, title):
    """Tuning objectives (rational road, or the file's simulated batch), then where the file asks
    for them the spectral points refined by simulated steps on its batch, and the points re-simulated
    on the held-out set; colour: the weight on the first objective."""
    from ..analysis.front import simulated
    from ..simulation.metrics import SIMULATED_OF

    # a simulated front's objectives read as their spectral counterparts
    labels = {**FRONT_LABELS, **{sim: FRONT_LABELS[spec] for spec, sim in SIMULATED_OF.items() if spec in FRONT_LABELS}}
    obj = settings.objectives
    x, y = obj[1], obj[0]
    sim = lambda m: SIMULATED_OF.get(m, m)  # noqa: E731
    # (x column, y column, title, axis-label note, prefix of the feasible / nondominated flags)
    panels = [(x, y, "tuning: simulated, the file's road batch" if simulated(obj) else "tuning: rational road", "", "")]
    if f"ref_{sim(x)}" in points:
        panels.append((f"ref_{sim(x)}", f"ref_{sim(y)}", "refined by simulated steps on the file's road batch",
                       " (simulated)", "ref_"))
    if f"val_{sim(x)}" in points and f"val_{sim(y)}" in points:
        refined = f"ref_{sim(x)}" in points  # the refined gains are the ones validated
        panels.append((f"val_{sim(x)}", f"val_{sim(y)}", "validation of the refined gains: simulated, held-out set"
                       if refined else "validation: simulated, held-out set",
                       " (held-out)" if simulated(obj) else " (simulated)", "ref_" if refined else ""))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 + 5.5 * (len(panels) - 1), 4.8), squeeze=False,
                             layout="constrained")
    front = points[points.kind == "front"]
    anchors = points[points.kind == "anchor"]
    for ax, (cx, cy, what, note, flag) in zip(axes[0], panels):
        ok = front[f"{flag}feasible"].astype(bool)
        feas = front[ok]
        sc = ax.scatter(feas[cx], feas[cy], c=feas[f"w_{y}"], cmap="viridis", vmin=0, vmax=1, s=36, edgecolor="k",
                        zorder=3, label="feasible point")
        bad = front[~ok]
        if len(bad):
            ax.scatter(bad[cx], bad[cy], marker="x", color="tab:red", zorder=3, label="infeasible (breaks a limit)")
        nd = front[front[f"{flag}nondominated"].astype(bool)].sort_values(f"{flag}{sim(x)}" if flag else x)
        ax.plot(nd[cx], nd[cy], color="0.3", lw=1, zorder=2,
                label="non-dominated" + ("" if flag else ", in the tuning's order"))
        ax.scatter(anchors[cx], anchors[cy], marker="*", s=120, color="tab:orange", edgecolor="k", zorder=4,
                   label="anchors (one objective each)")
        ax.set_xlabel(labels.get(x, x) + note)
        ax.set_ylabel(labels.get(y, y) + note)
        ax.set_title(what, fontsize=9)
        ax.ticklabel_format(useOffset=False)  # a narrow front reads in its own units, not as an offset
        ax.grid(alpha=0.3)
    fig.colorbar(sc, ax=axes[0, -1], label=f"weight on {y}")
    axes[0, 0].legend(fontsize=7)
    if settings.limits:  # on the worst lane, while the axes show the batch's aggregate: a note, not a line
        from ..simulation.metrics import declared

        unit = lambda k: "" if declared(k).unit in ("", "1") else f" {declared(k).unit}"  # noqa: E731
        note = ", ".join(f"{k} <= {v:g}{unit(k)}" for k, v in settings.limits)
        axes[0, 0].set_title(f"{axes[0, 0].get_title()}\n{textwrap.fill('hard limits on the worst lane: ' + note, 70)}",
                             fontsize=8)
    fig.suptitle(title, fontsize=10)
    return fig
