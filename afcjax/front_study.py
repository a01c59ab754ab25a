"""`python -m afcjax.front_study` (`afcjax fronts`): every controller's trade-off front in one figure
against the LQ envelope, and the table of the best comfort each controller reaches at the passive
car's road holding and travel (docs/MODEL.md 9.4). The figure reads the front.csv files that
`python -m afcjax.tune sweeps/front_*.yaml` wrote under results/tune-front_*/; the table solves one
epsilon-constraint problem per file (a_w alone, the tyre load's mean capped at passive's)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from . import cli, envelope
from .files import io
from .analysis import spectral
from .reports import stamp

COMMAND = "python -m afcjax.front_study"
STUDY = ("front_passive", "front_pd", "front_pid", "front_lqi", "front_hook", "front_afc", "front_afc_hook")
GAIN_COLUMNS = ("c", "ka_kp", "ka_kd", "ka_ki", "kp", "q1", "q2", "q3", "q4", "q5", "c_sky", "c_gnd", "tau_f")


def study_base(sweeps: Path, name: str) -> tuple[dict, list, float]:
    """(tuning base as dotted paths, payloads, travel limit) of one front file."""
    from .files import tunefile

    spec = tunefile.load(sweeps / f"{name}.yaml")
    limits = dict(spec.front["settings"].limits)
    return spec.base, list(spec.axes["vehicle.payload"]), limits["spectral_travel_rms"]


def passive_reference(base: dict, payloads) -> dict:
    f = spectral.analyse("passive", overrides={**base, "vehicle.payload": payloads}, road="rational")
    return dict(aw=float(f.spectral_aw.mean()), tyre=float(f.spectral_tyre_load_rms.mean()),
                travel_worst=float(f.spectral_travel_rms.max()))


def envelope_curve(base: dict, payloads, travel: float) -> pd.DataFrame:
    """The a_w envelope slice at the travel limit, per payload at common rho_tyre, then the mean
    over payloads at each rho_tyre (each lane's own optimum: below any one controller's mean)."""
    rt = np.concatenate([[0.0], np.logspace(-1, 3.5, 28)])
    R, M = np.meshgrid(rt, payloads, indexing="ij")
    e = envelope.slice_travel(R.ravel(), travel, {**base, "vehicle.payload": M.ravel()}, aw=True)
    e["rho"] = R.ravel()
    g = e[e.ok].groupby("rho")
    full = g.size() == len(payloads)
    return g[["aw", "tyre_load_rms"]].mean()[full].sort_values("tyre_load_rms")


def at_passive(sweeps: Path, name: str, ref: dict, points: pd.DataFrame, say=print) -> dict:
    """The best comfort at the passive car's road holding: spectral_aw alone, with the file's limits
    (travel at the passive car's worst lane, force) and the tyre load's mean capped at passive's
    (an epsilon constraint, Front.best_under_caps, from Front.starts() and every point of the front
    `points`, its front.csv); its gains, efficiency and validation."""
    from .analysis import front as Fr
    from .reports import front_report
    from .files import tunefile

    spec = tunefile.load(sweeps / f"{name}.yaml")
    static, batch = front_report.lanes(spec)
    knobs = spec.front["knobs"]
    fr = Fr.Front(static, batch, knobs, spec.front["settings"])
    columns = [front_report.short(k.path) for k in knobs]
    lost = [c for c in columns if c not in points]
    if lost:
        raise io.MissingData(f"the front.csv of {name} has no column {', '.join(lost)} for the file's tuned parameters: "
                             f"run python -m afcjax.tune {sweeps / name}.yaml")
    seeds = np.stack([k.to_unit(points[c].to_numpy(float)) for k, c in zip(knobs, columns)], 1)
    best = fr.best_under_caps("spectral_aw", {"spectral_tyre_load_rms": ref["tyre"]}, seeds)
    row = pd.DataFrame({front_report.short(k.path): fr.gains(best["u"])[:, i] for i, k in enumerate(spec.front["knobs"])})
    row = front_report.effective_gains(row, batch, static)
    out = dict(feasible=bool(best["feasible"][0]), converged=bool(best["converged"][0]),
               aw=float(best["F"][0, 0]), tyre_load=float(best["F"][0, 1]),
               travel_worst=float(best["L"][0, 0]), force_rms_worst=float(best["L"][0, 1]),
               on_bound=fr.on_bound(best["u"])[0])
    out.update({k: float(v[0]) for k, v in front_report.efficiency(fr, best["u"], batch).items()})
    out.update({g: float(row[g].iloc[0]) for g in GAIN_COLUMNS if g in row})
    if spec.front["validate"] is not None:
        val = front_report.validate(spec, row, say).iloc[0]
        out.update({k: float(v) for k, v in val.items() if k in ("val_aw", "val_ride_tyre_load_rms",
                                                                  "val_liftoff_share", "val_failed")})
    return out


def figure(fronts: dict, env: pd.DataFrame, ref: dict, travel: float, path: Path):
    from .reports import plots

    plt = plots.plt
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.4), layout="constrained")
    colours = dict(zip(fronts, plt.cm.tab10.colors))
    for ax, (x, y, what) in zip(axes, (("spectral_tyre_load_rms", "spectral_aw", "tuning (rational road, mean over payloads)"),
                                       ("val_ride_tyre_load_rms", "val_aw", "validation (simulated, held-out set)"))):
        if x == "spectral_tyre_load_rms":
            ax.plot(env.tyre_load_rms, env.aw, color="k", lw=2, label=f"LQ envelope, travel RMS {1e3 * travel:g} mm")
            ax.scatter([ref["tyre"]], [ref["aw"]], marker="P", s=160, facecolors="none", edgecolors="k", linewidths=1.2,
                       zorder=1, label="passive, c = 3000 N s/m")  # hollow and below: the fronts near it stay visible
        for name, f in fronts.items():
            nd = f[f.nondominated & f[x].notna()].sort_values("spectral_tyre_load_rms")  # the tuning's order
            ax.plot(nd[x], nd[y], "o-", ms=3.5, lw=1.2, color=colours[name], label=name.removeprefix("front_"))
        ax.set_xlabel("road holding: dynamic tyre load RMS / F_st" + (" (simulated)" if x.startswith("val") else ""))
        ax.set_ylabel("comfort: a_w RMS (m/s²)" + (" (simulated)" if y.startswith("val") else ""))
        if x == "spectral_tyre_load_rms":  # the fronts' span, with the envelope under it
            span = pd.concat([f.loc[f.nondominated, x] for f in fronts.values()])
            top = max(pd.concat([f.loc[f.nondominated, y] for f in fronts.values()]).max(), ref["aw"])
            ax.set_xlim(0.9 * span.min(), 1.1 * span.max())
            ax.set_ylim(0.9 * float(np.interp(1.1 * span.max(), env.tyre_load_rms, env.aw)), 1.05 * top)
        ax.set_title(what, fontsize=9)
        ax.ticklabel_format(useOffset=False)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Non-dominated trade-off fronts, class C road at 20 m/s (docs/MODEL.md 9.4); right: the same gains "
                 "on payloads 0-400 kg, 10/30 m/s, classes B/D, unilateral tyre, stops, 10 kN / 10 ms actuator",
                 fontsize=9)
    stamp.save_png(fig, path, figure, "python -m afcjax.front_study")
    plt.close(fig)


def read_fronts(results: Path, sweeps: Path = Path("sweeps")) -> dict:
    """{name: front.csv} of every front file of the study, from results/tune-<name>/."""
    return {name: pd.read_csv(io.need(results / f"tune-{name}" / "front.csv", f"python -m afcjax.tune {sweeps / name}.yaml"))
            for name in STUDY}


def _draw(out: Path, results: Path) -> list[Path]:
    """fronts.png from the fronts under `results` and envelope_curve.csv and reference.yaml in `out`."""
    fronts = read_fronts(results)
    env = pd.read_csv(io.need(out / "envelope_curve.csv", COMMAND))
    doc = yaml.safe_load(io.need(out / "reference.yaml", COMMAND).read_text())
    figure(fronts, env, doc["passive"], doc["travel_limit"], out / "fronts.png")
    return [out / "fronts.png"]


def redraw(out: Path) -> list[Path]:
    """Draw this command's figures again from the files committed in `out` (no simulation):
    envelope_curve.csv and reference.yaml there, and the fronts' front.csv beside it
    (out/../tune-front_*/front.csv, as --out results/fronts and --results results have them)."""
    out = Path(out)
    return _draw(out, out.parent)


def main(argv=None) -> int:
    ap = cli.parser(prog="afcjax fronts", description=cli.summary(__doc__),
                    epilog="Writes fronts.png, fronts.csv, reference.yaml and envelope_curve.csv "
                           "(the LQ envelope drawn) under --out.", quiet="no progress lines")
    ap.add_argument("--results", type=Path, default=Path("results"), help="where the tune-front_* folders are (results)")
    ap.add_argument("--sweeps", type=Path, default=Path("sweeps"), help="where the front_*.yaml files are (sweeps)")
    ap.add_argument("--out", type=Path, default=Path("results/fronts"), help="output folder (results/fronts)")
    ap.add_argument("--redraw", action="store_true", help="draw fronts.png again from envelope_curve.csv and "
                    "reference.yaml in --out and the fronts beside it (--out's parent), computing nothing")
    a = cli.parse(ap, argv)
    if a.redraw:
        return io.redraw_command(redraw, a.out)
    if io.refuse_out(a.out):
        return 2
    say = (lambda *_: None) if a.quiet else (lambda m: print(m, flush=True))
    try:
        fronts = read_fronts(a.results, a.sweeps)
        base, payloads, travel = study_base(a.sweeps, STUDY[0])
        ref = passive_reference(base, payloads)
        env = envelope_curve(base, payloads, travel)
        rows = []
        for name in fronts:
            say(f"  {name}: best a_w at passive's tyre load ...")
            rows.append(dict(controller=name.removeprefix("front_"), **at_passive(a.sweeps, name, ref, fronts[name], say)))
    except io.MissingData as e:
        print(f"error: {e} first", file=sys.stderr)
        return 2
    table = pd.DataFrame(rows)
    table.insert(3, "aw_vs_passive", table.aw / ref["aw"])
    table["envelope_efficiency_aw"] = table.pop("envelope_efficiency_aw")
    a.out.mkdir(parents=True, exist_ok=True)
    io.atomic_write(a.out / "fronts.csv", lambda p: table.to_csv(p, index=False, float_format="%.5g"))
    io.atomic_write(a.out / "envelope_curve.csv", lambda p: env.to_csv(p, float_format="%.6g"))
    io.atomic_text(a.out / "reference.yaml", yaml.safe_dump({"passive": ref, "travel_limit": travel}, sort_keys=False))
    _draw(a.out, a.results)  # from the files just written, as --redraw draws it
    print(f"passive: a_w {ref['aw']:.4f} m/s^2, tyre load {ref['tyre']:.4f} (mean over payloads {payloads})")
    print(io.terminal_table(table, "controller"))
    print(f"-> {a.out}/fronts.png, fronts.csv, envelope_curve.csv, reference.yaml")
    return 0


if __name__ == "__main__":
    cli.run(main)
