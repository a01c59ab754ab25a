"""Projected L-BFGS on the unit box with one objective evaluation per loop iteration. Pure JAX.

Vmapped, a line search that is a loop inside each L-BFGS step (optax's zoom) runs every problem of
the batch until the slowest has found its step: a problem at its optimum runs it to its limit at
every step, and an L-BFGS step of a 16-problem block cost 35 evaluations (benchmarks/NOTES.md).
Here the step and its line search are one state machine, advanced by one evaluation per iteration
of a single while loop: each problem takes the evaluations it needs and stops where it is done
(a KKT point, its step budget, or the objective's noise floor), and the batch costs its slowest problem's evaluations, not the sum over steps of each step's
slowest. A problem's iterates do not depend on the others in its batch.

The direction is optax's L-BFGS (`scale_by_lbfgs`); components that would leave the box through a
bound the iterate sits on are dropped from it. The step satisfies the weak Wolfe conditions on the
projected path x(t) = clip(u + t d) (Armijo on the actual displacement; Lewis and Overton's bisection,
growing by the slope's secant), which keeps s.y > 0 off the bounds; a pair with s.y <= 0 (a bound cut the
step) restarts the memory instead of entering it.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import optax

C1, C2 = 1e-4, 0.9  # the weak Wolfe constants (sufficient decrease, curvature)
GROW = 100.0  # the largest growth of a trial step past one whose slope is still steep
MAX_TRIALS = 20  # evaluations in one line search; then its best Armijo point, or the problem stalls
# The spectral objectives are noisy at about 1e-10 relative (the Lyapunov solves), and there
# Armijo steps accept noise. A problem stops after FLAT_STEPS steps in a row that each lowered J by
# less than FTOL (scipy's L-BFGS-B default, factr 1e7 x machine epsilon) and were found only by
# shrinking the trial below T_NOISE. Small gains at full steps are kept: an ill-conditioned valley
# (a six-gain full-state law, tests/test_fullstate.py) descends by such steps for hundreds of them,
# and stopping on small gains alone left its points 1e-3 short of the envelope.
FTOL = 1e7 * 2.220446049250313e-16
FLAT_STEPS = 2
T_NOISE = 0.01


class Carry(NamedTuple):
    u: jax.Array  # the accepted iterate, in the box
    j: jax.Array  # J(u)
    g: jax.Array  # grad J(u), 0 where not finite
    d: jax.Array  # the search direction from u
    state: optax.ScaleByLBFGSState
    t: jax.Array  # the trial step
    lo: jax.Array  # the bracket: the largest step known to satisfy Armijo...
    hi: jax.Array  # ...and the smallest known to break it (inf: none yet)
    lo_point: tuple  # (x, j, g) at lo (x = u while lo = 0)
    trials: jax.Array
    k: jax.Array  # accepted steps
    evals: jax.Array
    done: jax.Array
    history: jax.Array  # J after each accepted step (index 0: the start)
    flat: jax.Array  # accepted steps in a row that gained less than FTOL
    g_finite: jax.Array  # every entry of grad J(u) was finite
    stalled: jax.Array  # stopped by a failed line search where the gradient is not finite


def projected(u, g):
    """The gradient less any component pushing out through a bound u sits on."""
    return jnp.where(((u <= 0) & (g > 0)) | ((u >= 1) & (g < 0)), 0.0, g)


def minimise(value_and_grad, u0, steps: int, grad_tol: float, max_evals: int):
    """Minimise J over the unit box from u0 (clipped into it): value_and_grad(u) -> (J, grad), u in
    the box. At most `steps` - 1 accepted steps (the history's length, the start included) and
    `max_evals` evaluations. A problem stops at a KKT point (projected gradient below grad_tol *
    max(1, |J|)), at the noise floor (FLAT_STEPS), at the step budget, or where a line search fails
    from L-BFGS's direction and again from steepest descent (it stalls). Returns (u, J, projected
    gradient norm, history (steps,): J at the start and after each step, the last repeated once it
    stopped by one of these tests, NaN after max_evals cut it off or after a stall where the
    gradient is not finite, so that a flat tail never stands for convergence there; evaluations).
    A stall elsewhere holds its J: at the spectral objectives' noise floor it is how a problem at
    its optimum ends (scipy's L-BFGS-B stops there too, "abnormal termination in line search")."""
    lbfgs = optax.scale_by_lbfgs()

    def evaluate(u):
        """(J, grad with non-finite entries 0, whether all were finite): a point whose gradient is
        not finite is never accepted, nor taken for a KKT point."""
        j, g = value_and_grad(u)
        finite = jnp.all(jnp.isfinite(g))
        return j, jnp.where(jnp.isfinite(g), g, 0.0), finite

    def kkt(u, j, g):
        return jnp.linalg.norm(projected(u, g)) <= grad_tol * jnp.maximum(1.0, jnp.abs(j))

    def direction(u, g, state):
        """A descent direction that keeps to the box, and the state after it; steepest descent
        (optax's first step, scaled to at most unit length) where L-BFGS's is not one."""
        # the memory sees the projected gradient: a bound's component, which cannot move, would
        # otherwise enter y and shrink the curvature scale (tiny steps along the free ones)
        p, new = lbfgs.update(projected(u, g), state, u)
        d = -p
        d = jnp.where(((u <= 0) & (d < 0)) | ((u >= 1) & (d > 0)), 0.0, d)
        restart = ~(g @ d < 0) | ~jnp.all(jnp.isfinite(d))
        p0, fresh = lbfgs.update(projected(u, g), lbfgs.init(u), u)
        d0 = -projected(u, p0)
        return jnp.where(restart, d0, d), jax.tree_util.tree_map(lambda a, b: jnp.where(restart, a, b), fresh, new)

    def body(c: Carry) -> Carry:
        x = jnp.clip(c.u + c.t * c.d, 0.0, 1.0)
        jt, gt, finite = evaluate(x)
        s = x - c.u
        slope0 = c.g @ s
        armijo = finite & jnp.isfinite(jt) & (jt <= c.j + C1 * slope0) & (slope0 < 0)
        curvature = gt @ s >= C2 * slope0
        stuck = jnp.all(x == c.lo_point[0]) & (c.lo > 0)  # doubling no longer moves: a bound holds it
        trials = c.trials + 1
        accept = armijo & (curvature | stuck)
        # the bracket (Lewis-Overton): shrink past a failed decrease, grow past a steep slope
        hi = jnp.where(armijo, c.hi, c.t)
        lo = jnp.where(armijo, c.t, c.lo)
        lo_point = jax.tree_util.tree_map(lambda a, b: jnp.where(armijo, a, b), (x, jt, gt), c.lo_point)
        give_up = ~accept & (trials >= MAX_TRIALS)
        take_lo = give_up & (lo > 0)  # the best Armijo point found, this trial's included
        # a failed search along L-BFGS's direction is tried once more from steepest descent (fresh
        # memory); the problem stalls where that fails too
        retry = give_up & ~take_lo & (c.state.count > 1)
        stall = give_up & ~take_lo & ~retry
        # past a steep slope, to the zero of the slope's secant, 2x to 100x further
        grow = jnp.clip(slope0 / jnp.minimum(slope0 - gt @ s, -1e-300), 2.0, GROW)
        t = jnp.where(jnp.isfinite(hi), 0.5 * (lo + hi), grow * c.t)
        # a step, accepted here or at lo
        xa, ja, ga = jax.tree_util.tree_map(lambda a, b: jnp.where(accept, a, b), (x, jt, gt), lo_point)
        moved = accept | take_lo
        sa, ya = xa - c.u, projected(xa, ga) - projected(c.u, c.g)
        fresh_pair = sa @ ya > 1e-10 * jnp.linalg.norm(sa) * jnp.linalg.norm(ya)  # else 1 / s.y overflows
        kept = jax.tree_util.tree_map(lambda a, b: jnp.where(fresh_pair, a, b), c.state, lbfgs.init(xa))
        d_new, state_new = direction(xa, ga, kept)
        k = c.k + moved
        history = jnp.where(moved, c.history.at[jnp.minimum(k, steps - 1)].set(ja), c.history)
        t_taken = jnp.where(accept, c.t, lo)
        gain_small = (c.j - ja <= FTOL * jnp.maximum(1.0, jnp.maximum(jnp.abs(c.j), jnp.abs(ja)))) & (t_taken < T_NOISE)
        flat = jnp.where(moved, jnp.where(gain_small, c.flat + 1, 0), c.flat)
        done = c.done | stall | (moved & ((k >= steps - 1) | (flat >= FLAT_STEPS) | kkt(xa, ja, ga)))
        stalled = c.stalled | (stall & ~c.done & ~c.g_finite)
        pick = lambda a, b: jax.tree_util.tree_map(lambda p, q: jnp.where(moved, p, q), a, b)
        u, j, g, d, state = pick((xa, ja, ga, d_new, state_new), (c.u, c.j, c.g, c.d, c.state))
        d_re, state_re = direction(c.u, c.g, lbfgs.init(c.u))
        d, state = jax.tree_util.tree_map(lambda a, b: jnp.where(retry, a, b), (d_re, state_re), (d, state))
        anew = moved | retry  # a new line search starts
        one = jnp.ones_like(c.t)
        return Carry(u, j, g, d, state, jnp.where(anew, one, t), jnp.where(anew, 0.0, lo),
                     jnp.where(anew, jnp.inf, hi), pick((xa, ja, ga), jax.tree_util.tree_map(
                         lambda a, b: jnp.where(retry, a, b), (c.u, c.j, c.g), lo_point)),
                     jnp.where(anew, 0, trials), k, c.evals + 1, done, history, flat, c.g_finite | moved, stalled)

    u0 = jnp.clip(u0, 0.0, 1.0)
    j0, g0, finite0 = evaluate(u0)
    d0, state0 = direction(u0, g0, lbfgs.init(u0))
    init = Carry(u0, j0, g0, d0, state0, jnp.asarray(1.0, u0.dtype), jnp.asarray(0.0, u0.dtype),
                 jnp.asarray(jnp.inf, u0.dtype), (u0, j0, g0), jnp.asarray(0), jnp.asarray(0), jnp.asarray(1),
                 (finite0 & kkt(u0, j0, g0)) | ~jnp.isfinite(j0), jnp.full(steps, j0), jnp.asarray(0),
                 finite0, jnp.asarray(False))
    c = jax.lax.while_loop(lambda c: ~c.done & (c.evals < max_evals), body, init)
    held = c.done & ~c.stalled
    history = jnp.where(jnp.arange(steps) > c.k, jnp.where(held, c.j, jnp.nan), c.history)
    return c.u, c.j, jnp.linalg.norm(projected(c.u, c.g)), history, c.evals
