"""`python -m afcjax.sweep FILE`: thousands of scenarios in parallel, robustness maps.

Flow: sweep file -> validated spec (sweepfile) -> chunks of scenarios, evenly sized and named in
the out dir (resume) -> one batched call per chunk on all local devices (chunks.run_local) or on a
Dask cluster (cluster) -> chunk Parquet files (atomic, so an interrupted sweep resumes) -> streamed
reductions (reduce) -> results.parquet/csv, summary, maps and trajectories (outputs).
"""
from __future__ import annotations

import json
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from . import cli
from .runs import cluster, dryrun, reduce
from .files import io, sweepfile
from .simulation import parallel
from .runs.chunks import run_local
from .runs.outputs import (MAPS, RUN, TRAJECTORY_FIGURE, assemble, draw_maps, load_results, redraw, save_trajectories,
                           units, versions)
from .runs.resume import Refused, all_jobs, chunk_path, chunk_size_for, is_job, job_scenarios, n_jobs, prepare_out
from .files.sweepfile import static_for

# What the tests, benchmarks and notebooks reach through `sweep`, wherever it is defined.
__all__ = ["run", "main", "Ran", "ChunksFailed", "Refused", "load_results", "redraw", "chunk_size_for",
           "all_jobs", "run_local", "static_for", "TRAJECTORY_FIGURE", "MAPS", "RUN"]


def run(spec, out: Path, *, overwrite=False, quiet=False, chunk_size=None, dask_workers=None, scheduler=None,
        cache_dir=None, load=True, after_chunk=None, before_chunk=None):
    """Run (or resume) a sweep into `out`; returns the results DataFrame, or with load=False only
    a `Ran` (row count, chunks computed by this run, the summary table).

    dask_workers / scheduler: run the chunks on a Dask LocalCluster of that many worker
    processes, or on the cluster at that address (see afcjax.runs.cluster); same files either way.
    Scenarios are built chunk by chunk from their indices (afcjax.files.scenarios): memory is bounded
    by the chunk size, not the sweep size: the results files, summaries, cells and maps are
    streamed from the chunk files (afcjax.runs.reduce). Only load=True reads the whole table back.
    after_chunk(n): called once the n-th chunk of this run is on disk (the tests stop or pause a
    run there); before_chunk(ci, lo): called on a Dask worker before it computes a chunk (the
    tests inject faults there); it must pickle.
    """
    from tqdm import tqdm

    t_start, wall0 = datetime.now(timezone.utc), time.perf_counter()
    n, ndev = spec.n_scenarios(), parallel.n_devices()
    size = chunk_size_for(spec, chunk_size)
    for w in spec.warnings:
        print(f"warning: {spec.file}: {w}", file=sys.stderr)
    prepare_out(spec, out, overwrite, size)
    total = n_jobs(spec, size)
    have = {p.name for p in (out / "chunks").iterdir()}
    todo = (j for j in all_jobs(spec, size) if chunk_path(out, j[0], j[1]).name not in have)
    resumed = sum(1 for name in have if is_job(name, spec, size))  # without listing every job
    if resumed and not quiet:
        print(f"{out}: {resumed} of {total} chunk(s) were computed by an earlier run of this file; "
              + ("nothing to compute" if resumed == total else f"computing the other {total - resumed}")
              + " (--overwrite recomputes them all)", flush=True)
    # The bar counts rows, a scenario under one controller (a sweep of few chunks still says how far
    # it is), and a ticker redraws it every second so that its clock runs while a chunk computes.
    done_before = sum(job_scenarios(name, spec, size) for name in have)
    bar = tqdm(total=n * len(spec.controllers), initial=done_before, unit="row", disable=quiet,
               desc=spec.name, dynamic_ncols=True)
    ticking = _tick(bar)
    count = {"chunks": 0, "rows": 0}
    t_run = time.perf_counter()
    clock = {"rate_from": t_run}  # the bar's rate and ETA leave compile time out

    credited = {}  # rows of a running chunk already on the bar, by its share of simulated time

    def progress(job, share):
        ci, lo, hi = job
        k = min(hi - lo - 1, int(share * (hi - lo)))  # the whole chunk only once it is written
        bar.update(max(0, k - credited.get(job, 0)))
        credited[job] = max(k, credited.get(job, 0))

    def done(job, df):
        ci, lo, hi = job
        io.atomic_write(chunk_path(out, ci, lo), lambda p: df.to_parquet(p, index=False))
        count["chunks"] += 1
        count["rows"] += hi - lo
        bar.update(hi - lo - credited.pop(job, 0))
        bar.set_postfix_str(f"{resumed + count['chunks']} of {total} chunks")
        if after_chunk is not None:
            try:
                after_chunk(count["chunks"])
            except BaseException:
                ticking.set()
                bar.close()
                raise

    def compiling(label, seconds=None):
        """Say what the bar is waiting for, and keep compile time out of its rate and ETA."""
        if seconds is None:
            bar.set_postfix_str(f"compiling {label} ...")
            return
        clock["rate_from"] += seconds
        if bar.disable:  # --quiet: a disabled bar keeps no clock
            return
        bar.start_t += seconds
        bar.last_print_t += seconds
        bar.set_postfix_str(f"{label} compiled in {seconds:.0f} s")

    if dask_workers or scheduler:
        compile_s, failed = cluster.run_chunks(spec, size, ndev, todo, done, n_workers=dask_workers,
                                               address=scheduler, cache_dir=cache_dir, before_chunk=before_chunk)
    else:
        compile_s, failed = run_local(spec, size, todo, done, compiling, progress)
    ticking.set()
    bar.close()
    run_s = time.perf_counter() - t_run
    wall = time.perf_counter() - wall0
    paths = lambda: (p for p in (chunk_path(out, ci, lo) for ci, lo, _ in all_jobs(spec, size)) if p.exists())
    if failed and next(paths(), None) is None:  # every chunk failed: nothing to assemble
        raise ChunksFailed(failed)
    assemble(out, paths)
    red = reduce.sweep(spec, paths)
    # meta.json says what the results are (committed: the same bytes from every run of the file);
    # run.json how this machine made them (git-ignored; a run that computed nothing keeps the one it found)
    io.atomic_json(out / "meta.json", dict(
        name=spec.name, sweep_file=spec.file, sweep_hash=spec.hash, sweep=spec.parsed, scenarios=n, rows=red.rows,
        failed_chunks=failed, units=units(spec), warnings=spec.warnings, status_counts=red.status_counts))
    if count["chunks"] or not (out / RUN).exists():
        io.atomic_json(out / RUN, dict(
            versions=versions(), start_time=t_start.isoformat(), wall_time_s=wall,
            rows_per_s=(count["rows"] / run_s) if count["rows"] else None,
            chunk_size=size, device_count=ndev, compile_s=compile_s,
            backend=("dask " + (scheduler or f"LocalCluster({dask_workers})")) if (dask_workers or scheduler) else "local",
            resumed_chunks=resumed, computed_chunks=count["chunks"]))
    io.atomic_write(out / "summary.csv", lambda p: red.summary.to_csv(p, index=False, float_format="%.6g"))
    if red.cells is not None:
        io.atomic_write(out / "cells.csv", lambda p: red.cells.to_csv(p, index=False, float_format="%.6g"))
    if spec.plot["x"] is not None:  # no axis (one scenario, or samples only): no map to draw
        frame = red.plot_frame.copy()
        frame.attrs = {**red.plot_frame.attrs, "positive": red.positive}  # kept in the Parquet file
        io.atomic_write(out / MAPS, lambda p: frame.to_parquet(p, index=False, compression="zstd"))
        draw_maps(spec, frame, out)
    if spec.trajectories["scenarios"] or spec.trajectories["worst"]:
        save_trajectories(spec, red.picks, out)
    if failed:
        raise ChunksFailed(failed)
    if not load:
        return Ran(red.rows, count["chunks"], red.summary)
    df = pd.read_parquet(out / "results.parquet")
    df.attrs["computed_chunks"] = count["chunks"]
    return df


def _tick(bar, every=1.0) -> threading.Event:
    """Redraw `bar` every `every` seconds (elapsed time, ETA) until the returned event is set."""
    stop = threading.Event()
    if not bar.disable:
        def run():
            while not stop.wait(every):
                bar.refresh()
        threading.Thread(target=run, daemon=True, name="afcjax-progress").start()
    return stop


class Ran(NamedTuple):
    rows: int
    computed_chunks: int
    summary: pd.DataFrame


class ChunksFailed(Exception):
    """Some chunks raised on every retry; they are listed in meta.json and missing from the results."""


def main(argv=None, hooks=None):
    """hooks: sweep.run's after_chunk / before_chunk, for the tests."""
    ap = cli.parser(
        prog="afcjax sweep", description="Run a sweep file: scenarios x controllers, in parallel, "
        "into results/<name>/ (results.parquet/csv, summary.csv, meta.json, heatmaps).",
        quiet="no progress bar")
    ap.add_argument("file", nargs="?", help="sweep file (YAML), e.g. sweeps/payload.yaml")
    ap.add_argument("--list-params", action="store_true", help="print every parameter (unit, default, allowed "
                    "values, who reads it) as a Markdown table and exit")
    ap.add_argument("--list-metrics", action="store_true", help="print every result column (unit, meaning, which way "
                    "is worse) as a Markdown table and exit (docs/METRICS.md)")
    ap.add_argument("--schema", choices=("sweep", "ilc", "tune"), nargs="?", const="sweep",
                    help="print the JSON Schema of sweep (default), ILC or tune files and exit (docs/schema/)")
    ap.add_argument("--out", type=Path, help="output folder (default results/<name>)")
    ap.add_argument("--overwrite", action="store_true", help="replace results of a changed sweep file")
    ap.add_argument("--chunk-size", type=int, help="at most this many scenarios per batched call, shared evenly "
                    "over the fewest such chunks (default from the file, else 1 024 per CPU device, 32 768 per GPU)")
    ap.add_argument("--dask", type=int, metavar="N", help="run chunks on a local Dask cluster of N worker processes")
    ap.add_argument("--scheduler", metavar="ADDR", help="run chunks on an existing Dask cluster, e.g. tcp://host:8786")
    ap.add_argument("--cache-dir", help="persistent JAX compilation cache for this process and the workers")
    ap.add_argument("--dry-run", action="store_true", help="print the scenario and chunk counts, controllers, varying "
                    "parameters and warnings, and for a sweep of more than "
                    f"{dryrun.SMALL * dryrun.LANES_PER_DEVICE} scenarios per device an estimated wall time from a "
                    "short calibration; write nothing")
    ap.add_argument("--force", action="store_true",
                    help=f"run a sweep of more than {sweepfile.MAX_ROWS:,} rows (scenarios x controllers)")
    ap.add_argument("--redraw", action="store_true", help="draw the figures again from the committed heatmap.parquet "
                    "and trajectories_figure.parquet in the output folder, without simulating (python -m afcjax.figures: "
                    "all)")
    args = cli.parse(ap, argv)
    if args.list_params:
        from .files import paramdoc

        print(paramdoc.markdown(), end="")
        return 0
    if args.list_metrics:
        from .files import paramdoc

        print(paramdoc.metrics_markdown(), end="")
        return 0
    if args.schema:
        from .files import schema

        print(schema.text(args.schema), end="")
        return 0
    if args.file is None:
        ap.error("a sweep file is required (or --list-params, --list-metrics, --schema)")
    try:
        if args.chunk_size is not None and args.chunk_size < 1:
            raise io.FileError(args.file, "--chunk-size", None, f"must be >= 1; got {args.chunk_size}")
        spec = sweepfile.load(args.file, force=args.force)
        out = args.out or Path("results") / spec.name
        io.check_out(out)
        if args.redraw:
            return io.redraw_command(redraw, spec, out)
        if args.dry_run:
            size = chunk_size_for(spec, args.chunk_size)
            print("\n".join(dryrun.describe(spec, size)), flush=True)
            print("\n".join(dryrun.calibrate(spec)))
            return 0
        if args.cache_dir:
            import jax

            jax.config.update("jax_compilation_cache_dir", args.cache_dir)
        ran = run(spec, out, overwrite=args.overwrite, quiet=args.quiet, chunk_size=args.chunk_size,
            dask_workers=args.dask, scheduler=args.scheduler, cache_dir=args.cache_dir, load=False,
                  **(hooks or {}))
    except ChunksFailed as e:
        print(f"error: {len(e.args[0])} chunk(s) failed after retries and are missing from the results "
              f"(listed in meta.json): {e.args[0]}", file=sys.stderr)
        return 1
    except (io.FileError, Refused) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # a bad value found while expanding the scenarios
        print(f"error: {args.file}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        print(f"\ninterrupted{': ' + str(e) if str(e) else ''}; rerun the same command to resume", file=sys.stderr)
        return 130
    meta = json.loads((out / RUN).read_text())
    if not args.quiet:
        print(io.terminal_table(pd.read_csv(out / "summary.csv"), "controller"))
        if ran.computed_chunks:
            print(f"{ran.rows} rows in {meta['wall_time_s']:.1f} s on {meta['device_count']} device(s) -> {out}/")
        else:
            print(f"{ran.rows} rows, all computed by an earlier run (in {meta['wall_time_s']:.1f} s) -> {out}/")
    return 0


if __name__ == "__main__":
    cli.run(main)
