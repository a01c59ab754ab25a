"""Stationary covariances of stable linear systems, in plain jnp (docs/MODEL.md 9.1-9.2).

`solve(A, Q)` is the X of A X + X A^T + Q = 0 for a Hurwitz A, batched over leading axes, by the
matrix sign function (Roberts' iteration with determinant scaling): each step is one inverse
(lqi.solve_small), so there is no LAPACK custom call and the solve runs in sharded sweeps. It is
differentiable by implicit differentiation: a tangent of X is one more Lyapunov solve with the
same A (jax.custom_jvp), which JAX also transposes for reverse mode.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from ..physics.lqi import solve_small

STEPS = 24  # sign iteration: every loop measured reaches its fixed point (bit for bit) within 12 steps


def _t(m):
    return jnp.swapaxes(m, -1, -2)


def _sign_solve(A, Q):
    """(X, err): err = |A_inf + I| / sqrt(n), small only if A is Hurwitz (then X is the solution)."""
    n = A.shape[-1]
    eye = jnp.broadcast_to(jnp.eye(n, dtype=A.dtype), A.shape)

    def step(_, c):
        Z, Y = c
        inv, det = solve_small(Z, eye)
        s = jnp.abs(det) ** (-1.0 / n)  # determinant scaling: |det(s Z)| = 1
        s = jnp.where(jnp.isfinite(s) & (s > 0), s, 1.0)[..., None, None]
        return 0.5 * (s * Z + inv / s), 0.5 * (s * Y + inv @ Y @ _t(inv) / s)

    Z, Y = jax.lax.fori_loop(0, STEPS, step, (A, Q))
    X = 0.25 * (Y + _t(Y))  # Y -> 2 X
    err = jnp.linalg.norm(Z + eye, axis=(-2, -1)) / jnp.sqrt(1.0 * n)
    return X, err


@jax.custom_jvp
def solve_checked(A, Q):
    """(X, err): X with A X + X A^T + Q = 0, and the sign iteration's |A_inf + I| / sqrt(n), small
    (below ~1e-8) only if A is Hurwitz; otherwise X is meaningless."""
    return _sign_solve(A, Q)


@solve_checked.defjvp
def _jvp(primals, tangents):
    # A dX + dX A^T + (dA X + X dA^T + dQ) = 0: one more solve, linear in the tangents, so JAX
    # also transposes it for reverse mode (the loop's Z iterates are primal residuals)
    A, Q = primals
    dA, dQ = tangents
    X, err = solve_checked(A, Q)
    return (X, err), (_sign_solve(A, dA @ X + X @ _t(dA) + dQ)[0], jnp.zeros_like(err))


def solve(A, Q):
    """X with A X + X A^T + Q = 0 (A Hurwitz: see solve_checked)."""
    return solve_checked(A, Q)[0]

