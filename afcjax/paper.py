"""`python -m afcjax.paper`: the paper's PD vs AFC comparison, figures 10-14."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import io, stamp
from .core import simulate

SUMMARY_COLUMNS = ["controller", "zs_min", "zs_max", "zs_final", "e_rms", "e_max_after_2s", "e_ss", "itae",
                   "accel_rms", "accel_peak", "travel_max", "tyre_load_rms", "fa_peak", "fa_rms",
                   "mhat_min", "mhat_max", "mhat_final", "steps", "rejected", "status"]
TIGHT = {"solver.rtol": 1e-8, "solver.atol": 1e-10}


def run(trajectory_dt=0.001):
    """Passive, PD and AFC (filtered loop, ILC) on the paper's scenario at tight tolerance."""
    out = {}
    for ctrl in ("passive", "pd", "afc"):
        out[ctrl] = simulate(ctrl, loop="filtered", mass="ilc", overrides=TIGHT, trajectory_dt=trajectory_dt)
    return out


def write(results: dict, out: Path) -> pd.DataFrame:
    from . import plots

    out.mkdir(parents=True, exist_ok=True)
    summary = pd.concat([r.metrics for r in results.values()], ignore_index=True)[SUMMARY_COLUMNS]
    summary.to_csv(out / "summary.csv", index=False, float_format="%.6g")
    t = results["afc"].t
    every = int(round(0.01 / (t[1] - t[0])))
    rows = []
    for ctrl, r in results.items():
        tr = {k: v[0, ::every] for k, v in r.traj.items()}
        rows.append(pd.DataFrame({"t": t[::every], "controller": ctrl, **{k: tr[k] for k in
                                  ("zs", "zu", "zr", "e", "accel", "fa", "mhat")}}))
    table = pd.concat(rows)
    table.to_csv(out / "trajectories.csv", index=False, float_format="%.8g")
    draw_wheel(table, out)
    trajs = {c: {k: v[0] for k, v in r.traj.items()} for c, r in results.items()}
    for name, key, ylabel, window in plots.PAPER_FIGURES:
        fig = plots.paper_figure(name, key, ylabel, window, t, trajs, reference=0.04, road=trajs["pd"]["zr"])
        stamp.save_png(fig, out / f"{name}.png", plots.paper_figure, "python -m afcjax.paper")
        plots.plt.close(fig)
    return summary


def draw_wheel(table: pd.DataFrame, out: Path):
    """wheel_tyre_travel.png from the trajectories table (the paper's vehicle and forces)."""
    from . import model, plots
    from .params import Params

    p = Params()
    fig = plots.wheel_figure(table, p.vehicle.kt, float(model.static_wheel_load(p)), float(model.wheel_load(p)))
    stamp.save_png(fig, out / "wheel_tyre_travel.png", plots.wheel_figure, "python -m afcjax.paper")
    plots.plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="afcjax paper", description=__doc__.split(":", 1)[1].strip())
    ap.add_argument("--out", type=Path, default=Path("results/paper"), help="output folder (default results/paper)")
    args = ap.parse_args(argv)
    if io.refuse_out(args.out):
        return 2
    t0 = time.perf_counter()
    results = run()
    summary = write(results, args.out)
    with np.printoptions(precision=4):
        print(io.terminal_table(summary, "controller"))
    print(f"wrote {args.out}/ in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    sys.exit(main())
