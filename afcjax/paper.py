"""`python -m afcjax.paper`: the paper's PD vs AFC comparison, figures 10-14."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import cli
from .files import io
from .reports import stamp
from .simulation.core import simulate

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


COMMAND = "python -m afcjax.paper"
FIGURE_DATA = "trajectories_1ms.parquet"  # what figures 10-14 draw (trajectories.parquet is git-ignored everywhere)
FIGURE_CONTROLLERS = ("pd", "afc")  # plots.paper_figure draws these two (and PD's road on fig. 10)
FIGURE_KEYS = ("zs", "zr", "e", "accel", "fa")  # PAPER_FIGURES' quantities and the road
FLOATS = ("t",) + FIGURE_KEYS


def write(results: dict, out: Path) -> pd.DataFrame:
    """summary.csv, trajectories.csv (10 ms, every controller: the wheel figure) and
    trajectories_1ms.parquet (1 ms, float64: figures 10-14, whose AFC oscillations near 9 Hz a
    10 ms grid cuts into polygons); then the figures, drawn from those files (redraw)."""
    out.mkdir(parents=True, exist_ok=True)
    summary = pd.concat([r.metrics for r in results.values()], ignore_index=True)[SUMMARY_COLUMNS]
    io.atomic_write(out / "summary.csv", lambda p: summary.to_csv(p, index=False, float_format="%.6g"))
    t = results["afc"].t
    every = int(round(0.01 / (t[1] - t[0])))
    rows = []
    for ctrl, r in results.items():
        tr = {k: v[0, ::every] for k, v in r.traj.items()}
        rows.append(pd.DataFrame({"t": t[::every], "controller": ctrl, **{k: tr[k] for k in
                                  ("zs", "zu", "zr", "e", "accel", "fa", "mhat")}}))
    table = pd.concat(rows)
    io.atomic_write(out / "trajectories.csv", lambda p: table.to_csv(p, index=False, float_format="%.8g"))
    fine = pd.concat([pd.DataFrame({"t": t, "controller": c, **{k: np.asarray(results[c].traj[k][0], dtype=np.float64)
                                                               for k in FIGURE_KEYS}})
                      for c in FIGURE_CONTROLLERS if c in results], ignore_index=True)
    io.atomic_write(out / FIGURE_DATA, lambda p: fine.to_parquet(  # byte_stream_split: float64 at 60% of plain zstd
        p, index=False, compression="zstd", compression_level=19, use_dictionary=["controller"],
        use_byte_stream_split=list(FLOATS)))
    redraw(out)
    return summary


def redraw(out: Path) -> list[Path]:
    """Draw this command's figures again from the files committed in `out` (no simulation):
    wheel_tyre_travel.png from trajectories.csv, figures 10-14 from trajectories_1ms.parquet."""
    from .reports import plots

    out = Path(out)
    table_path, fine_path = io.need(out / "trajectories.csv", COMMAND), io.need(out / FIGURE_DATA, COMMAND)
    written = [draw_wheel(pd.read_csv(table_path), out)]
    fine = pd.read_parquet(fine_path)
    trajs = {c: {k: g[k].to_numpy() for k in FIGURE_KEYS} for c, g in fine.groupby("controller", sort=False)}
    t = fine.t[fine.controller == fine.controller.iloc[0]].to_numpy()  # one time grid for every controller
    for name, key, ylabel, window in plots.PAPER_FIGURES:
        fig = plots.paper_figure(name, key, ylabel, window, t, trajs, reference=0.04, road=trajs["pd"]["zr"])
        stamp.save_png(fig, out / f"{name}.png", plots.paper_figure, COMMAND)
        plots.plt.close(fig)
        written.append(out / f"{name}.png")
    return written


def draw_wheel(table: pd.DataFrame, out: Path):
    """wheel_tyre_travel.png from the trajectories table (the paper's vehicle and forces)."""
    from .physics import model
    from .reports import plots
    from .physics.params import Params

    p = Params()
    fig = plots.wheel_figure(table, p.vehicle.kt, float(model.static_wheel_load(p)), float(model.wheel_load(p)))
    stamp.save_png(fig, out / "wheel_tyre_travel.png", plots.wheel_figure, COMMAND)
    plots.plt.close(fig)
    return out / "wheel_tyre_travel.png"


def main(argv=None):
    ap = cli.parser(prog="afcjax paper", description=cli.summary(__doc__),
                    quiet="print only the output folder, not the summary table")
    ap.add_argument("--out", type=Path, default=Path("results/paper"), help="output folder (default results/paper)")
    ap.add_argument("--redraw", action="store_true", help="draw the figures again from trajectories.csv and "
                    f"{FIGURE_DATA} in the output folder, without simulating")
    args = cli.parse(ap, argv)
    if args.redraw:
        return io.redraw_command(redraw, args.out)
    if io.refuse_out(args.out):
        return 2
    t0 = time.perf_counter()
    results = run()
    summary = write(results, args.out)
    if not args.quiet:
        with np.printoptions(precision=4):
            print(io.terminal_table(summary, "controller"))
    print(f"wrote {args.out}/ in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    cli.run(main)
