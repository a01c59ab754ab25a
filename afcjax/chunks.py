"""One chunk of a sweep: its parameters in, its rows out. Used by the local runner and by Dask workers."""
from __future__ import annotations

import itertools
import time
from typing import NamedTuple

import numpy as np
import pandas as pd

from . import core, metrics as M, params as P, parallel
from .sweepfile import static_for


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
    from . import linear

    lin = linear.linearise(static, p)
    out, status = linear.metrics(lin), lin.status
    spectral_only = set(wanted) <= set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS)
    if set(wanted) & set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS):
        from . import envelope, spectral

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


def run_local(spec, size, todo, done, compiling=lambda label, seconds=None: None):
    """All local devices; chunk k+1 is dispatched before chunk k is written. Returns compile times.
    compiling(label) is called as a controller's program starts compiling, and (label, seconds)
    when it is done."""
    pending, exes, compile_s = None, {}, {}
    for job in itertools.chain(todo, [None]):
        launched = None
        if job is not None:
            ci, lo, hi = job
            ctrl = spec.controllers[ci]
            cols = spec.columns(lo, hi)
            p = chunk_params(spec, ctrl, cols, size)
            static = static_for(spec, ctrl)
            if linear_only(spec):  # no time integration
                launched = (job, cols, linear_chunk(static, p, spec.metrics))
            else:
                if ctrl.label not in exes:  # compile once per controller, timed apart from running
                    compiling(ctrl.label)
                    t0 = time.perf_counter()
                    exes[ctrl.label] = parallel.sharded(static).lower(p).compile()
                    compile_s[ctrl.label] = time.perf_counter() - t0
                    compiling(ctrl.label, compile_s[ctrl.label])
                launched = (job, cols, with_linear(spec, static, p, exes[ctrl.label](p)))  # async dispatch
        if pending is not None:
            (pci, plo, phi), pcols, pres = pending
            done(pending[0], chunk_frame(pres, spec.controllers[pci], pcols, plo, phi))
        pending = launched
    return compile_s, []
