"""`python -m afcjax.ilc FILE`: iteration-domain learning over repeated trials (`mass: ilc-trial`).

The file is a sweep file (base, model, controllers, axes or samples, plot, chunk_size) plus
`trials: J`; its controllers are AFC under `mass: ilc-trial` (the default there). Every scenario
repeats the same task J times, learning M^_j(t) between trials (docs/MODEL.md 8.6). Writes, into
results/<name>/:
  learning.parquet    scenario, trial, e_rms, e_max_after_2s, e_ss, fa_peak, mhat_min/max/mean, status
  summary.csv         per scenario: first, best and last trial, `converged`
  learning_curves.png error against trial (log scale): a line per scenario, or a band over the batch
  heatmap_*.png       on a 2-axis grid: e_rms and e_max_after_2s after J trials, and `converged`
  meta.json           the file, its hash, trials, scenarios, the converged share
  run.json            versions, wall and compile time, trials/s, chunk size, peak RSS (git-ignored)
"""
from __future__ import annotations

import dataclasses
import json
import resource
import shutil
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import jax
import numpy as np
import pandas as pd

from . import cli
from .simulation import core, metrics as M, parallel
from .files import io, sweepfile
from .physics import params as P
from .reports import plots, stamp
from .analysis import trials as trial_loop
from .runs.chunks import chunk_params
from .files.sweepfile import possible_values, static_for

MAP_METRICS = ("e_rms", "e_max_after_2s", "converged")


def _frame(hist, lo, n, label, cols=None):
    """(trials, lanes) histories of scenarios [lo, lo + n) -> long rows (scenario, trial, ...)."""
    J = hist["status"].shape[0]
    df = pd.DataFrame({"scenario": np.repeat(np.arange(lo, lo + n), J), "trial": np.tile(np.arange(J), n)})
    for k, v in (cols or {}).items():
        v = np.asarray(v)[:n]
        df[k] = np.repeat(np.asarray(P.LABELS[k], object)[v.astype(int)] if k in P.LABELS else v, J)
    df["controller"] = label
    for k in trial_loop.TRIAL_METRICS:
        df[k] = hist[k][:, :n].T.reshape(-1)
    df["status"] = M.status_names(hist["status"][:, :n].T.reshape(-1))
    df["steps"] = hist["steps"][:, :n].T.reshape(-1)
    return df


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    """Per controller and scenario: first, best and last trial, and `converged`."""
    keys = ["controller", "scenario"]
    rows = []
    for (label, s), g in df.groupby(keys, sort=False):
        g = g.sort_values("trial")
        e = g.e_rms.to_numpy()
        conv = bool(trial_loop.converged(e[:, None], np.where(g.status.to_numpy() == "ok", 0, 1)[:, None],
                                [g[k].to_numpy()[:, None] for k in ("mhat_min", "mhat_mean", "mhat_max")])[0])
        best = int(np.nanargmin(np.where(np.isfinite(e), e, np.inf)))
        first, last = g.iloc[0], g.iloc[-1]
        extra = {c: first[c] for c in g.columns if c not in keys + ["trial", "status", "steps", *trial_loop.TRIAL_METRICS]}
        rows.append({"controller": label, "scenario": s, **extra, "trials": len(g),
                     "e_rms_first": first.e_rms, "e_rms_best": e[best], "best_trial": best, "e_rms": last.e_rms,
                     "e_max_after_2s_first": first.e_max_after_2s, "e_max_after_2s": last.e_max_after_2s,
                     "mhat_min": last.mhat_min, "mhat_max": last.mhat_max, "converged": conv,
                     "status": next((x for x in g.status if x != "ok"), "ok")})
    return pd.DataFrame(rows)


def learn(trials: int = 10, *, loop: str = "filtered", outer: str = "pd", road: str = "bump_hole",
          t_end: float = 20.0, dt_save: float = 1e-3, overrides: dict | None = None, chunk_size: int | None = None,
          dtype: str = "float64", **kw) -> pd.DataFrame:
    """AFC under `mass: ilc-trial`, J trials of every scenario of a batch (as `simulate`'s
    overrides, e.g. {'trial.gamma': [0, 0.1]}); returns the learning rows (scenario, trial, ...).
    chunk_size: lanes per batched call (default: what fits trials.MEMORY_BUDGET); the results
    do not depend on it."""
    overrides = dict(overrides or {})
    overrides.update({k.replace("__", "."): v for k, v in kw.items()})
    static = P.Static("afc", loop, "ilc-trial", road, float(t_end), float(dt_save), dtype=dtype, outer=outer)
    static, p, n = core.configure(static, overrides, dtype)
    f_q_max = float(np.max(np.asarray(p.trial.f_Q)))
    size = trial_loop.chunk_size(static, n, chunk_size)
    frames = []
    for lo in range(0, n, size):
        idx = np.minimum(np.arange(lo, lo + size), n - 1)
        chunk = jax.tree.map(lambda a: np.asarray(a)[idx], p)
        frames.append(_frame(trial_loop.run(static, chunk, trials, f_q_max), lo, min(size, n - lo), "afc"))
    return pd.concat(frames, ignore_index=True)


def run(spec, out: Path, *, quiet=False, chunk_size=None, overwrite=False) -> pd.DataFrame:
    """All controllers and chunks of an ILC file, J trials each; writes the outputs into `out`,
    resuming from the chunks an interrupted run of the same file left there."""
    from tqdm import tqdm

    t_start, wall0 = datetime.now(timezone.utc), time.perf_counter()
    n, ndev, J = spec.n_scenarios(), parallel.n_devices(), spec.trials
    for w in spec.warnings:
        print(f"warning: {spec.file}: {w}", file=sys.stderr)
    plan = []
    for ctrl in spec.controllers:
        static = static_for(spec, ctrl)
        size = trial_loop.chunk_size(static, n, chunk_size or spec.chunk_size)
        plan.append((ctrl, static, size, float(np.max(possible_values(spec, ctrl, "trial.f_Q")))))
    total = sum(-(-n // size) * J for _, _, size, _ in plan)
    chunks = _chunk_folder(spec, out, plan, quiet, overwrite)
    bar = tqdm(total=total, unit="trial", disable=quiet, desc=spec.name, dynamic_ncols=True)
    frames, compile_s, lanes_trials = [], {}, 0
    t_run = time.perf_counter()
    for ci, (ctrl, static, size, f_q_max) in enumerate(plan):
        for lo in range(0, n, size):
            hi = min(lo + size, n)
            done = chunks / f"{ci}-{lo}.parquet"
            if done.exists():  # finished by an earlier, interrupted run of this file
                frames.append(pd.read_parquet(done))
                bar.update(J)
                continue
            if ctrl.label not in compile_s:
                t0 = time.perf_counter()
                trial_loop.warm(static, chunk_params(spec, ctrl, spec.columns(0, min(size, n)), size), f_q_max)
                compile_s[ctrl.label] = time.perf_counter() - t0
            cols = spec.columns(lo, hi)
            hist = trial_loop.run(static, chunk_params(spec, ctrl, cols, size), J, f_q_max, on_trial=lambda j: bar.update(1))
            frames.append(_frame(hist, lo, hi - lo, ctrl.label, cols))
            io.atomic_write(done, lambda p, f=frames[-1]: f.to_parquet(p, index=False))
            lanes_trials += (hi - lo) * J
    bar.close()
    run_s = time.perf_counter() - t_run - sum(compile_s.values())
    df = pd.concat(frames, ignore_index=True)
    summary = summarise(df)
    io.atomic_write(out / "learning.parquet", lambda p: df.to_parquet(p, index=False, compression="zstd"))
    io.atomic_write(out / "summary.csv", lambda p: summary.to_csv(p, index=False, float_format="%.6g"))
    draw(spec, df, pd.read_csv(out / "summary.csv"), out)  # from the committed table, as a redraw does
    # as a sweep's: meta.json what the results are (committed), run.json how this machine made them
    io.atomic_json(out / "meta.json", dict(name=spec.name, file=spec.file, hash=spec.hash, parsed=spec.parsed, trials=J,
                                           scenarios=n, converged_share=float(summary.converged.mean())))
    if lanes_trials or not (out / "run.json").exists():  # a run that computed nothing keeps the timing it found
        io.atomic_json(out / "run.json", dict(
            start_time=t_start.isoformat(), wall_time_s=time.perf_counter() - wall0, compile_s=compile_s,
            trials_per_s=lanes_trials / run_s if run_s > 0 else None, chunk_sizes={c.label: s for c, _, s, _ in plan},
            device_count=ndev, peak_rss_mb=peak_rss_mb(), versions=_versions()))
    return df


def draw(spec, df: pd.DataFrame, summary: pd.DataFrame, out: Path) -> list[Path]:
    """learning_curves.png from the trials, and on a 2-axis grid the heatmaps after the last trial;
    the PNGs written."""
    fig = plots.learning_curves_figure(df, spec.name)
    written = [out / "learning_curves.png"]
    stamp.save_png(fig, written[0], plots.learning_curves_figure, plots.file_command(spec))
    plots.plt.close(fig)
    if spec.axes and spec.plot["y"] is not None:
        final = summary.assign(converged=summary.converged.astype(float))
        for metric in MAP_METRICS:
            own = spec if metric != "converged" else dataclasses.replace(spec, plot={**spec.plot, "threshold": None})
            plots.save_heatmap(own, final, metric, out, title=f"{metric} after {spec.trials} trials", written=written)
    return written


def redraw(spec, out: Path) -> list[Path]:
    """The figures again from the committed learning.parquet and summary.csv in `out`: no simulation."""
    command = plots.file_command(spec)
    io.fresh(out / "meta.json", spec.hash, command)
    return draw(spec, pd.read_parquet(io.need(out / "learning.parquet", command)),
                pd.read_csv(io.need(out / "summary.csv", command)), out)


STATE = ".ilc-state.json"  # which file and chunking the folder's finished chunks belong to


def _chunk_folder(spec, out: Path, plan, quiet, overwrite=False) -> Path:
    """out/chunks/, holding each finished chunk (all its trials) of this file and chunking: an
    interrupted run resumes from them. Chunks of another version of the file, or of another
    chunking, are refused (resume.Refused) unless `overwrite`, which starts afresh."""
    from .runs.resume import Refused

    chunks = out / "chunks"
    state = {"hash": spec.hash, "file": spec.file, "trials": spec.trials,
             "chunk_sizes": [size for _, _, size, _ in plan]}
    old = json.loads((out / STATE).read_text()) if (out / STATE).exists() else None
    if overwrite:
        shutil.rmtree(chunks, ignore_errors=True)
    elif old is not None and old != state and chunks.exists() and any(chunks.glob("*.parquet")):
        what = ("another version of the ILC file" if old.get("hash") != spec.hash or old.get("trials") != spec.trials
                else f"chunks of {old.get('chunk_sizes')} scenarios (this run makes {state['chunk_sizes']})")
        raise Refused(f"{out} holds {what} ({old.get('file')}); pass --overwrite to replace them, or --out to "
                      "write elsewhere")
    chunks.mkdir(parents=True, exist_ok=True)
    io.atomic_json(out / STATE, state)
    kept = len(list(chunks.glob("*.parquet")))
    if kept and not quiet:
        print(f"{out}: {kept} chunk(s) were finished by an earlier run of this file; computing the rest "
              "(--overwrite recomputes them all)", flush=True)
    return chunks


def peak_rss_mb() -> float:
    """This process's peak resident memory so far, MB (Linux: ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _versions():
    from .runs.outputs import versions

    return versions()


def main(argv=None):
    ap = cli.parser(
        prog="afcjax ilc", description="Iteration-domain learning (mass ilc-trial, docs/MODEL.md 8.6): every scenario "
        "of FILE repeated over its trials: J, with M^_j(t) learnt between trials. Writes learning.parquet, "
        "summary.csv (with converged), learning_curves.png and, on a 2-axis grid, heatmaps into results/<name>/.",
        quiet="no progress bar")
    ap.add_argument("file", help="ILC file (YAML): a sweep file plus trials:, e.g. sweeps/ilc_convergence.yaml")
    ap.add_argument("--out", type=Path, help="output folder (default results/<name>)")
    ap.add_argument("--overwrite", action="store_true", help="recompute every chunk (an interrupted run of the same "
                    "file resumes from its finished chunks; another file's are refused without this)")
    ap.add_argument("--chunk-size", type=int, help="scenarios per batched call (default: the file's chunk_size, "
                    f"else what fits {trial_loop.MEMORY_BUDGET / 2**30:g} GiB)")
    ap.add_argument("--redraw", action="store_true", help="draw the figures again from the committed learning.parquet "
                    "and summary.csv in the output folder, without simulating")
    args = cli.parse(ap, argv)

    def load():
        if args.chunk_size is not None and args.chunk_size < 1:
            raise io.FileError(args.file, "--chunk-size", None, f"must be >= 1; got {args.chunk_size}")
        spec = sweepfile.load(args.file, kind="ilc")
        out = args.out or Path("results") / spec.name
        io.check_out(out)
        return spec, out

    loaded, code = io.run_or_refuse(args.file, load)
    if loaded is None:
        return code
    spec, out = loaded
    if args.redraw:
        return io.redraw_command(redraw, spec, out)
    from .runs.resume import Refused

    try:
        df = run(spec, out, quiet=args.quiet, chunk_size=args.chunk_size, overwrite=args.overwrite)
    except Refused as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # finished chunks are kept in out/chunks/
        kept = len(list((out / "chunks").glob("*.parquet"))) if (out / "chunks").exists() else 0
        print(f"\ninterrupted; {kept} finished chunk(s) kept in {out}/chunks/; rerun the same command to resume",
              file=sys.stderr)
        return 130
    if not args.quiet:
        print(io.terminal_table(pd.read_csv(out / "summary.csv").head(20)))
        meta = json.loads((out / "run.json").read_text())
        print(f"{len(df)} rows ({spec.n_scenarios()} scenarios x {spec.trials} trials) -> {out}/"
              + (f"; {meta['trials_per_s']:.0f} trials/s" if meta.get("trials_per_s") else ""))
    return 0


if __name__ == "__main__":
    cli.run(main)
