"""The ride figures a vehicle-dynamics engineer expects (docs/MODEL.md 8.1-8.2):

- road_psd.png: the generated road's displacement PSD on log-log axes over the ISO 8608 classes;
- comfort_vs_holding.png: aw against the windowed tyre-load RMS, one point per scenario of a ride sweep;
- trace_class_c.png: z_r, z_s, z_u, the tyre contact force (lift-off), travel and F_a on a class C road at 20 m/s;
- response_psd.png: PSDs of the body acceleration and the tyre load for passive, PD and AFC.

    python -m afcjax.ride_report [--sweep results/ride] [--out results/ride] [--redraw]

Each figure is drawn from a table written beside it (road_psd.csv, comfort_vs_holding.csv,
trace.parquet, response_psd.csv); --redraw draws them again from those, simulating nothing.
"""
from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy.signal import welch

from . import cli
from .files import io
from .physics import params as P, roads
from .reports import plots, stamp
from .simulation.core import simulate

plt = plots.plt
CONTROLLERS = ("passive", "pd", "afc")
TRACE = {"disturbance.harmonic.on": 0.0, "tyre.unilateral": 1.0, "disturbance.road.speed": 20.0}
COMMAND = "python -m afcjax.ride_report"
COMFORT_COLUMNS = ["controller", "status", "ride_tyre_load_rms", "aw"]  # what comfort_vs_holding_figure draws
TRACE_KEYS = ("zr", "zs", "zu", "fa")  # what trace_figure draws, in its window


def road_profile(seed=0, gd0=256e-6, length=5000.0, dx=0.05):
    """z(x) of one seed's road in numpy, from its lines (the sum written out)."""
    import jax.numpy as jnp

    road = P.Road(seed=jnp.float64(seed), gd0=jnp.float64(gd0), waviness=jnp.float64(2.0))
    n, a, ph = (np.asarray(v).ravel() for v in roads.iso_lines(road, P.Static.road_lines))
    x = np.arange(0.0, length, dx)
    return x, np.sin(2 * np.pi * (np.outer(x, n) + ph)) @ a


def third_octaves(f, pxx, lo, hi):
    """(centres, mean PSD in each one-third-octave band) of a one-sided PSD: a line spectrum
    (a sum of sinusoids) read as a smooth one, the way ISO 8608 classifies a measured road."""
    centres = 2 ** (np.arange(np.ceil(3 * np.log2(lo)), np.floor(3 * np.log2(hi)) + 1) / 3)
    out = []
    for c in centres:
        sel = (f >= c * 2 ** (-1 / 6)) & (f < c * 2 ** (1 / 6))  # the PSD's bins in the band, evenly spaced
        out.append(pxx[sel].mean() if sel.sum() > 1 else np.nan)
    return centres, np.array(out)


def road_psd_table(length=20_000.0) -> pd.DataFrame:
    """The generated class C road's (seed 0, `length` m) one-third-octave band PSD over the
    figure's range: n (cycles/m, band centres) and G_d (m^3)."""
    n = np.geomspace(roads.N_MAX / 2**roads.BANDS, roads.N_MAX, 200)
    x, z = road_profile(length=length)
    f, pxx = welch(z, fs=1 / (x[1] - x[0]), nperseg=2**16)
    c, band = third_octaves(f, pxx, n[0] * 1.2, n[-1] / 1.2)
    return pd.DataFrame({"n": c, "gd": band})


def road_psd_figure(table: pd.DataFrame):
    """The ISO 8608 class limits and the generated road's band PSD (road_psd_table)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    n = np.geomspace(roads.N_MAX / 2**roads.BANDS, roads.N_MAX, 200)
    for k in range(7):  # class limits A/B ... F/G: twice a class's geometric mean
        ax.loglog(n, 2 * P.class_gd0(k) * (n / 0.1) ** -2, color="0.6", lw=0.7)
    for k, letter in enumerate(P.ROAD_CLASSES[:7]):
        ax.text(1.5, P.class_gd0(k) * (1.5 / 0.1) ** -2, letter, fontsize=9, va="center", ha="center", color="0.3")
    ax.loglog(table.n, table.gd, "ko-", ms=3, lw=1, label="generated class C road, seed 0\n(20 km, one-third-octave bands)")
    ax.loglog(n, 256e-6 * (n / 0.1) ** -2, "C3--", lw=1.2, label="$G_d(n_0) (n/n_0)^{-2}$, class C mean")
    ax.set_xlabel("spatial frequency n (cycles/m)")
    ax.set_ylabel("$G_d(n)$ (m$^3$), one-sided")
    ax.set_title("ISO 8608 road: generated PSD over the classes A-G")
    ax.legend(fontsize=8, loc="lower left", facecolor="0.85")
    ax.grid(alpha=0.3, which="both")
    return fig


def comfort_vs_holding_figure(df: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    ok = df[df.status == "ok"]
    for label, g in ok.groupby("controller", sort=False):
        style = dict(plots.STYLE.get(label, {"label": label}))
        ax.scatter(g.ride_tyre_load_rms, g.aw, s=10, alpha=0.6, color=style.get("color"), label=style["label"])
    ax.set_xlabel("tyre-load RMS / static wheel load $F_{st}$ (window)")
    ax.set_ylabel("$a_w$, ISO 2631-1 Wk-weighted RMS (m/s$^2$)")
    ax.set_title("Comfort against road holding, one point per scenario\n(class C, 10-40 m/s, payload 0-500 kg)")
    ax.axvline(1.0, color="0.4", ls=":", lw=1)
    ax.text(1.01, ax.get_ylim()[0], "RMS = static load", fontsize=7, color="0.3", rotation=90, va="bottom")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def traces(t_end=36.0, dt=0.002, say=lambda _: None):
    """Trajectories on the class C road at 20 m/s, seed 0, for each controller."""
    out = {}
    for c in CONTROLLERS:
        t0 = time.perf_counter()
        out[c] = simulate(c, road="iso8608", t_end=t_end, overrides=TRACE, trajectory_dt=dt)
        say(f"  {c}: {t_end:g} s on class C in {time.perf_counter() - t0:.0f} s (compile included)")
    return out


def trace_loads():
    """(F0, F_st) of the trace runs: the tyre's nominal load at the states' origin and the static
    wheel load with the constant force (model.static_wheel_load, model.wheel_load)."""
    from .simulation import core
    from .physics import model

    p = core.batch_params(TRACE)[0]
    return float(model.static_wheel_load(p)[0]), float(model.wheel_load(p)[0])


def trace_figure(runs, window=(6.0, 10.0)):
    """Road, body, wheel, the tyre's contact force over F_st (floored at 0 by the unilateral tyre:
    at 0 the wheel is off the road), travel and actuator force, on the class C trace."""
    nominal, static = trace_loads()
    v = P.Vehicle()
    fig, axes = plt.subplots(6, 1, figsize=(7.2, 10.0), sharex=True, layout="constrained")
    for c, r in runs.items():
        sel = (r.t >= window[0]) & (r.t <= window[1])
        tr = {k: r.traj[k][0][sel] for k in ("zr", "zs", "zu", "fa")}
        contact = np.maximum(nominal - v.kt * (tr["zu"] - tr["zr"]), 0.0) / static
        series = (tr["zr"], tr["zs"], tr["zu"], contact, tr["zs"] - tr["zu"], tr["fa"])
        for i, (ax, y) in enumerate(zip(axes, series)):
            if i == 0 and c != "passive":
                continue
            style = plots.STYLE[c] if i else dict(color="k", label="road")
            ax.plot(r.t[sel], y, lw=0.9, **style)
    lift = axes[3].axhline(0.0, color="tab:red", ls="--", lw=0.9, label="lift-off: contact force 0")
    labels = ("road $z_r$ (m)", "body $z_s$ (m)", "wheel $z_u$ (m)", "tyre contact\nforce / $F_{st}$",
              "travel $z_s - z_u$ (m)", "actuator $F_a$ (N)")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, ncols=3)
    axes[3].legend(handles=[lift], fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time t (s)")
    fig.suptitle(f"Class C road at 20 m/s (unilateral tyre, 3500 N constant force, reference 0.04 m; "
                 f"F_st = {static:.0f} N)", fontsize=10)
    return fig


def trace_table(runs, window=(6.0, 10.0)) -> pd.DataFrame:
    """What trace_figure draws: t and z_r, z_s, z_u, F_a per controller in its window (float64)."""
    rows = []
    for c, r in runs.items():
        sel = (r.t >= window[0]) & (r.t <= window[1])
        rows.append(pd.DataFrame({"t": r.t[sel], "controller": c,
                                  **{k: np.asarray(r.traj[k][0][sel], dtype=np.float64) for k in TRACE_KEYS}}))
    return pd.concat(rows, ignore_index=True)


def trace_runs(table: pd.DataFrame) -> dict:
    """trace_figure's runs ({controller: .t, .traj}) from trace_table."""
    return {c: SimpleNamespace(t=g.t.to_numpy(), traj={k: g[k].to_numpy()[None] for k in TRACE_KEYS})
            for c, g in table.groupby("controller", sort=False)}


def response_psd_table(runs, t_w=6.0) -> pd.DataFrame:
    """Per controller: one-third-octave band averages (0.4-80 Hz) of the Welch PSDs of the body
    acceleration and of the dynamic tyre load over F_st, from t_w to the end of the run."""
    v = P.Vehicle()
    static = trace_loads()[1]  # F_st, the normaliser of every tyre load, not (m_s0 + m_u) g
    rows = []
    for c, r in runs.items():
        sel = r.t >= t_w
        fs = 1 / (r.t[1] - r.t[0])
        tyre = v.kt * (r.traj["zr"][0] - r.traj["zu"][0]) / static
        bands = {}
        for name, sig in (("psd_accel", r.traj["accel"][0][sel]), ("psd_tyre_load", tyre[sel])):
            f, pxx = welch(sig - sig.mean(), fs=fs, nperseg=8192)
            bands["f_hz"], bands[name] = third_octaves(f, pxx, 0.4, 80.0)
        rows.append(pd.DataFrame({"controller": c, **bands}))
    return pd.concat(rows, ignore_index=True)[["controller", "f_hz", "psd_accel", "psd_tyre_load"]]


def response_psd_figure(table: pd.DataFrame):
    """The band PSDs of response_psd_table: body acceleration (left), tyre load / F_st (right)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.0), layout="constrained")
    for c, g in table.groupby("controller", sort=False):
        for ax, column in zip(axes, ("psd_accel", "psd_tyre_load")):
            ax.loglog(g.f_hz, g[column], marker="o", ms=3, lw=1.2, **plots.STYLE[c])
    axes[0].set_ylabel("PSD of $\\ddot z_s$ ((m/s$^2$)$^2$/Hz)")
    axes[1].set_ylabel("PSD of dynamic tyre load / $F_{st}$ (1/Hz)")
    for ax, title in zip(axes, ("body acceleration", "tyre load")):
        ax.set_xlabel("frequency (Hz)")
        ax.set_xlim(0.3, 100)
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle("Class C road at 20 m/s, window [6, 36] s (one-third-octave band averages of Welch PSDs)")
    return fig


def _write_parquet(path: Path, df: pd.DataFrame):
    """float64, zstd; byte_stream_split on the floats (about 60% of plain zstd's size)."""
    floats = [c for c in df.columns if df[c].dtype.kind == "f"]
    io.atomic_write(path, lambda p: df.to_parquet(p, index=False, compression="zstd", compression_level=19,
                                                  use_byte_stream_split=floats))


COMFORT_COMMAND = "python -m afcjax.sweep sweeps/ride.yaml` and `" + COMMAND


def _draw(out: Path, strict: bool) -> list[Path]:
    """Every figure from the tables in `out`. comfort_vs_holding.png needs comfort_vs_holding.csv
    (from a ride sweep): without it it is skipped, or (strict, a committed figure without its
    data) refused."""
    road, trace, psd = (io.need(out / n, COMMAND) for n in ("road_psd.csv", "trace.parquet", "response_psd.csv"))
    comfort = out / "comfort_vs_holding.csv"
    if strict and (out / "comfort_vs_holding.png").is_file():
        io.need(comfort, COMFORT_COMMAND)
    figs = {"road_psd": (road_psd_figure, lambda: road_psd_figure(pd.read_csv(road)))}
    if comfort.is_file():
        figs["comfort_vs_holding"] = (comfort_vs_holding_figure, lambda: comfort_vs_holding_figure(pd.read_csv(comfort)))
    figs["trace_class_c"] = (trace_figure, lambda: trace_figure(trace_runs(pd.read_parquet(trace))))
    figs["response_psd"] = (response_psd_figure, lambda: response_psd_figure(pd.read_csv(psd)))
    written = []
    for name, (drawer, draw) in figs.items():
        fig = draw()
        stamp.save_png(fig, out / f"{name}.png", drawer, COMMAND)
        plt.close(fig)
        written.append(out / f"{name}.png")
    return written


def redraw(out: Path) -> list[Path]:
    """Draw this command's figures again from the files committed in `out` (no simulation)."""
    return _draw(Path(out), strict=True)


def main(argv=None):
    ap = cli.parser(prog="afcjax ride", description="Write the ride figures (road PSD, comfort vs road holding, "
                    "a class C trace, response PSDs).", quiet="no progress lines")
    ap.add_argument("--sweep", type=Path, default=Path("results/ride"),
                    help="a finished ride sweep's folder, for comfort_vs_holding.png (default results/ride)")
    ap.add_argument("--out", type=Path, default=Path("results/ride"), help="where the PNGs go (default results/ride)")
    ap.add_argument("--redraw", action="store_true", help="draw the figures again from the tables in --out, "
                    "simulating nothing")
    a = cli.parse(ap, argv)
    say = (lambda *_: None) if a.quiet else (lambda m: print(m, flush=True))
    if a.redraw:
        return io.redraw_command(redraw, a.out)
    if io.refuse_out(a.out):
        return 2
    a.out.mkdir(parents=True, exist_ok=True)
    say("the generated road's PSD (20 km of the class C road, seed 0) ...")
    road = road_psd_table()
    io.atomic_write(a.out / "road_psd.csv", lambda p: road.to_csv(p, index=False, float_format="%.6g"))
    table = a.sweep / "results.parquet"
    if table.exists():
        comfort = pd.read_parquet(table, columns=COMFORT_COLUMNS)
        io.atomic_write(a.out / "comfort_vs_holding.csv",
                        lambda p: comfort.to_csv(p, index=False, float_format="%.6g"))
    else:
        print(f"no {table}: run `python -m afcjax.sweep sweeps/ride.yaml` first for comfort_vs_holding.png"
              + (f" (drawn from the {a.out / 'comfort_vs_holding.csv'} already there)"
                 if (a.out / "comfort_vs_holding.csv").is_file() else ""))
    say(f"class C traces for {', '.join(CONTROLLERS)} (36 s each, trajectories every 2 ms) ...")
    runs = traces(say=say)
    _write_parquet(a.out / "trace.parquet", trace_table(runs))
    psd = response_psd_table(runs)
    io.atomic_write(a.out / "response_psd.csv", lambda p: psd.to_csv(p, index=False, float_format="%.6g"))
    for path in _draw(a.out, strict=False):
        say(str(path))
    return 0


if __name__ == "__main__":
    cli.run(main)
