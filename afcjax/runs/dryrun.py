"""`afcjax sweep FILE --dry-run`: what a sweep would run, and about how long it would take.

Nothing is written. The estimate comes from a short calibration: per controller, one compile
and one batched run of scenarios spread evenly over the sweep (a corner of the grid can be
much faster or slower than the rest).
"""
from __future__ import annotations

import time

import numpy as np

from ..physics import params as P
from ..simulation import parallel
from .chunks import chunk_params, compile_segmented, run_segments
from ..files.sweepfile import static_for


def _fmt_s(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.1f} h"


def describe(spec, size) -> list[str]:
    n, nc = spec.n_scenarios(), len(spec.controllers)
    chunks = -(-n // size)
    lines = [f"{spec.file}: sweep {spec.name!r}: {n:,} scenarios x {nc} controller(s) = {n * nc:,} rows, "
             f"{chunks * nc:,} chunk(s) of {size} on {parallel.n_devices()} device(s)"]
    for c in spec.controllers:
        lines.append(f"  controller {c.label}: {c.describe()}" + (f"; base {c.base}" if c.base else ""))
    if spec.samples:
        s = spec.samples
        lines.append(f"  varying ({s['method']} draws, seed {s['seed']}):")
        lines += [f"    {k}: [{lo:g}, {hi:g}] {P.UNITS.get(k, '')}" for k, (lo, hi) in s["ranges"].items()]
    elif spec.axes:
        lines.append("  varying (grid):")
        lines += [f"    {k}: {len(v)} values, {np.min(v):g} to {np.max(v):g} {P.UNITS.get(k, '')}"
                  for k, v in spec.axes.items()]
    else:
        lines.append("  varying: nothing (one scenario)")
    lines += [f"  warning: {w}" for w in spec.warnings]
    return lines


SMALL = 4  # a sweep of at most SMALL calibration batches is not calibrated: the run costs about as much
LANES_PER_DEVICE = 64  # a calibration batch


def calibrate(spec, lanes_per_device=LANES_PER_DEVICE) -> list[str]:
    """Compile and run a small, evenly spread batch per controller; estimate the whole sweep. A
    small sweep is not calibrated: its compile is most of its run, so the estimate would cost
    about as much as the run itself."""
    ndev = parallel.n_devices()
    n = spec.n_scenarios()
    k = parallel.round_up(min(n, lanes_per_device * ndev), ndev)
    if n <= SMALL * lanes_per_device * ndev:
        return [f"no wall-time estimate: {n:,} scenarios per controller is at most {SMALL} calibration batches "
                f"({lanes_per_device * ndev} scenarios each), so calibrating costs about what running does "
                "(one compile per controller, then seconds); nothing written"]
    idx = np.unique(np.linspace(0, n - 1, min(k, n)).round().astype(np.int64))
    cols = spec.space.at(idx)
    lines, total = [], 0.0
    for ctrl in spec.controllers:
        p = chunk_params(spec, ctrl, cols, k)
        static = static_for(spec, ctrl)
        t0 = time.perf_counter()
        exes = compile_segmented(static, p)  # the run's three programs, for the calibration's smaller batch
        t1 = time.perf_counter()
        out = run_segments(exes, static, p)
        np.asarray(out.status)
        run_s = time.perf_counter() - t1
        rate = len(idx) / run_s
        est = (t1 - t0) + n / rate
        total += est
        bad = int(np.sum(np.asarray(out.status)[:len(idx)] != 0))
        lines.append(f"  calibration {ctrl.label}: {len(idx)} scenarios in {run_s:.2f} s ({rate:,.0f} scen/s) "
                     f"after {t1 - t0:.1f} s compile; {bad} of them not ok -> ~{_fmt_s(est)}")
    lines.append(f"estimated wall time: ~{_fmt_s(total)} (small calibration batches run slower per scenario than "
                 f"full chunks, so this leans long); nothing written")
    return lines
