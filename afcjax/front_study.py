"""`python -m afcjax.front_study`: every controller's trade-off front in one figure against the LQ
envelope, and the table of what each controller gives at the passive car's road holding
(docs/MODEL.md 9.4). Reads the front.csv files that `python -m afcjax.tune sweeps/front_*.yaml`
wrote under results/tune-front_*/."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from . import envelope, io, spectral

STUDY = ("front_passive", "front_pd", "front_pid", "front_lqi", "front_hook", "front_afc", "front_afc_hook")
GAIN_COLUMNS = ("c", "ka_kp", "ka_kd", "ka_ki", "kp", "q1", "q2", "q3", "q4", "q5", "c_sky", "c_gnd", "tau_f")


def study_base(sweeps: Path, name: str) -> tuple[dict, list, float]:
    """(tuning base as dotted paths, payloads, travel limit) of one front file."""
    from . import tunefile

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


def at_tyre(front: pd.DataFrame, tyre: float) -> dict:
    """The non-dominated front read at a tyre load: interpolated a_w and eta_aw, the nearest point's
    gains and validation; `within` False where the front does not reach that tyre load."""
    nd = front[front.nondominated].sort_values("spectral_tyre_load_rms")
    t = nd.spectral_tyre_load_rms.to_numpy()
    within = bool(t.min() <= tyre <= t.max())
    near = nd.iloc[int(np.argmin(np.abs(t - tyre)))]
    aw = float(np.interp(tyre, t, nd.spectral_aw)) if within else float(near.spectral_aw)
    eta = float(np.interp(tyre, t, nd.envelope_efficiency_aw)) if within else float(near.envelope_efficiency_aw)
    out = dict(within_front=within, front_tyre_range=f"{t.min():.4f}-{t.max():.4f}", aw=aw, envelope_efficiency_aw=eta,
               nearest_point=int(near.point), nearest_tyre=float(near.spectral_tyre_load_rms))
    out.update({g: float(near[g]) for g in GAIN_COLUMNS if g in near and np.isfinite(near[g])})
    for v in ("val_aw", "val_ride_tyre_load_rms", "val_liftoff_share", "val_failed"):
        if v in near:
            out[v] = float(near[v])
    return out


def figure(fronts: dict, env: pd.DataFrame, ref: dict, travel: float, path: Path):
    from . import plots

    plt = plots.plt
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.4), layout="constrained")
    colours = dict(zip(fronts, plt.cm.tab10.colors))
    for ax, (x, y, what) in zip(axes, (("spectral_tyre_load_rms", "spectral_aw", "tuning (rational road, mean over payloads)"),
                                       ("val_ride_tyre_load_rms", "val_aw", "validation (simulated, held-out set)"))):
        if x == "spectral_tyre_load_rms":
            ax.plot(env.tyre_load_rms, env.aw, color="k", lw=2, label=f"LQ envelope, travel RMS {1e3 * travel:g} mm")
            ax.scatter([ref["tyre"]], [ref["aw"]], marker="P", s=120, color="k", zorder=5, label="passive, c = 3000 N s/m")
        for name, f in fronts.items():
            nd = f[f.nondominated & f[x].notna()].sort_values(x)
            ax.plot(nd[x], nd[y], "o-", ms=3.5, lw=1.2, color=colours[name], label=name.removeprefix("front_"))
        ax.set_xlabel("road holding: dynamic tyre load RMS / F_st" + (" (simulated)" if x.startswith("val") else ""))
        ax.set_ylabel("comfort: a_w RMS (m/s²)" + (" (simulated)" if y.startswith("val") else ""))
        ax.set_title(what, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Non-dominated trade-off fronts, class C road at 20 m/s (docs/MODEL.md 9.4); right: the same gains "
                 "on payloads 0-400 kg, 10/30 m/s, classes B/D, unilateral tyre, stops, 10 kN / 10 ms actuator",
                 fontsize=9)
    io.atomic_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m afcjax.front_study", description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results"), help="where the tune-front_* folders are (results)")
    ap.add_argument("--sweeps", type=Path, default=Path("sweeps"), help="where the front_*.yaml files are (sweeps)")
    ap.add_argument("--out", type=Path, default=Path("results/fronts"), help="output folder (results/fronts)")
    a = ap.parse_args(argv)
    fronts = {}
    for name in STUDY:
        path = a.results / f"tune-{name}" / "front.csv"
        if not path.exists():
            print(f"error: {path} is missing; run python -m afcjax.tune {a.sweeps / name}.yaml first", file=sys.stderr)
            return 2
        fronts[name] = pd.read_csv(path)
    base, payloads, travel = study_base(a.sweeps, STUDY[0])
    ref = passive_reference(base, payloads)
    env = envelope_curve(base, payloads, travel)
    rows = [dict(controller=name.removeprefix("front_"), **at_tyre(f, ref["tyre"])) for name, f in fronts.items()]
    table = pd.DataFrame(rows)
    table.insert(3, "aw_vs_passive", table.aw / ref["aw"])
    a.out.mkdir(parents=True, exist_ok=True)
    io.atomic_write(a.out / "fronts.csv", lambda p: table.to_csv(p, index=False, float_format="%.5g"))
    figure(fronts, env, ref, travel, a.out / "fronts.png")
    io.atomic_text(a.out / "reference.yaml", yaml.safe_dump({"passive": ref, "travel_limit": travel}, sort_keys=False))
    print(f"passive: a_w {ref['aw']:.4f} m/s^2, tyre load {ref['tyre']:.4f} (mean over payloads {payloads})")
    print(table.to_string(index=False))
    print(f"-> {a.out}/fronts.png, fronts.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
