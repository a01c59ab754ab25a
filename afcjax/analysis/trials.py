"""The trial loop of `mass: ilc-trial` (docs/MODEL.md 8.6): one compiled program per configuration
solves one trial of a batch and returns the next trial's M^ knots; Python repeats it J times.

The disturbances, road and sensor-noise seeds are parameters of the lane, so every trial sees
the same ones: the repetition ILC relies on. A lane whose trial fails (diverged, max_steps, or
mhat_nonpositive: the trial ran with an estimated mass M^ <= 0 somewhere, which no body has) keeps
that status, with NaN metrics, for the rest of its trials; its learning stops there.
"""
from __future__ import annotations

import dataclasses
import functools

import jax.numpy as jnp
import numpy as np

from ..simulation import core, dopri, metrics as M, parallel
from ..physics import learning, model, params as P

TRIAL_METRICS = M.TRIAL_METRICS
# Bytes per lane and save-grid point a trial holds at its peak: measured 4.3 float64 words (0.69 MB a
# lane for 20 s at 1 ms, docs/MODEL.md 8.6), sized at 6 for a margin.
BYTES_PER_POINT = 8 * 6
MEMORY_BUDGET = 2 * 2**30  # bytes a chunk may hold; sets the default chunk size


def trial_static(static: P.Static) -> P.Static:
    """The configuration a trial runs: every grid point recorded (e and e' for the update)."""
    return dataclasses.replace(static, save_stride=1)


def recorded(static: P.Static):
    """What a trial records on the save grid: the measured error and its rate, as the ILC law reads them."""
    lay = model.layout(static)

    def obs(t, y, dy, p):
        st = model.with_road(lay.view(y), lambda: model.road(static, p, t))
        m = model.measure(static, p, st, model._noise(static, p, t))
        return jnp.stack([m.e, m.de])

    return obs


def trial_step(static: P.Static, p: P.Params, knots):
    """Trial j of a batch: knots (lanes, K) of M^_j -> (metrics, status, steps, knots of trial j + 1)."""
    stride = static.n_grid // (knots.shape[-1] - 1)
    sol = core.solve_one(static, p, observe=recorded(static), mhat_spline=learning.coefficients(knots))
    ok = sol.status == dopri.OK
    m = M.compute(sol._replace(y=sol.y.T, obs_max=sol.obs_max.T), p, static)
    e, de = (jnp.where(ok[:, None], sol.traj[..., i], 0.0) for i in range(2))
    new, m_j = learning.update(knots, e, de, p, static.dt_save, stride)
    m_j = jnp.clip(m_j, p.afc.mass_min[:, None], p.afc.mass_max[:, None])
    nan = lambda x: jnp.where(ok, x, jnp.nan)
    out = {k: m[k] for k in TRIAL_METRICS if k in m}
    out.update(mhat_min=nan(m_j.min(-1)), mhat_max=nan(m_j.max(-1)), mhat_mean=nan(m_j.mean(-1)))
    return out, sol.status, sol.n_accepted, jnp.where(ok[:, None], new, knots)


@functools.lru_cache(maxsize=16)
def compiled(static: P.Static):
    return parallel.over_lanes(functools.partial(trial_step, static))


_EXECUTABLES = {}


def executable(static: P.Static, p: P.Params, knots):
    """The trial program compiled for this batch shape (once; later calls reuse it)."""
    key = (static, np.shape(p.afc.mass0), knots.shape, str(knots.dtype))
    if key not in _EXECUTABLES:
        _EXECUTABLES[key] = compiled(static).lower(p, knots).compile()
    return _EXECUTABLES[key]


def warm(static: P.Static, p: P.Params, f_q_max: float):
    """Compile the trial program for this batch (so that compile time can be timed apart)."""
    static = trial_static(static)
    executable(static, p, learning.initial_knots(p, n_knots(static, f_q_max), jnp.dtype(static.dtype)))


def n_knots(static: P.Static, f_q_max: float) -> int:
    return static.n_grid // learning.knot_stride(static.n_grid, static.dt_save, f_q_max) + 1


def chunk_size(static: P.Static, n: int, asked: int | None = None, budget: int = MEMORY_BUDGET) -> int:
    """Lanes per chunk for n scenarios: `asked`, else what fits `budget` bytes (BYTES_PER_POINT per
    lane and grid point); at most n, rounded up to a multiple of the device count."""
    fits = max(1, budget // (BYTES_PER_POINT * (static.n_grid + 1)))
    return parallel.round_up(min(asked or fits, n), parallel.n_devices())


def run(static: P.Static, p: P.Params, trials: int, f_q_max: float, on_trial=None):
    """J trials of one batch (p's leaves (lanes,), lanes a multiple of the device count).

    Returns {name: (trials, lanes)} with the TRIAL_METRICS, `status` (ints) and `steps`.
    on_trial(j): called after each trial (progress)."""
    static = trial_static(static)
    dtype = jnp.dtype(static.dtype)
    knots = learning.initial_knots(p, n_knots(static, f_q_max), dtype)
    step = executable(static, p, knots)
    lanes = np.asarray(p.afc.mass0).shape[0]
    failed = np.full(lanes, -1)  # the status a lane failed with (-1: none yet)
    hist = {k: [] for k in TRIAL_METRICS + ("status", "steps")}
    for j in range(trials):
        out, status, steps, knots = step(p, knots)
        status = np.asarray(status)
        status = np.where((status == dopri.OK) & ~(np.asarray(out["mhat_min"]) > 0), M.MHAT_NONPOSITIVE, status)
        stopped = failed >= 0
        failed = np.where(~stopped & (status != dopri.OK), status, failed)
        for k in TRIAL_METRICS:
            hist[k].append(np.where(stopped, np.nan, np.asarray(out[k])))
        hist["status"].append(np.where(stopped, failed, status))
        hist["steps"].append(np.where(stopped, 0, np.asarray(steps)))
        if on_trial:
            on_trial(j)
    return {k: np.stack(v) for k, v in hist.items()}


MASS_DRIFT = 0.01  # a settled estimate: its min, mean and max each move by at most 1% over the last trial


def converged(e_rms: np.ndarray, status: np.ndarray, mhat=(), tol: float = 0.05) -> np.ndarray:
    """Per lane (columns of (trials, lanes)): the last trial's e_rms within `tol` of the best trial's,
    with no failed trial, and the estimate settled: each of `mhat` (the trials' min, mean and max
    of M^_j(t)) within MASS_DRIFT of itself from the last trial but one (docs/MODEL.md 8.6). A flat
    e_rms alone calls a lane converged while M^ still drifts: under forgetting without the window,
    min M^ still falls by 4% a trial at trial 19 while e_rms moves by 0.05%."""
    ok = (status == dopri.OK).all(axis=0)
    with np.errstate(invalid="ignore"):
        out = ok & (e_rms[-1] <= (1.0 + tol) * np.nanmin(np.where(np.isfinite(e_rms), e_rms, np.inf), axis=0))
        for m in mhat:
            if len(m) > 1:
                out &= np.abs(m[-1] - m[-2]) <= MASS_DRIFT * np.abs(m[-1])
    return out
