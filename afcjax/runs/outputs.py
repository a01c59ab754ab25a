"""What a sweep writes beside its chunks: the results tables, the trajectories of the picked
scenarios and the figures, and how to draw the figures again from what is committed."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..simulation import core, metrics as M
from ..files import io
from ..physics import params as P
from ..reports import plots, stamp

def save_trajectories(spec, picks, out):
    """Rerun the picked scenarios ({controller: indices}: listed plus the worst N, reduce.sweep)
    with trajectories kept (10 ms grid) -> trajectories.parquet + .png."""
    frames = []
    for ctrl in spec.controllers:
        idx = picks[ctrl.label]
        if not idx:
            continue
        over = P.resolve_derived({**spec.base, **ctrl.base, **spec.space.at(idx)})
        r = core.simulate(ctrl.controller, loop=ctrl.loop, mass=ctrl.mass, outer=ctrl.outer, road=spec.model["road"],
                          t_end=spec.model["t_end"], dt_save=spec.model["dt_save"], overrides=over,
                          trajectory_dt=round(0.01 / spec.model["dt_save"]) * spec.model["dt_save"],
                          dtype=spec.model["dtype"], ride=spec.model["ride"], road_lines=spec.model["road_lines"])
        for row, i in enumerate(idx):
            traj = {k: v[row] for k, v in r.traj.items()}
            if not ctrl.afc and "mhat" in traj:  # no estimate outside AFC: not its unused parameter
                traj["mhat"] = np.full_like(traj["mhat"], np.nan)
            frames.append(pd.DataFrame({"scenario": i, "controller": ctrl.label, "t": r.t, **traj}))
    if not frames:
        return None
    tr = pd.concat(frames, ignore_index=True)
    io.atomic_write(out / "trajectories.parquet", lambda p: tr.to_parquet(p, index=False, compression="zstd"))
    drawn = tr[[c for c in DRAWN if c in tr]]
    io.atomic_write(out / TRAJECTORY_FIGURE, lambda p: drawn.to_parquet(p, index=False, compression="zstd"))
    draw_trajectories(spec, drawn, out)
    return tr


RUN = "run.json"  # the timing, devices and versions of the run that computed the chunks (git-ignored)
MAPS = "heatmap.parquet"  # what the maps draw (reduce.sweep's plot frame), committed so they redraw
TRAJECTORY_FIGURE = "trajectories_figure.parquet"  # the columns trajectories.png draws (committed; the rest is not)
DRAWN = ("scenario", "controller", "t", "zs", "e", "mhat")


def draw_maps(spec, frame, out) -> list[Path]:
    """One heatmap (or scatter) per metric of the file, from reduce.sweep's plot frame; the PNGs written."""
    written = []
    for metric in spec.metrics:
        plots.save_heatmap(spec, frame, metric, out, positive=frame.attrs["positive"][metric], written=written)
    return written


def draw_trajectories(spec, tr, out) -> Path:
    picked = sorted(set(tr.scenario))
    values = spec.space.at(picked)
    labels = {i: plots.scenario_label({k: v[j] for k, v in values.items()}) for j, i in enumerate(picked)}
    fig = plots.trajectories_figure(tr, labels)
    stamp.save_png(fig, out / "trajectories.png", plots.trajectories_figure, plots.file_command(spec))
    plots.plt.close(fig)
    return out / "trajectories.png"


def redraw(spec, out: Path) -> list[Path]:
    """Draw the sweep's figures again from what it committed in `out` (heatmap.parquet,
    trajectories_figure.parquet): no simulation. Returns the PNGs written."""
    maps, traj = out / MAPS, out / TRAJECTORY_FIGURE
    io.fresh(out / "meta.json", spec.hash, plots.file_command(spec))
    wants = [(maps, spec.plot["x"] is not None), (traj, bool(spec.trajectories["scenarios"] or spec.trajectories["worst"]))]
    for f, wanted in wants:
        if wanted:
            io.need(f, plots.file_command(spec))
    written = draw_maps(spec, pd.read_parquet(maps), out) if wants[0][1] else []
    return written + ([draw_trajectories(spec, pd.read_parquet(traj), out)] if wants[1][1] else [])


def assemble(out, paths):
    """Chunks -> results.parquet and results.csv, streamed chunk by chunk, each written atomically.
    paths() yields the finished chunks' files in job order (failed chunks are reported, not invented)."""
    import pyarrow.csv as pc
    import pyarrow.parquet as pq

    def stream(open_writer):
        def write(p):
            writer = None
            for f in paths():
                t = pq.read_table(f)
                writer = writer or open_writer(p, t.schema)
                writer.write_table(t)
            writer.close()
        return write

    io.atomic_write(out / "results.parquet", stream(pq.ParquetWriter))
    # pyarrow's CSV writer: ~8x faster than pandas' (1.8 s per 100 000 rows), full precision
    csv_options = pc.WriteOptions(quoting_style="needed")
    io.atomic_write(out / "results.csv", stream(lambda p, schema: pc.CSVWriter(p, schema, write_options=csv_options)))


def units(spec):
    cols = list(spec.samples["ranges"]) if spec.samples else list(spec.axes)
    return {**{c: P.UNITS.get(c, "") for c in cols}, **M.UNITS, "scenario": "", "controller": ""}


def versions():
    import jax

    import afcjax

    return {"afcjax": afcjax.__version__, "jax": jax.__version__, "numpy": np.__version__}


def load_results(folder) -> tuple[pd.DataFrame, dict]:
    """A finished sweep folder -> (results DataFrame, meta.json's fields with run.json's)."""
    folder = Path(folder)
    run = json.loads((folder / RUN).read_text()) if (folder / RUN).exists() else {}
    return pd.read_parquet(folder / "results.parquet"), {**json.loads((folder / "meta.json").read_text()), **run}
