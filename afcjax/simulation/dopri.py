"""afcjax's own Dormand-Prince 5(4) integrator, batched over lanes natively.

Generic: it knows a vector field, a state, parameters, per-lane breakpoints and
an optional periodic update map. Arrays are structure-of-arrays: a state is
(n_state, lanes) and every per-lane scalar is (lanes,), so each model line is one
contiguous vector op (measured ~2x faster on CPU than vmap over one-lane code; see
benchmarks/NOTES.md). The loop runs until the slowest lane is done; finished lanes
are frozen with `where`. A 1-D y0 is treated as one lane.

Differentiation: forward mode goes through the loop. Step sizes are wrapped in
`stop_gradient`, so tangents are those of the discretised solution on the steps
taken (not of the step choice).
"""
from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

OK, MAX_STEPS, DIVERGED = 0, 1, 2
LAND = 1.01  # a step within 1% of the next stop is stretched to land on it
STATUS_NAMES = ("ok", "max_steps", "diverged")

# Butcher tableau (Dormand & Prince 1980) and Shampine's dense output, as in scipy's RK45.
C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
]
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
DENSE = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


class Grid(NamedTuple):
    """Fixed save grid t_j = j * t_end / n, j = 0..n (static)."""

    t_end: float
    n: int
    stride: int  # keep observations every `stride` points as a trajectory; 0: none
    points_per_step: int  # K: grid points one step may cover (caps h just under K * dt)


class Solution(NamedTuple):
    y: jax.Array  # final state (n_state, lanes)
    t: jax.Array  # time reached (lanes,)
    obs_max: jax.Array  # running max of extremes() over the grid (n_ext, lanes)
    traj: jax.Array | None  # (lanes, n // stride + 1, n_obs) or None
    status: jax.Array  # OK, MAX_STEPS or DIVERGED (lanes,)
    n_accepted: jax.Array
    n_rejected: jax.Array
    n_rhs: jax.Array


# Python floats, not numpy scalars: they take the state's dtype, so float32 stays float32.
C, B, E, DENSE_LIST = C.tolist(), B.tolist(), E.tolist(), DENSE.tolist()


def rk_step(f, t, y, f0, h, args, t_left, f_rows=None, err_rows=None):
    """One Dormand-Prince step: 5th-order solution, error estimate (rows err_rows), the 7 stages.

    Stage times are clipped to t_left, the last float before a breakpoint the step
    lands on, so that the step sees the left limit of a jump in f, never its right side.
    The intermediate stage states are formed only for the first f_rows rows (f reads no
    others: quadratures), and the error only where the norm looks: XLA does not narrow a
    materialised array to the rows its consumers slice (+16% measured, benchmarks/NOTES.md).
    """
    rows = slice(f_rows)
    ks = [f0]
    for i in range(1, 6):
        dy = sum(a * k[rows] for a, k in zip(A[i], ks))
        ks.append(f(jnp.minimum(t + C[i] * h, t_left), y[rows] + h * dy, args))
    y5 = y + h * sum(b * k for b, k in zip(B[:6], ks))
    ks.append(f(jnp.minimum(t + h, t_left), y5[rows], args))
    err = h * sum(e * k[err_rows] for e, k in zip(E, ks) if e != 0)
    return y5, err, ks  # a list: stacking would materialise a (7, n, lanes) copy


def dense_coeffs(ks, rows=None):
    """Per-step coefficients Q_j = sum_s DENSE[s, j] k_s (j = 0..3) of the quartic interpolant.

    Computed once per step, so each grid point costs a Horner evaluation, not a sum over
    the 7 stages (written elementwise: an einsum lowered to one tiny matmul per lane).
    """
    rows = slice(rows)
    return [sum(DENSE_LIST[s][j] * ks[s][rows] for s in range(7) if DENSE_LIST[s][j] != 0) for j in range(4)]


def materialise(arrays):
    """The arrays (one shape, lanes last), computed once into one buffer and read back from it.

    XLA CPU fuses a cheap producer into each consumer and recomputes it there for every element
    the consumer reads: the dense-output coefficients were recomputed for each of the K grid
    points and each recorded channel, ~60% of the recording kernel. XLA CPU never fuses a
    concatenate along the minor (lanes) axis (cpu_instruction_fusion.cc), so that concatenate
    is a real buffer; reading it through a reshape, not slices, keeps the algebraic simplifier
    from forwarding the slices to the operands (+8%, benchmarks/NOTES.md).
    """
    lanes = arrays[0].shape[-1]
    buf = jnp.concatenate(arrays, axis=-1).reshape(arrays[0].shape[:-1] + (len(arrays), lanes))
    return [buf[..., i, :] for i in range(len(arrays))]


def dense(y0, h, Q, theta, rows=None):
    """y(t0 + theta h) and its time derivative from the step's coefficients Q."""
    y = y0[slice(rows)] + (h * theta) * (Q[0] + theta * (Q[1] + theta * (Q[2] + theta * Q[3])))
    dy = Q[0] + theta * (2 * Q[1] + theta * (3 * Q[2] + theta * (4 * Q[3])))
    return y, dy


def error_norm(err, y0, y1, rtol, atol):
    """RMS over the rows of err (the caller selects the rows the norm covers)."""
    scale = atol + rtol * jnp.maximum(jnp.abs(y0), jnp.abs(y1))
    r = (err / scale) ** 2
    # A sum over rows written as adds: XLA CPU hands a reduce fused with the error arithmetic
    # to its YNN library, which ran it ~4x slower than a loop fusion (+17%, NOTES.md).
    return jnp.sqrt(functools.reduce(jnp.add, list(r)) / r.shape[0])


def _rows(mask):
    """Static row selector for a boolean mask: a slice when the rows are contiguous."""
    idx = np.flatnonzero(mask)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[-1] + 1)):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def initial_step(f, t0, y0, f0, args, rtol, atol, err_rows, rows):
    """Hairer's starting step (as scipy's select_initial_step), order 5, norm over err_rows."""
    scale = atol + jnp.abs(y0[err_rows]) * rtol
    norm = lambda v: jnp.sqrt(jnp.mean((v[err_rows] / scale) ** 2, axis=0))
    d0, d1 = norm(y0), norm(f0)
    h0 = jnp.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / jnp.maximum(d1, 1e-300))
    f1 = f(t0 + h0, (y0 + h0 * f0)[rows], args)
    d2 = norm(f1 - f0) / h0
    big = jnp.maximum(d1, d2)
    h1 = jnp.where(big <= 1e-15, jnp.maximum(1e-6, h0 * 1e-3), (0.01 / jnp.maximum(big, 1e-300)) ** 0.2)
    return jnp.minimum(100 * h0, h1)


def _next_stop(t, breakpoints, k_sample, period, t_end):
    later = jnp.where(breakpoints > t, breakpoints, jnp.inf)
    t_bp = jnp.min(later, axis=0, initial=jnp.inf)
    t_sp = jnp.where(jnp.isfinite(period), k_sample * period, jnp.inf)  # 0 * inf would be NaN
    return jnp.minimum(jnp.minimum(t_bp, t_sp), t_end), t_sp


def _freeze(mask, new, old):
    """Per-lane select over a carry whose leaves all have lanes on their last axis."""
    return jax.tree_util.tree_map(lambda a, b: jnp.where(mask, a, b), new, old)


def solve(f: Callable, y0: jax.Array, args, **kw) -> Solution:
    """Integrate y' = f(t, y, args) on [0, grid.t_end].

    y0: (n_state, lanes), or (n_state,) for one lane. f sees t (lanes,), y
    (n_state, lanes) and returns the same shape; args leaves are (lanes,) or scalars.

    Keywords:
    grid: a Grid (static). observe(t, y, dy, args): vector kept on the save grid as a
        trajectory (every grid.stride points); dy is the derivative of the dense
        interpolant (f itself at step ends), so observing a rate costs no extra
        evaluation of f. At a sample instant it sees the state after the update.
    extremes(t, y, dy, args): vector whose running max over every save-grid point is kept
        (obs_max); list -x for a minimum and |x| for a peak. Default: observe. Only what it
        lists is computed per grid point (observe too when a trajectory is kept): that is
        most of the recording cost, so list only what is needed.
    breakpoints: (n_bp, lanes) or (n_bp,) times no step may cross (pad with inf). After
        landing on one the derivative is evaluated afresh (no FSAL across a jump in f).
    rtol, atol, h_min, h_max: per lane or scalar. A step <= h_min is accepted whatever its error.
    period: sample period per lane; at t = k*period (k = 0, 1, ...) `update(t, y, args)`
        replaces the state, e.g. a zero-order-hold controller. inf: none.
    diverged(t, y, dy, args): True stops the lane with status DIVERGED (a non-finite state
        always does). Tested on the state each step starts from and on the final state, with
        dy = f there (the carried derivative), so f can report values it computes anyway.
    error_mask: static bools, which components enter the error norm (quadratures may be left out).
    max_steps: static bound on accepted + rejected steps per lane.
    h0: first step; None picks it (Hairer). Fixed-step mode: h0 = h_max = h with huge tolerances.
    dynamic_rows: f, observe() and extremes() see only the first this many state rows
        (None: all). The rest are quadratures (integrated, never read): stage states and
        the dense output skip them.
    """
    if y0.ndim == 1:  # one lane
        bp = jnp.asarray(kw.pop("breakpoints"))
        sol = _solve(f, y0[:, None], args, breakpoints=bp.reshape(bp.shape[0], -1), **kw)
        return jax.tree_util.tree_map(lambda x: x[0] if x.ndim == 3 else x[..., 0], sol)
    return _solve(f, y0, args, **kw)


def _solve(f, y0, args, **kw):
    begin, body, finish = _machine(f, args, y0.dtype, *y0.shape, **kw)
    return finish(jax.lax.while_loop(lambda c: jnp.any(~c["done"]), body, begin(y0)))


# The same solve in pieces, so that a caller can run it a segment at a time and see how far it is
# (a sweep's progress bar) without a host callback, which would keep the program out of JAX's
# persistent cache. start -> advance ... advance -> finish takes the same steps as solve; each
# piece takes solve's keywords, and the carry is a dict of lanes-last arrays.
def start(f, y0, args, **kw) -> dict:
    """The carry before the first step: y0 (n_state, lanes), the first step size, the first observation."""
    return _machine(f, args, y0.dtype, *y0.shape, **kw)[0](y0)


def advance(f, carry, args, iterations, **kw) -> dict:
    """At most `iterations` more loop iterations (steps tried per lane) from `carry`; a lane that is
    done stays as it is."""
    body = _machine(f, args, carry["y"].dtype, *carry["y"].shape, **kw)[1]
    return jax.lax.while_loop(lambda ic: (ic[0] < iterations) & jnp.any(~ic[1]["done"]),
                              lambda ic: (ic[0] + 1, body(ic[1])), (jnp.zeros((), jnp.int32), carry))[1]


def finish(f, carry, args, **kw) -> Solution:
    """The Solution of a carry whose lanes are all done (a lane that is not keeps status OK but never
    records t_end: check carry["done"] first)."""
    return _machine(f, args, carry["y"].dtype, *carry["y"].shape, **kw)[2](carry)


def _machine(f, args, dtype, n_state, lanes, *, grid: Grid, observe, breakpoints, rtol, atol, h_min=0.0,
             h_max=jnp.inf, period=jnp.inf, update=None, diverged=None, error_mask=None, max_steps=100_000,
             h0=None, dynamic_rows=None, extremes=None):
    """(begin(y0) -> carry, body(carry) -> carry, finish(carry) -> Solution) of one solve."""
    lane = lambda x: jnp.broadcast_to(jnp.asarray(x, dtype), (lanes,))
    rtol, atol, h_min, h_max, period = map(lane, (rtol, atol, h_min, h_max, period))
    breakpoints = jnp.broadcast_to(jnp.asarray(breakpoints, dtype), (breakpoints.shape[0], lanes))
    mask = np.ones(n_state, bool) if error_mask is None else np.asarray(error_mask, bool)
    rows, err_rows = slice(dynamic_rows), _rows(mask)
    dt = grid.t_end / grid.n
    # A step covers at most K grid points of [t, t + h): h < K dt even after a landing
    # stretches it by LAND; the margin absorbs rounding in j * dt. t_end is recorded after
    # the loop, so no step needs a (K+1)-th slot for it.
    h_cap = jnp.minimum(h_max, grid.points_per_step * dt / LAND * (1 - 1e-6))
    sampled = update is not None
    extremes = observe if extremes is None else extremes
    n_traj = grid.n // grid.stride + 1 if grid.stride else 0

    def begin(y0):
        t0 = jnp.zeros(lanes, dtype)
        if sampled:
            y0 = update(t0, y0, args)
        f0 = f(t0, y0[rows], args)
        h0_auto = h0 is None
        h_first = initial_step(f, t0, y0, f0, args, rtol, atol, err_rows, rows) if h0_auto else h0
        h = jax.lax.stop_gradient(jnp.minimum(lane(h_first), h_cap))
        at0 = (t0, y0[rows], f0[rows], args)
        obs0, ex0 = observe(*at0), extremes(*at0)
        # Points never reached (a lane that diverged or hit max_steps) stay NaN, never a silent 0.
        traj = jnp.full((n_traj, obs0.shape[0], lanes), jnp.nan, dtype).at[0].set(obs0) if grid.stride else None
        ilane = lambda v: jnp.full(lanes, v, jnp.int32)
        return dict(
            t=t0, y=y0, f=f0, h=h, k=lane(1.0 if sampled else 0.0), j=ilane(1),
            omax=ex0, traj=traj, status=ilane(OK), done=jnp.zeros(lanes, bool),
            n_acc=ilane(0), n_rej=ilane(0), n_rhs=ilane(2 if h0_auto else 1),
        )

    lane_ids = jnp.arange(lanes)

    offsets = jnp.arange(grid.points_per_step, dtype=jnp.int32)[:, None]  # (K, 1)

    def record(c, t, t_new, y, h, ks, active):
        """Observe every grid point in [t, t_new) in one vector op (t_end: after the loop).

        All K candidate points of every lane at once, as (K, lanes) arrays, masked by `take`.
        """
        j = c["j"][None] + offsets
        tj = j * dt
        take = active & (j < grid.n) & (tj < t_new)
        Q = dense_coeffs(ks, dynamic_rows)
        Q = [q[:, None] for q in Q[:1] + materialise(Q[1:])]  # Q[0] is k_0, already a buffer
        yj, dyj = dense(y[:, None], h, Q, (tj - t) / h, dynamic_rows)
        ex = extremes(tj, yj, dyj, args)  # (n_ext, K, lanes), one stacked array
        # Elementwise over the K points: XLA CPU runs a reduce over the middle axis as a
        # separate library call (~65 us a step at 1024 lanes); this fuses (+9%, NOTES.md).
        omax = c["omax"]
        for i in range(grid.points_per_step):
            omax = jnp.where(take[i], jnp.maximum(omax, ex[:, i]), omax)
        traj = c["traj"]
        if grid.stride:
            oj = observe(tj, yj, dyj, args)  # (n_obs, K, lanes)
            keep = take & (j % grid.stride == 0)
            row = jnp.where(keep, j // grid.stride, n_traj)  # n_traj: dropped
            traj = traj.at[row, :, jnp.broadcast_to(lane_ids, row.shape)].set(jnp.moveaxis(oj, 0, -1), mode="drop")
        return omax, traj, c["j"] + jnp.sum(take, axis=0, dtype=c["j"].dtype)

    def body(c):
        t, y, h_prop, active = c["t"], c["y"], c["h"], ~c["done"]
        runaway = diverged(t, y, c["f"], args) if diverged is not None else False
        t_stop, t_sp = _next_stop(t, breakpoints, c["k"], period, grid.t_end)
        land = t + LAND * h_prop >= t_stop
        h = jax.lax.stop_gradient(jnp.where(land, t_stop - t, h_prop))
        h = jnp.where(active, h, 1.0)  # finished lanes still compute; keep them finite
        t_left = jnp.where(land, jnp.nextafter(t_stop, -jnp.inf), jnp.inf)
        y5, err, ks = rk_step(f, t, y, c["f"], h, args, t_left, dynamic_rows, err_rows)
        en = error_norm(err, y[err_rows], y5[err_rows], rtol, atol)
        en = jnp.where(jnp.isfinite(en), en, jnp.inf)
        accept = (en <= 1.0) | (h <= h_min)
        t_new = jnp.where(land, t_stop, t + h)
        finishing = t_new >= grid.t_end

        omax, traj, j = record(c, t, t_new, y, h, ks, active & accept & ~runaway)

        at_sample = land & (t_stop == t_sp)
        y_new = jnp.where(at_sample, update(t_new, y5, args), y5) if sampled else y5
        fresh = lambda: jnp.where(land, f(t_new, y_new[rows], args), ks[6])
        if sampled:  # a sampled loop lands on every sample instant
            f_new = fresh()
        else:  # few steps land: skip the extra evaluation of f for the whole batch when none does
            f_new = jax.lax.cond(jnp.any(land & accept), fresh, lambda: ks[6])

        # en^-1/5 as exp(-log(en)/5): XLA CPU's f64 pow is scalar libm, 2x the cost (+3%, NOTES.md)
        factor = jnp.clip(0.9 * jnp.exp(-0.2 * jnp.log(jnp.where(en > 0, en, 1e-10))), 0.2, 10.0)
        factor = jnp.where(accept, factor, jnp.minimum(factor, 0.9))
        h_next = h * factor
        h_next = jnp.where(accept & land, jnp.maximum(h_next, h_prop), h_next)
        h_next = jax.lax.stop_gradient(jnp.minimum(h_next, h_cap))

        bad = ~jnp.all(jnp.isfinite(y_new), axis=0)
        if diverged is not None:  # the state this step starts from, with f there: both already in
            bad = bad | runaway    # the carry (testing the new state instead cost 5-13%, NOTES.md)
        n_acc = c["n_acc"] + (active & accept)
        n_rej = c["n_rej"] + (active & ~accept)
        status = jnp.where((accept & bad) | runaway, DIVERGED, OK)
        status = jnp.where((status == OK) & (n_acc + n_rej >= max_steps) & ~(accept & finishing), MAX_STEPS, status)
        step = accept & ~bad
        new = dict(
            t=jnp.where(step, t_new, t), y=jnp.where(step, y_new, y), f=jnp.where(step, f_new, c["f"]),
            h=h_next, k=jnp.where(step, c["k"] + at_sample, c["k"]), j=j, omax=omax, traj=traj,
            status=status, done=(accept & finishing) | (status != OK),
            n_acc=n_acc, n_rej=n_rej, n_rhs=c["n_rhs"] + 6 + (land & accept),  # FSAL: 6 new, +1 after a landing
        )
        # record() already masked traj/omax/j by lane; every other leaf is frozen once done.
        kept = {k: v for k, v in new.items() if k not in ("traj", "omax", "j")}
        out = _freeze(active, kept, {k: c[k] for k in kept})
        return dict(out, traj=traj, omax=omax, j=j)

    def finish(c):
        # The last grid point, t_end, from the final state and f there (a fresh evaluation: the
        # last step lands on t_end). Lanes that stopped early never reach it.
        status = c["status"]
        if diverged is not None:  # the end state, which no step started from
            status = jnp.where(c["done"] & (status == OK) & diverged(c["t"], c["y"], c["f"], args), DIVERGED, status)
        reached = c["done"] & (status == OK)
        at_end = (c["t"], c["y"][rows], c["f"][rows], args)
        omax = jnp.where(reached, jnp.maximum(c["omax"], extremes(*at_end)), c["omax"])
        traj = c["traj"]
        if grid.stride and grid.n % grid.stride == 0:
            traj = traj.at[-1].set(jnp.where(reached, observe(*at_end), traj[-1]))
        traj = None if traj is None else jnp.moveaxis(traj, 2, 0)
        return Solution(
            y=c["y"], t=c["t"], obs_max=omax, traj=traj, status=status,
            n_accepted=c["n_acc"], n_rejected=c["n_rej"], n_rhs=c["n_rhs"],
        )

    return begin, body, finish
