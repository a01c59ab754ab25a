"""One chunk of a sweep: its parameters in, its rows out. Used by the local runner and by Dask workers."""
from __future__ import annotations

import logging
import time
from typing import NamedTuple

import jax
import numpy as np
import pandas as pd

from ..simulation import core, metrics as M, parallel
from ..physics import params as P
from ..files.sweepfile import static_for

LOG = logging.getLogger(__name__)


def chunk_params(spec, ctrl, cols, size):
    """Params for the chunk's scenarios (cols: {column: values}), padded to `size` by repeating the last."""
    n = len(next(iter(cols.values()))) if cols else 1
    idx = np.minimum(np.arange(size), n - 1)
    cols = {k: np.asarray(v)[idx] for k, v in cols.items()}
    over = P.resolve_derived({**spec.base, **ctrl.base, **cols})
    over = {k: np.broadcast_to(np.asarray(v, float), (size,)) for k, v in over.items()}
    if not over:  # nothing set or swept (one scenario of defaults): still `size` lanes
        over = {"vehicle.ms0": np.full(size, P.Vehicle.ms0)}
    p, _ = core.batch_params(over, dtype=spec.model["dtype"])
    return p


class LinearOut(NamedTuple):
    """A chunk's linear-analysis outputs in the shape of core.BatchOut (no steps: no integration)."""
    metrics: dict
    status: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    n_rhs: np.ndarray


def linear_only(spec) -> bool:
    """A sweep that asks only for linear metrics runs no time integration (docs/MODEL.md 8.5)."""
    return set(spec.metrics) <= set(M.LINEAR_METRICS)


def linear_chunk(static, p, wanted=()) -> LinearOut:
    """Linear metrics per lane; with spectral or envelope metrics among `wanted`, those too. A sweep
    asking for those alone takes their status (a loop that is sampled, marginal or unstable has no
    stationary RMS: `sampled_loop`, `marginal`, `unstable`; an envelope dual that did not converge:
    `dual_failed`); mixed with the other linear metrics, the row keeps linear's status and the
    spectral columns are NaN where they do not apply."""
    from .. import linear

    lin = linear.linearise(static, p)
    out, status = linear.metrics(lin), lin.status
    spectral_only = set(wanted) <= set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS)
    if set(wanted) & set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS):
        from .. import envelope
        from ..analysis import spectral

        if set(wanted) & set(M.SPECTRAL_METRICS):
            spec_m, spec_status = spectral.sweep_metrics(lin, p, static.spectral_road)
            out.update(spec_m)
        if set(wanted) & set(M.ENVELOPE_METRICS):
            var, spec_status = ((spectral.variances(lin, p, "rational")) if static.spectral_road != "rational"
                                or not set(wanted) & set(M.SPECTRAL_METRICS) else (_squares(out), spec_status))
            aw = var["aw"] if "envelope_efficiency_aw" in wanted else None  # its own dual: solve it only if asked
            eff = envelope.efficiency(p, var["accel"], var["tyre_load"], var["travel"], aw)
            failed = (spec_status == "ok") & np.isnan(eff["envelope_efficiency"])
            spec_status = np.where(failed, "dual_failed", spec_status).astype(object)
            out.update({k: np.where(failed, np.nan, v) for k, v in eff.items() if k in M.ENVELOPE_METRICS})
        if spectral_only:
            status = spec_status
    status = np.array([M.STATUS_NAMES.index(s) for s in status])
    zero = np.zeros(len(status), int)
    return LinearOut(out, status, zero, zero, zero)


def _squares(rms: dict) -> dict:
    """The rational mean squares back from the spectral RMS columns (no second solve)."""
    names = dict(zip(("accel", "aw", "tyre_load", "travel"), M.SPECTRAL_METRICS))
    return {k: np.asarray(rms[m]) ** 2 for k, m in names.items()}


def with_linear(spec, static, p, out):
    """The simulated chunk's metrics plus the linear ones the sweep asks for (NaN where the linear
    analysis is not ok); the status stays the simulation's."""
    if not set(spec.metrics) & set(M.LINEAR_METRICS):
        return out
    return out._replace(metrics={**out.metrics, **linear_chunk(static, p, spec.metrics).metrics})


def chunk_frame(out, ctrl, cols, lo, hi):
    """The rows of scenarios [lo, hi) from a batch's outputs (padding dropped)."""
    n = hi - lo
    df = pd.DataFrame({"scenario": np.arange(lo, hi)})
    for k, v in cols.items():
        v = np.asarray(v)[:n]
        df[k] = np.asarray(P.LABELS[k], object)[v.astype(int)] if k in P.LABELS else v
    df["controller"] = ctrl.label
    for k in M.SWEEP_METRICS:
        if k in out.metrics:
            df[k] = np.asarray(out.metrics[k])[:n]
    df["status"] = M.status_names(np.asarray(out.status)[:n])
    df["steps"] = np.asarray(out.steps)[:n]
    df["rejected"] = np.asarray(out.rejected)[:n]
    df["rhs_evals"] = np.asarray(out.n_rhs)[:n]
    return df


def compile_segmented(static, p):
    """The three programs of parallel.segmented(static), compiled for the shape of p."""
    start, advance, finish = parallel.segmented(static)
    prepared, carry = parallel.split_shapes(jax.eval_shape(start, p))
    budget = jax.ShapeDtypeStruct((len(p.vehicle.ms0),), np.int32)
    return (start.lower(p).compile(), advance.lower(prepared, carry, budget).compile(),
            finish.lower(p, prepared, carry).compile())


# A segment is sized to last about this long (its iteration budget follows the measured rate): long
# enough that the host's check between segments costs nothing measurable, short enough for a bar.
SEGMENT_S = 0.5


def run_segments(exes, static, p, progress=lambda share: None, between=lambda: None, budget=None):
    """One chunk a segment at a time, calling progress(share of its simulated time done) after each.

    The next segment is queued before the host reads the last one, so the device never waits for
    the host; once every lane is done the queued segment runs no iteration (the carry comes back
    as it went in). between() runs once the first segment is queued (the previous chunk's rows are
    written then). budget: {"n": iterations} carried from chunk to chunk of one controller, so a
    chunk starts at the rate the last one measured."""
    start, advance, finish = exes
    lanes = len(p.vehicle.ms0)
    budget = {"n": 64} if budget is None else budget
    prepared, carry = start(p)
    queue = lambda c, n: (advance(prepared, c, np.full(lanes, n, np.int32)), n)
    pending = queue(carry, budget["n"])
    between()
    t_last = None  # the first segment may have finished during between(): its time is not measured
    while True:
        (cur, n_cur), pending = pending, None
        pending = queue(cur, budget["n"])
        done = bool(np.all(cur["done"]))  # waits for cur; `pending` is already queued behind it
        now = time.perf_counter()
        progress(core.batch_progress(static, cur))
        if done:
            return finish(p, prepared, pending[0])
        if t_last is not None:
            rate = n_cur / max(now - t_last, 1e-3)
            budget["n"] = max(8, int(np.clip(rate * SEGMENT_S, budget["n"] / 4, 4 * budget["n"])))
        t_last = now


def run_local(spec, size, todo, done, compiling=lambda label, seconds=None: None, progress=lambda job, share: None):
    """All local devices, each chunk run a segment at a time (progress(job, share) after each).
    While chunk k+1's first segment runs, the host writes chunk k and builds chunk k+2's parameters,
    so the device does not wait for either. Returns compile times. compiling(label) is called as a
    controller's programs start compiling, and (label, seconds) when they are done."""
    exes, compile_s, budgets = {}, {}, {}
    written, jobs = [], iter(todo)

    def prepared():
        job = next(jobs, None)
        if job is None:
            return None
        ci, lo, hi = job
        cols = spec.columns(lo, hi)
        return job, cols, chunk_params(spec, spec.controllers[ci], cols, size)

    def write():  # the chunk before the one now running
        while written:
            (ci, lo, hi), cols, out, seconds = written.pop()
            frame = chunk_frame(out, spec.controllers[ci], cols, lo, hi)
            LOG.info("%s, scenarios %d-%d: %.2f s, %s", spec.controllers[ci].label, lo, hi - 1, seconds,
                     ", ".join(f"{n} {s}" for s, n in frame["status"].value_counts().items()))
            done((ci, lo, hi), frame)

    nxt = prepared()
    while nxt is not None:
        job, cols, p = nxt
        ctrl = spec.controllers[job[0]]
        static = static_for(spec, ctrl)

        def between():
            nonlocal nxt
            write()
            nxt = prepared()

        t0 = time.perf_counter()
        if linear_only(spec):  # no time integration
            out = linear_chunk(static, p, spec.metrics)
            seconds = time.perf_counter() - t0
            between()
        else:
            if ctrl.label not in exes:  # compile once per controller, timed apart from running
                compiling(ctrl.label)
                t0 = time.perf_counter()
                exes[ctrl.label] = compile_segmented(static, p)
                compile_s[ctrl.label] = time.perf_counter() - t0
                compiling(ctrl.label, compile_s[ctrl.label])
                LOG.info("%s: start, advance and finish for %d lanes compiled or loaded in %.2f s", ctrl.label,
                         size, compile_s[ctrl.label])
            t0 = time.perf_counter()
            out = run_segments(exes[ctrl.label], static, p, lambda share, job=job: progress(job, share), between,
                               budgets.setdefault(ctrl.label, {"n": 64}))
            out = with_linear(spec, static, p, out)
            seconds = time.perf_counter() - t0  # with the host's work on its neighbours, which overlaps it
        written.append((job, cols, out, seconds))
    write()
    return compile_s, []
