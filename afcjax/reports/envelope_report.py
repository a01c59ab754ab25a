"""`python -m afcjax.envelope`: the LQ envelope against every controller on a class C road
(docs/MODEL.md 9.2), as a figure and two CSVs.

Comfort (a_w) against road holding (tyre-load RMS over F_st), at a few working-space budgets:
each budget is a slice of the envelope (rho_travel solved at each rho_tyre). The passive car and
every controller, at its default gains and at the tuned gains committed under results/tune-*/,
are points with their rational-road metrics and their efficiencies eta (comfort in z_s'') and
eta_aw (in a_w) at their own tyre load and travel. AFC's M^ is fixed at M^_0 (the linear loop).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from .. import cli, envelope
from ..simulation import core
from ..files import io
from ..physics import params as P
from ..analysis import spectral
from . import stamp
from ..simulation.metrics import COMFORT

ROOT = Path(__file__).resolve().parents[2]  # the checkout: afcjax/reports/envelope_report.py
CONTROLLERS = {  # label -> (spectral.analyse keywords, tuned-gains file or None)
    "passive": (dict(controller="passive"), None),
    "pd": (dict(controller="pd"), "results/tune-pd/tuned.yaml"),
    "pid": (dict(controller="pid"), "results/tune-pid/tuned.yaml"),
    "lqi": (dict(controller="lqi"), "results/tune-lqi/tuned.yaml"),
    "hook": (dict(controller="hook"), "results/tune-hook/tuned.yaml"),
    "afc": (dict(controller="afc", mass="fixed"), "results/tune-afc/tuned.yaml"),
    "afc+pid": (dict(controller="afc", mass="fixed", outer="pid"), "results/tune-afc_pid/tuned.yaml"),
    "afc+hook": (dict(controller="afc", mass="fixed", outer="hook"), None),
}
COMMAND = "python -m afcjax.envelope"
BUDGETS = (0.006, 0.008, 0.012, 0.02)  # travel RMS budgets of the slices, m
RHO_TYRE = np.concatenate([[0.0], np.logspace(-1, 3.5, 46)])
# ISO 2631-1 Annex C (docs/MODEL.md 9.4): overlapping bands, m/s^2


def tuned_gains(path: str | None) -> dict | None:
    if path is None or not (ROOT / path).exists():
        return None
    doc = yaml.safe_load((ROOT / path).read_text())
    return {f"gains.{k}": float(v) for k, v in doc["base"]["gains"].items()}


def points(base: dict, payloads, progress=print) -> pd.DataFrame:
    """Every controller at default and tuned gains: rational metrics and efficiencies, per payload."""
    rows = []
    lanes = {"vehicle.payload": list(payloads)}
    p, _ = core.batch_params({**base, **lanes})
    for label, (kw, tuned_file) in CONTROLLERS.items():
        for gains_name, gains in (("default", {}), ("tuned", tuned_gains(tuned_file))):
            if gains is None:
                continue
            t0 = time.time()
            over = {**base, **gains, **lanes}
            f = spectral.analyse(overrides=over, road="rational", **kw)
            eff = envelope.efficiency(p, f.spectral_accel_rms**2, f.spectral_tyre_load_rms**2,
                                      f.spectral_travel_rms**2, f.spectral_aw**2)
            for i, m_p in enumerate(payloads):
                rows.append(dict(controller=label, gains=gains_name, payload=m_p, status=f.status[i],
                                 accel_rms=f.spectral_accel_rms[i], aw=f.spectral_aw[i],
                                 tyre_load_rms=f.spectral_tyre_load_rms[i], travel_rms=f.spectral_travel_rms[i],
                                 force_rms=f.spectral_force_rms[i],
                                 **{k: v[i] for k, v in eff.items()},
                                 **{k.split(".")[1]: v for k, v in gains.items()}))
            progress(f"  {label:9s} {gains_name:7s} eta_aw = "
                     + ", ".join(f"{x:.3f}" for x in eff["envelope_efficiency_aw"]) + f"  ({time.time() - t0:.1f} s)")
    return pd.DataFrame(rows)


def slices(base: dict, payloads) -> pd.DataFrame:
    rt, budget, m_p = np.meshgrid(RHO_TYRE, BUDGETS, payloads, indexing="ij")
    f = envelope.slice_travel(rt.ravel(), budget.ravel(), {**base, "vehicle.payload": m_p.ravel()}, aw=True)
    f["payload"] = m_p.ravel()
    return f


def figure(env: pd.DataFrame, pts: pd.DataFrame, path: Path, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    payloads = sorted(pts.payload.unique())
    fig, axes = plt.subplots(1, len(payloads), figsize=(6.2 * len(payloads), 6.4), sharey=True, squeeze=False)
    colours = dict(zip(CONTROLLERS, plt.cm.tab10.colors))
    y_max = 1.15 * float(np.nanmax(pts.aw))
    for ax, m_p in zip(axes[0], payloads):
        for name, lo, hi in COMFORT:  # overlapping bands: drawn as lines at their edges, labelled at the left
            if lo > 0 and lo < y_max:
                ax.axhline(lo, color="0.8", lw=0.8, zorder=0)
                ax.text(0.0, lo, f" {name} > {lo:g}", color="0.45", fontsize=7, va="bottom",
                        transform=ax.get_yaxis_transform())
        for j, b in enumerate(BUDGETS):
            e = env[(env.payload == m_p) & (env.travel_budget == b) & env.ok].sort_values("tyre_load_rms")
            ax.plot(e.tyre_load_rms, e.aw, color=plt.cm.Greys(0.45 + 0.15 * j), lw=1.6,
                    label=f"LQ envelope (a_w problem), travel RMS {1e3 * b:g} mm")
        for label in CONTROLLERS:
            for gains, marker in (("default", "o"), ("tuned", "s")):
                r = pts[(pts.controller == label) & (pts.gains == gains)].sort_values("payload")
                here = r[r.payload == m_p]
                if here.empty or not np.isfinite(here.aw.iloc[0]):
                    continue
                effs = "/".join(f"{x:.2f}" for x in r.envelope_efficiency_aw)
                travel = "/".join(f"{1e3 * x:.1f}" for x in r.travel_rms)
                ax.scatter(here.tyre_load_rms, here.aw, marker=marker, s=46, color=colours[label], edgecolor="k",
                           zorder=3, label=f"{label} {gains}: $\\eta_{{aw}}$ {effs}, travel {travel} mm"
                           if m_p == payloads[0] else None)
        ax.set_xscale("log")
        ax.set_ylim(0, y_max)
        ax.set_xlabel("dynamic tyre load RMS / static wheel load F_st")
        ax.set_title(f"payload {m_p:g} kg")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel("comfort: ISO 2631-1 weighted acceleration a_w RMS (m/s²)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7.5, frameon=False,
               title=f"points: rational-road metrics; eta_aw and travel RMS at payload {' / '.join(f'{m:g}' for m in payloads)} kg",
               title_fontsize=7.5)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.25, 1, 0.96))
    stamp.save_png(fig, path, figure, "python -m afcjax.envelope")
    plt.close(fig)


def title(road_class: str = "C", speed: float = 20.0) -> str:
    """envelope.png's title (the defaults: the committed figure's class C road at 20 m/s)."""
    return (f"LQ envelope and controllers, class {road_class} road at {speed:g} m/s (rational road; "
            f"o default gains, s tuned; eta_aw: comfort efficiency at the point's own tyre load and travel)")


def _draw(out: Path, heading: str) -> list[Path]:
    """envelope.png from envelope.csv and points.csv in `out`."""
    tables = []
    for name in ("envelope.csv", "points.csv"):
        tables.append(pd.read_csv(io.need(out / name, COMMAND)))
    figure(*tables, out / "envelope.png", heading)
    return [out / "envelope.png"]


def redraw(out: Path) -> list[Path]:
    """Draw this command's figures again from the files committed in `out` (no simulation), with
    the default title (class C at 20 m/s: the CSVs do not say which road a run used)."""
    return _draw(Path(out), title())


def main(argv=None) -> int:
    ap = cli.parser(prog="afcjax envelope", description=cli.summary(__doc__),
                    epilog="Writes envelope.png, envelope.csv (the slices) and points.csv (controllers) "
                           "under --out. docs/MODEL.md 9.2 defines every quantity.", quiet="no progress lines")
    ap.add_argument("--out", default="results/envelope", help="output folder (default: results/envelope)")
    ap.add_argument("--class", dest="road_class", default="C", choices=list(P.ROAD_CLASSES), help="ISO 8608 class (C)")
    ap.add_argument("--speed", type=float, default=20.0, help="m/s (default 20)")
    ap.add_argument("--payloads", type=float, nargs="+", default=[0.0, 300.0], help="kg (default 0 300)")
    ap.add_argument("--redraw", action="store_true", help="draw envelope.png again from envelope.csv and points.csv "
                    "in --out (default title), computing nothing")
    a = cli.parse(ap, argv)
    say = (lambda *_: None) if a.quiet else (lambda s: print(s, flush=True))
    if a.redraw:
        return io.redraw_command(redraw, Path(a.out))
    if not a.speed > 0 or any(m < 0 for m in a.payloads):
        ap.error("--speed must be > 0 and --payloads >= 0")
    out = Path(a.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / ".write-test").touch()
        (out / ".write-test").unlink()
    except OSError as e:
        print(f"error: cannot write to --out {out}: {e.strerror}", file=sys.stderr)
        return 2
    base = {"disturbance.road.gd0": float(P.class_gd0(P.ROAD_CLASSES.index(a.road_class))),
            "disturbance.road.speed": a.speed}
    t0 = time.time()
    say(f"envelope slices: {len(RHO_TYRE)} rho_tyre x {len(BUDGETS)} travel budgets x {len(a.payloads)} payloads ...")
    env = slices(base, a.payloads)
    say(f"  done in {time.time() - t0:.1f} s; controllers (rational road, class {a.road_class}, {a.speed:g} m/s):")
    pts = points(base, a.payloads, say)
    io.atomic_write(out / "envelope.csv", lambda p: env.to_csv(p, index=False, float_format="%.6g"))
    io.atomic_write(out / "points.csv", lambda p: pts.to_csv(p, index=False, float_format="%.6g"))
    _draw(out, title(a.road_class, a.speed))  # from the CSVs just written, as --redraw draws it
    say(f"wrote {out}/envelope.png, envelope.csv, points.csv in {time.time() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    cli.run(main)
