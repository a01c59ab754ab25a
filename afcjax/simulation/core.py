"""Build, cache and call the compiled batched solver; the public `simulate` API."""
from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from . import dopri, metrics
from ..physics import model, params as P, roads
from ..physics.roads import breakpoints


def default_max_steps(static: P.Static, ts_min: float, speed_max: float = 0.0) -> int:
    """Enough steps for the run: adaptive steps plus, when sampled, one per sample instant, and
    on the iso8608 road some per period of its highest temporal frequency speed * N_MAX."""
    base = int(2000 * static.t_end) + 1000
    if static.road == "iso8608":
        base += int(20 * static.t_end * speed_max * roads.N_MAX)
    if static.sampled:
        base += int(1.2 * static.t_end / ts_min) + 1000
    return base


def solve_one(static: P.Static, p: P.Params, *, observe=None, mhat_spline=None) -> dopri.Solution:
    """The vector field, integrator and observations wired together (pure JAX).

    p's leaves are scalars (one lane) or (lanes,) arrays; the Solution is lanes-last.
    observe: what a trajectory records (default model.observe); mhat_spline: under `ilc-trial`,
    the trial's M^_j(t) (learning.coefficients)."""
    f, y0, p, kw = _wiring(static, p, observe, mhat_spline)
    return _law_status(dopri.solve(f, y0, p, **kw), p)


def _wiring(static: P.Static, p: P.Params, observe=None, mhat_spline=None):
    """(vector field, initial state, prepared params, dopri keywords) of one configuration."""
    p = model.prepare(static, p, mhat_spline)
    f, kw = _solver(static, p, observe)
    return f, model.initial_state(p, jnp.dtype(static.dtype), static), p, kw


def _solver(static: P.Static, p, observe=None):
    """(vector field, dopri keywords) of one configuration, from prepared params."""
    sampled = static.sampled
    grid = dopri.Grid(static.t_end, static.n_grid, static.save_stride, static.points_per_step)
    lay = model.layout(static)
    kw = dict(
        grid=grid, observe=observe or model.observe(static), extremes=model.extremes(static),
        breakpoints=breakpoints(static.road, p.disturbance, static.t_end,
                                (model.ride_start(p),) if lay.ride is not None else ()),
        rtol=p.solver.rtol, atol=p.solver.atol, h_min=p.solver.h_min, h_max=p.solver.h_max,
        period=p.afc.Ts if sampled else jnp.inf,
        update=model.sample_update(static) if sampled else None,
        diverged=model.diverged(static), error_mask=lay.error_mask, max_steps=static.max_steps,
        dynamic_rows=lay.n_dynamic,
    )
    return model.vector_field(static), kw


def _law_status(sol: dopri.Solution, p) -> dopri.Solution:
    """A law whose gains could not be computed (an LQI Riccati solve that failed) marks its lanes."""
    if p.law_ok is None:
        return sol
    return sol._replace(status=jnp.where(p.law_ok, sol.status, metrics.RICCATI_FAILED).astype(sol.status.dtype))


class BatchOut(NamedTuple):
    metrics: dict  # name -> (n,)
    status: jax.Array
    steps: jax.Array
    rejected: jax.Array
    n_rhs: jax.Array
    traj: jax.Array | None  # (n, n_t, len(model.OBS))


TRACES = {"solve_batch": 0}  # incremented only while tracing: lets tests assert "no recompile"


def solve_batch(static: P.Static, p: P.Params) -> BatchOut:
    """A batch: every leaf of p is (lanes,); the integrator runs all lanes natively."""
    TRACES["solve_batch"] += 1
    return _batch_out(solve_one(static, p), p, static)


def _batch_out(sol: dopri.Solution, p: P.Params, static: P.Static) -> BatchOut:
    sol = sol._replace(y=sol.y.T, obs_max=sol.obs_max.T)  # lanes first
    m = metrics.compute(sol, p, static)
    return BatchOut(m, sol.status, sol.n_accepted, sol.n_rejected, sol.n_rhs, sol.traj)


# solve_batch in three programs, for a caller that shows progress between segments of the loop
# (a sweep chunk): batch_start(p) -> (prepared, carry); batch_advance(prepared, carry, budget) ->
# carry, at most budget[0] more iterations; batch_finish(p, prepared, carry) -> BatchOut. The
# prepared params (a road table, LQI gains) are built once, in batch_start. What passes between the
# programs is private to each device: every leaf gets a leading axis of 1 on the way out and loses it
# on the way in, so that parallel.over_lanes can split it along that axis whatever its own shape.
def _private(tree):
    return jax.tree_util.tree_map(lambda a: jnp.asarray(a)[None], tree)


def _own(tree):
    return jax.tree_util.tree_map(lambda a: a[0], tree)


def batch_start(static: P.Static, p: P.Params):
    f, y0, q, kw = _wiring(static, p)
    return _private(q), _private(dopri.start(f, y0, q, **kw))


def batch_advance(static: P.Static, prepared, carry: dict, budget: jax.Array) -> dict:
    q = _own(prepared)
    f, kw = _solver(static, q)
    return _private(dopri.advance(f, _own(carry), q, budget[0], **kw))


def batch_finish(static: P.Static, p: P.Params, prepared, carry: dict) -> BatchOut:
    q = _own(prepared)
    f, kw = _solver(static, q)
    return _batch_out(_law_status(dopri.finish(f, _own(carry), q, **kw), q), p, static)


def batch_progress(static: P.Static, carry: dict) -> float:
    """The share of the batch's simulated time done (a lane that stopped early counts as done)."""
    t, done = np.asarray(carry["t"]), np.asarray(carry["done"])
    return float(np.mean(np.where(done, 1.0, np.minimum(t / static.t_end, 1.0))))


# LLVM fast math on XLA CPU with NaN, inf, division and library-function semantics kept:
# what remains is reassociation and FMA contraction. Metrics move by ~1e-12 relative, step
# counts not at all, and the loop runs 6-16% faster (A/B, benchmarks/NOTES.md). NaN and inf
# checks (divergence, status) still work, which is why the `honor` options are spelled out.
CPU_OPTIONS = {"xla_cpu_enable_fast_math": True, "xla_cpu_fast_math_honor_nans": True,
               "xla_cpu_fast_math_honor_infs": True, "xla_cpu_fast_math_honor_division": True,
               "xla_cpu_fast_math_honor_functions": True}


def compiler_options():
    """afcjax's XLA options for the default backend (CPU_OPTIONS on CPU; none elsewhere)."""
    return CPU_OPTIONS if jax.default_backend() == "cpu" else None


def jit(fn):
    """jax.jit with afcjax's compiler options."""
    return jax.jit(fn, compiler_options=compiler_options())


@functools.lru_cache(maxsize=64)
def compiled(static: P.Static):
    """jit(solve_batch) for one static config; one compile per batch shape."""
    return jit(functools.partial(solve_batch, static))


def resolve_auto(static: P.Static, value, drawn=()) -> P.Static:
    """Fill the automatic settings: max_steps, grid points per step (which caps h), the ride
    states, and static.branches: whether the actuator lag, saturation and slew, the unilateral tyre,
    bump stops, sensor errors and the one-sample delay are compiled in (only if some scenario uses
    them: tau > 0, a finite f_max, ...), which noise channels, and the road table's shape.
    value(path): every value the parameter takes in the batch; drawn: the paths drawn at random,
    whose value() are only their range's ends.

    Measured optimum (benchmarks/NOTES.md): PD's smooth response is step-cap bound and runs
    fastest with 11 points (h < 10.9 ms); AFC's 10 Hz wheel ring bounds its steps by accuracy,
    and it runs fastest with 5 (h < 4.95 ms), where the recording costs less.
    """
    if not (static.sampled):
        static = static.with_branches(delay=False)  # only the sampled AFC loop has it
    if static.law is None:
        static = static.with_branches(lag=False, saturation=False, slew=False, sensors=False)
    if static.points_per_step == 0:
        static = dataclasses.replace(static, points_per_step=5 if static.afc else 11)
    if static.max_steps == 0:
        ts_min = float(np.min(np.asarray(value("afc.Ts"))))
        speed = float(np.max(np.asarray(value("disturbance.road.speed"))))
        static = dataclasses.replace(static, max_steps=default_max_steps(static, ts_min, speed))
    nonzero = lambda a: a != 0
    auto = {"lag": (("actuator.tau",), lambda a: a > 0), "saturation": (("actuator.f_max",), np.isfinite),
            "unilateral": (("tyre.unilateral",), lambda a: a > 0), "stops": (("stops.gap",), np.isfinite),
            "sensors": (P.SENSOR_PATHS, nonzero), "delay": (("afc.delay",), nonzero),
            "slew": (("actuator.slew",), np.isfinite)}
    for name, (paths, on) in auto.items():
        if getattr(static.branches, name) is None:
            hit = any(np.any(on(np.asarray(value(path), float))) for path in paths)
            static = static.with_branches(**{name: bool(hit)})
    if static.branches.noise is None:
        from ..physics.sensors import CHANNELS, RMS_PATHS

        static = static.with_branches(noise=tuple(
            c for c, path in zip(CHANNELS, RMS_PATHS) if np.any(np.asarray(value(path), float) != 0)))
    if static.ride is None:
        static = dataclasses.replace(static, ride=P.ride_on(static))
    if static.branches.road_table is None:
        static = static.with_branches(road_table=road_table(static, value, drawn))
    return static


def road_table(static: P.Static, value, drawn) -> tuple:
    """The iso8608 road's table shape: distinct (seed, waviness) pairs at most the product of
    their distinct values, over x up to speed (t_end - onset); () (the line sum) for another road,
    a drawn seed or waviness (many roads), or a table over roads.TABLE_BYTES."""
    seed, wav = "disturbance.road.seed", "disturbance.road.waviness"
    if static.road != "iso8608" or seed in drawn or wav in drawn:
        return ()
    keys = np.unique(np.asarray(value(seed), float)).size * np.unique(np.asarray(value(wav), float)).size
    onset = min(float(np.min(np.asarray(value("disturbance.road.onset"), float))), 0.0)
    x_max = float(np.max(np.asarray(value("disturbance.road.speed"), float))) * (static.t_end - onset)
    return roads.table_shape(keys, x_max)


def finalize_static(static: P.Static, p: P.Params) -> P.Static:
    P.check_static(static)
    return resolve_auto(static, lambda path: P.get_path(p, path))


def configure(static: P.Static, overrides: dict | None = None, dtype: str = "float64"):
    """The user's choices (`static`) and dotted-path overrides (derived axes allowed) -> (static with
    its automatic settings decided, batch Params, n), with every check made. The one way in for
    simulate, ilc.learn, linear.analyse, spectral.analyse and tuning."""
    P.check_static(static)
    p, n = batch_params(P.resolve_derived(dict(overrides or {})), dtype=dtype)
    P.check_params(p, static)
    return resolve_auto(static, lambda path: P.get_path(p, path)), p, n


def batch_params(overrides: dict | None = None, base: P.Params | None = None, dtype="float64"):
    """Params whose leaves are all arrays of one batch shape (n,), from dotted-path overrides."""
    p = P.with_overrides(base or P.Params(), overrides or {})
    values = {path: np.asarray(P.get_path(p, path), dtype=dtype).reshape(-1) for path in P.PATHS}
    n = max(v.size for v in values.values())
    for path, v in values.items():
        if v.size not in (1, n):
            raise ValueError(f"parameter {path!r} has {v.size} values; every batched parameter needs 1 or {n}")
        p = P.set_path(p, path, np.broadcast_to(v, (n,)).copy())
    return p, n


class Result(NamedTuple):
    metrics: pd.DataFrame  # one row per scenario
    t: np.ndarray | None  # trajectory times, s
    traj: dict | None  # name -> (n, n_t) array, names as model.OBS
    params: P.Params  # the batch that was run


def simulate(
    controller: str = "afc",
    *,
    loop: str = "filtered",
    mass: str = "ilc",
    road: str = "bump_hole",
    t_end: float = 20.0,
    overrides: dict | None = None,
    trajectory_dt: float | None = None,
    dt_save: float = 1e-3,
    dtype: str = "float64",
    max_steps: int = 0,
    ride: bool | None = None,
    road_lines: int = P.Static.road_lines,
    outer: str = "pd",
    **kw,
) -> Result:
    """Simulate one scenario or a batch.

    overrides: {'vehicle.payload': [0, 100, 200], 'gains.kp': 0.5, ...}; any
        parameter path (see afcjax.physics.params.PATHS). Arrays of length n make a
        batch of n; scalars broadcast. Keyword arguments with '__' for '.'
        (vehicle__payload=100) are accepted too.
    trajectory_dt: keep z_s, z_u, z_r, e, accel, F_a, M^ ... every this many seconds
        (a multiple of dt_save), or None for metrics only.
    ride: compute the ride metrics (Wk states, windowed quadratures); None: on the iso8608 road.
    road_lines: iso8608 sinusoids per octave band (8 bands).
    outer: under controller 'afc', the outer law its estimate is added to: pd, pid or lqi.
    """
    overrides = dict(overrides or {})
    overrides.update({k.replace("__", "."): v for k, v in kw.items()})
    stride = 0 if trajectory_dt is None else int(round(trajectory_dt / dt_save))
    if trajectory_dt is not None and (stride < 1 or abs(stride * dt_save - trajectory_dt) > 1e-9):
        raise ValueError(f"trajectory_dt must be a positive multiple of dt_save={dt_save}; got {trajectory_dt}")
    static = P.Static(controller, loop, mass, road, float(t_end), float(dt_save), stride, max_steps=max_steps,
                      dtype=dtype, ride=ride, road_lines=int(road_lines), outer=outer)
    if mass == "ilc-trial":
        raise ValueError("mass 'ilc-trial' repeats the run over trials: use afcjax.ilc.learn(...) or "
                         "python -m afcjax.ilc FILE (docs/MODEL.md 8.6)")
    static, p, _ = configure(static, overrides, dtype)
    out = compiled(static)(p)
    return Result(to_frame(out, static), *_trajectory(out, static), p)


def to_frame(out: BatchOut, static: P.Static) -> pd.DataFrame:
    df = pd.DataFrame({k: np.asarray(v) for k, v in out.metrics.items()})
    df.insert(0, "controller", static.controller)
    df["status"] = metrics.status_names(out.status)
    df["steps"] = np.asarray(out.steps)
    df["rejected"] = np.asarray(out.rejected)
    df["rhs_evals"] = np.asarray(out.n_rhs)
    return df


def _trajectory(out: BatchOut, static: P.Static):
    if out.traj is None:
        return None, None
    tr = np.asarray(out.traj)
    t = np.arange(tr.shape[1]) * static.dt_save * static.save_stride
    return t, {name: tr[..., i] for i, name in enumerate(model.OBS)}
