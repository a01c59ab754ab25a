"""afcjax's own Dormand-Prince 5(4) integrator, for one lane; vmap it for a batch.

Generic: it knows a vector field, a state, parameters, per-lane breakpoints and
an optional periodic update map. Under vmap the while loop runs until the
slowest lane is done, so every lane carries its own `done` flag and finished
lanes are frozen with `where`.

Differentiation: forward mode goes through the loop. Step sizes are wrapped in
`stop_gradient`, so tangents are those of the discretised solution on the steps
taken (not of the step choice).
"""
from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

OK, MAX_STEPS, DIVERGED = 0, 1, 2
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
P = np.array([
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
    points_per_step: int  # static bound on grid points inside one step


class Solution(NamedTuple):
    y: jax.Array  # final state
    t: jax.Array  # time reached
    obs_max: jax.Array  # running max of observe() over the grid
    obs_min: jax.Array  # running min of observe() over the grid
    traj: jax.Array | None  # (n // stride + 1, n_obs) or None
    status: jax.Array  # OK, MAX_STEPS or DIVERGED
    n_accepted: jax.Array
    n_rejected: jax.Array
    n_rhs: jax.Array


def rk_step(f, t, y, f0, h, args, t_left=jnp.inf):
    """One Dormand-Prince step: 5th-order solution, error estimate, stages.

    Stage times are clipped to t_left, the last float before a breakpoint the step
    lands on, so that the step sees the left limit of a jump in f, never its right side.
    """
    ks = [f0]
    for i in range(1, 6):
        dy = sum(a * k for a, k in zip(A[i], ks))
        ks.append(f(jnp.minimum(t + C[i] * h, t_left), y + h * dy, args))
    y5 = y + h * sum(b * k for b, k in zip(B[:6], ks))
    ks.append(f(jnp.minimum(t + h, t_left), y5, args))
    err = h * sum(e * k for e, k in zip(E, ks) if e != 0)
    return y5, err, jnp.stack(ks)


def dense(y0, h, ks, theta):
    """Quartic interpolant y(t0 + theta h) from the step's stages."""
    powers = jnp.stack([theta, theta**2, theta**3, theta**4])
    return y0 + h * (jnp.asarray(P, ks.dtype) @ powers) @ ks


def error_norm(err, y0, y1, rtol, atol, mask):
    scale = atol + rtol * jnp.maximum(jnp.abs(y0), jnp.abs(y1))
    r = jnp.where(mask, (err / scale) ** 2, 0.0)
    return jnp.sqrt(jnp.sum(r) / jnp.sum(mask))


def initial_step(f, t0, y0, f0, args, rtol, atol, mask):
    """Hairer's starting step (as scipy's select_initial_step), order 5."""
    scale = atol + jnp.abs(y0) * rtol
    norm = lambda v: jnp.sqrt(jnp.sum(jnp.where(mask, (v / scale) ** 2, 0.0)) / jnp.sum(mask))
    d0, d1 = norm(y0), norm(f0)
    h0 = jnp.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / jnp.maximum(d1, 1e-300))
    f1 = f(t0 + h0, y0 + h0 * f0, args)
    d2 = norm(f1 - f0) / h0
    big = jnp.maximum(d1, d2)
    h1 = jnp.where(big <= 1e-15, jnp.maximum(1e-6, h0 * 1e-3), (0.01 / jnp.maximum(big, 1e-300)) ** 0.2)
    return jnp.minimum(100 * h0, h1)


def _next_stop(t, breakpoints, k_sample, period, t_end):
    later = jnp.where(breakpoints > t, breakpoints, jnp.inf)
    t_bp = jnp.min(later, initial=jnp.inf)
    t_sp = jnp.where(jnp.isfinite(period), k_sample * period, jnp.inf)  # 0 * inf would be NaN
    return jnp.minimum(jnp.minimum(t_bp, t_sp), t_end), t_sp


def solve(
    f: Callable,
    y0: jax.Array,
    args,
    *,
    grid: Grid,
    observe: Callable,
    breakpoints: jax.Array,
    rtol,
    atol,
    h_min=0.0,
    h_max=jnp.inf,
    period=jnp.inf,
    update: Callable | None = None,
    diverged: Callable | None = None,
    error_mask: tuple | None = None,
    max_steps: int = 100_000,
    h0=None,
) -> Solution:
    """Integrate y' = f(t, y, args) on [0, grid.t_end] for one lane.

    breakpoints: times no step may cross (pad with inf). After landing on one the
        derivative is evaluated afresh (no FSAL across a jump in f).
    period: sample period; at t = k*period (k = 0, 1, ...) `update(t, y, args)`
        replaces the state, e.g. a zero-order-hold controller. inf: none.
    observe(t, y, args): vector recorded on the save grid (max, min, trajectory).
        At a sample instant it sees the state after the update.
    diverged(y): True stops the lane with status DIVERGED (non-finite always does).
    error_mask: which components enter the error norm (quadrature states may be left out).
    h0: first step; None picks it (Hairer). Fixed-step mode: h0 = h_max = h with huge tolerances.
    """
    dtype = y0.dtype
    n_state = y0.shape[0]
    mask = jnp.ones(n_state, bool) if error_mask is None else jnp.asarray(error_mask, bool)
    dt = grid.t_end / grid.n
    h_cap = jnp.minimum(h_max, (grid.points_per_step - 1) * dt)
    t0 = jnp.zeros((), dtype)
    sampled = update is not None
    if sampled:
        y0 = update(t0, y0, args)
    f0 = f(t0, y0, args)
    if h0 is None:
        h0 = initial_step(f, t0, y0, f0, args, rtol, atol, mask)
    h = jax.lax.stop_gradient(jnp.minimum(h0, h_cap))

    obs0 = observe(t0, y0, args)
    n_obs = obs0.shape[0]
    n_traj = grid.n // grid.stride + 1 if grid.stride else 0
    traj = jnp.zeros((n_traj, n_obs), dtype).at[0].set(obs0) if grid.stride else None
    carry = dict(
        t=t0, y=y0, f=f0, h=h, k=jnp.asarray(1.0 if sampled else 0.0, dtype), j=jnp.asarray(1),
        omax=obs0, omin=obs0, traj=traj, status=jnp.asarray(OK), done=jnp.asarray(False),
        n_acc=jnp.asarray(0), n_rej=jnp.asarray(0), n_rhs=jnp.asarray(2),
    )
    period = jnp.asarray(period, dtype)

    def record(c, t, t_new, y, h, ks, finishing):
        omax, omin, traj, j = c["omax"], c["omin"], c["traj"], c["j"]
        for _ in range(grid.points_per_step):
            tj = jnp.where(j == grid.n, grid.t_end, j * dt)
            take = (j <= grid.n) & ((tj < t_new) | (finishing & (tj <= t_new)))
            yj = dense(y, h, ks, (tj - t) / h)
            oj = observe(tj, yj, args)
            omax = jnp.where(take, jnp.maximum(omax, oj), omax)
            omin = jnp.where(take, jnp.minimum(omin, oj), omin)
            if grid.stride:
                keep = take & (j % grid.stride == 0)
                row = jnp.where(keep, oj, traj[j // grid.stride])
                traj = jax.lax.dynamic_update_index_in_dim(traj, row, jnp.minimum(j // grid.stride, n_traj - 1), 0)
            j = j + take
        return omax, omin, traj, j

    def body(c):
        t, y, h_prop = c["t"], c["y"], c["h"]
        t_stop, t_sp = _next_stop(t, breakpoints, c["k"], period, grid.t_end)
        land = t + 1.01 * h_prop >= t_stop
        h = jax.lax.stop_gradient(jnp.where(land, t_stop - t, h_prop))
        t_left = jnp.where(land, jnp.nextafter(t_stop, -jnp.inf), jnp.inf)
        y5, err, ks = rk_step(f, t, y, c["f"], h, args, t_left)
        en = error_norm(err, y, y5, rtol, atol, mask)
        en = jnp.where(jnp.isfinite(en), en, jnp.inf)
        accept = (en <= 1.0) | (h <= h_min)
        t_new = jnp.where(land, t_stop, t + h)
        finishing = t_new >= grid.t_end

        omax, omin, traj, j = record(c, t, t_new, y, h, ks, finishing)

        at_sample = land & (t_stop == t_sp)
        y_up = update(t_new, y5, args) if sampled else y5
        y_new = jnp.where(at_sample, y_up, y5)
        f_fresh = f(t_new, y_new, args)
        f_new = jnp.where(land, f_fresh, ks[6])

        factor = jnp.clip(0.9 * jnp.where(en > 0, en, 1e-10) ** -0.2, 0.2, 10.0)
        factor = jnp.where(accept, factor, jnp.minimum(factor, 0.9))
        h_next = h * factor
        h_next = jnp.where(accept & land, jnp.maximum(h_next, h_prop), h_next)
        h_next = jax.lax.stop_gradient(jnp.minimum(h_next, h_cap))

        bad = ~jnp.all(jnp.isfinite(y_new)) | (diverged(y_new) if diverged else False)
        n_acc = c["n_acc"] + accept
        n_rej = c["n_rej"] + ~accept
        status = jnp.where(accept & bad, DIVERGED, OK)
        status = jnp.where((status == OK) & (n_acc + n_rej >= max_steps) & ~(accept & finishing), MAX_STEPS, status)
        new = dict(
            t=t_new, y=y_new, f=f_new, h=h_next, k=c["k"] + at_sample, j=j,
            omax=omax, omin=omin, traj=traj, status=status,
            done=(accept & finishing) | (status != OK),
            n_acc=n_acc, n_rej=n_rej, n_rhs=c["n_rhs"] + 7,
        )
        keep = dict(c, h=h_next, n_rej=n_rej, n_rhs=new["n_rhs"], status=status, done=new["done"])
        return jax.tree_util.tree_map(lambda a, b: jnp.where(accept & ~bad, a, b), new, keep) | dict(
            status=status, done=new["done"], n_acc=n_acc, n_rej=n_rej, n_rhs=new["n_rhs"])

    c = jax.lax.while_loop(lambda c: ~c["done"], body, carry)
    return Solution(
        y=c["y"], t=c["t"], obs_max=c["omax"], obs_min=c["omin"], traj=c["traj"], status=c["status"],
        n_accepted=c["n_acc"], n_rejected=c["n_rej"], n_rhs=c["n_rhs"],
    )
