"""LQI gain from the continuous algebraic Riccati equation, in JAX (docs/MODEL.md section 8.4).

x = (zs - r, zs', zu, zu', int e dt) on the nominal passive plant (ms0, no payload); u = -K x is
the actuator force. The solve is batched over lanes and differentiable in the weights
(forward and reverse mode), so `afcjax.tune` can tune q1..q5: the matrix sign function of the
Hamiltonian gives a stabilising first solution, and Newton-Kleinman steps (one Lyapunov solve
each) polish it to the accuracy of scipy.linalg.solve_continuous_are. All linear algebra is
plain jnp (solve_small): no LAPACK call, so it runs on any device and in sharded sweeps.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

N = 5  # states of the augmented plant
SIGN_STEPS = 30  # scaled Newton steps for sign(H); quadratic once near, 10-15 reach 1e-12 here
KLEINMAN_STEPS = 3


def plant(v):
    """(A (..., 5, 5), B (..., 5, 1)) of the nominal plant for Vehicle v (leaves scalar or (lanes,))."""
    ms, mu, ks, c, kt = (jnp.asarray(x, jnp.float64) for x in (v.ms0, v.mu, v.ks, v.c, v.kt))
    shape = jnp.broadcast_shapes(*(jnp.shape(x) for x in (ms, mu, ks, c, kt)))
    z, one = jnp.zeros(shape), jnp.ones(shape)
    ms, mu, ks, c, kt = (jnp.broadcast_to(x, shape) for x in (ms, mu, ks, c, kt))
    rows = [
        [z, one, z, z, z],
        [-ks / ms, -c / ms, ks / ms, c / ms, z],
        [z, z, z, one, z],
        [ks / mu, c / mu, -(ks + kt) / mu, -c / mu, z],
        [-one, z, z, z, z],  # d/dt int e = r - zs = -x1
    ]
    A = jnp.stack([jnp.stack(r, -1) for r in rows], -2)
    B = jnp.stack([z, 1 / ms, z, -1 / mu, z], -1)[..., None]
    return A, B


def _t(m):
    return jnp.swapaxes(m, -1, -2)


def solve_small(M, rhs):
    """(X, det M) with M X = rhs, by Gauss-Jordan with partial pivoting unrolled over the n columns.

    Pure jnp on (..., n, n) and (..., n, m): no LAPACK custom call. XLA CPU runs each device's
    LAPACK calls on a shared pool, and two devices calling it at once (a sharded sweep) deadlocked."""
    n = M.shape[-1]
    A = jnp.concatenate([M, rhs], -1)
    det = jnp.ones(M.shape[:-2], M.dtype)
    rows = jnp.arange(n)
    for k in range(n):
        p = jnp.argmax(jnp.where(rows >= k, jnp.abs(A[..., :, k]), -1.0), -1)  # pivot row, at or below k
        row_p = jnp.take_along_axis(A, p[..., None, None], axis=-2)[..., 0, :]
        row_k = A[..., k, :]
        A = A + (rows == p[..., None])[..., None] * (row_k - row_p)[..., None, :]  # row p <- row k
        pivot = row_p[..., k]
        det = det * jnp.where(p == k, 1.0, -1.0) * pivot
        row = row_p / pivot[..., None]
        A = A - A[..., :, k:k + 1] * row[..., None, :]
        A = A.at[..., k, :].set(row)
    return A[..., n:], det


def _lyapunov(F, W):
    """X with F^T X + X F + W = 0, by the Kronecker form (n^2 unknowns: 25 here)."""
    n = F.shape[-1]
    eye = jnp.eye(n)
    Ft = _t(F)
    # (F^T X + X F)_ij = sum_k Ft_ik X_kj + sum_l X_il F_lj = sum_kl [Ft_ik d_jl + d_ik F_lj] X_kl
    L = jnp.einsum("...ik,jl->...ijkl", Ft, eye) + jnp.einsum("ik,...lj->...ijkl", eye, F)
    shape = L.shape[:-4]
    x = solve_small(L.reshape(shape + (n * n, n * n)), -W.reshape(shape + (n * n, 1)))[0]
    X = x.reshape(shape + (n, n))
    return 0.5 * (X + _t(X))


def care(A, B, Q, R, lyapunov=_lyapunov):
    """(X, sign error): the stabilising solution X of A^T X + X A - X B R^-1 B^T X + Q = 0, batched
    over leading axes, and |sign(H)^2 - I| (small where the solve is valid). R: (...,), one input.
    lyapunov(F, W): the X of F^T X + X F + W = 0 for the Newton-Kleinman steps (Kronecker form by
    default; afcjax.analysis.lyapunov's sign iteration for larger n). Any n; LQI's is 5."""
    N = A.shape[-1]
    G = B @ _t(B) / R[..., None, None]
    H = jnp.concatenate([jnp.concatenate([A, -G], -1), jnp.concatenate([-Q, -_t(A)], -1)], -2)

    eye2 = jnp.broadcast_to(jnp.eye(2 * N), H.shape)

    def newton(_, Z):  # determinant-scaled Newton iteration for sign(H)
        inv, det = solve_small(Z, eye2)
        c = jnp.abs(det) ** (-1.0 / (2 * N))
        return 0.5 * (c[..., None, None] * Z + inv / c[..., None, None])

    Z = jax.lax.fori_loop(0, SIGN_STEPS, newton, H)  # a loop, not unrolled: compiles in ~1 s
    eye = jnp.eye(N)
    W11, W12, W21, W22 = Z[..., :N, :N], Z[..., :N, N:], Z[..., N:, :N], Z[..., N:, N:]
    M = jnp.concatenate([W12, W22 + eye], -2)  # M X = -[W11 + I; W21], least squares
    rhs = -jnp.concatenate([W11 + eye, W21], -2)
    X = solve_small(_t(M) @ M, _t(M) @ rhs)[0]
    X = 0.5 * (X + _t(X))
    for _ in range(KLEINMAN_STEPS):
        K = _t(B) @ X / R[..., None, None]
        X = lyapunov(A - B @ K, Q + _t(K) @ K * R[..., None, None])
    # sign(H)^2 = I only if H has no imaginary-axis eigenvalues: then X is the stabilising solution.
    sign_err = jnp.linalg.norm(Z @ Z - eye2, axis=(-2, -1)) / jnp.sqrt(2.0 * N)
    return X, sign_err


def residual(A, B, Q, R, X):
    """Relative CARE residual, per lane."""
    G = B @ _t(B) / R[..., None, None]
    res = _t(A) @ X + X @ A - X @ G @ X + Q
    scale = jnp.linalg.norm(_t(A) @ X, axis=(-2, -1)) + jnp.linalg.norm(Q, axis=(-2, -1))
    return jnp.linalg.norm(res, axis=(-2, -1)) / scale


def weights(g):
    """(Q (..., 5, 5), R (...,)) from Gains g."""
    q = jnp.stack(jnp.broadcast_arrays(*(jnp.asarray(x, jnp.float64) for x in (g.q1, g.q2, g.q3, g.q4, g.q5))), -1)
    return q[..., :, None] * jnp.eye(N), jnp.asarray(g.ru, jnp.float64) * jnp.ones(q.shape[:-1])


def gain(p, dtype=jnp.float64):
    """(K: tuple of 5 per-lane arrays, ok: per-lane bool) for Params p. Solved in float64 whatever
    the run's dtype (K spans 1e-1..1e6); a lane whose solve failed gets K = 0 and ok = False."""
    A, B = plant(p.vehicle)
    Q, R = weights(p.gains)
    shape = jnp.broadcast_shapes(A.shape[:-2], Q.shape[:-2])
    A, B = jnp.broadcast_to(A, shape + A.shape[-2:]), jnp.broadcast_to(B, shape + B.shape[-2:])
    X, sign_err = care(A, B, Q, R)
    K = (_t(B) @ X)[..., 0, :] / R[..., None]
    ok = jnp.all(jnp.isfinite(K), -1) & (residual(A, B, Q, R, X) < 1e-6) & (sign_err < 1e-6)
    K = jnp.where(ok[..., None], K, 0.0)
    return tuple(K[..., i].astype(dtype) for i in range(N)), ok
