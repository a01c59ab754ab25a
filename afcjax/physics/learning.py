"""Iteration-domain learning (`mass: ilc-trial`, docs/MODEL.md 8.6), pure JAX.

Between trials j and j + 1, on the save grid of trial j:
    M^_{j+1}(t) = clamp((1 - gamma) Q[M^_j + A_T e_j + B_T e_j'](t) + gamma M^_0)   for t >= t_l,
    M^_{j+1}(t) = M^_j(t)                                                           before t_l,
with Q a zero-phase (forward-backward) second-order Butterworth low-pass whose combined response
is -3 dB at f_Q. During a trial M^_j(t) is a fixed function of time: a cubic Hermite (Catmull-Rom)
spline through knot values on a uniform grid of spacing h <= 1/(4 f_Q) (knot_stride), so the
integrator sees a C1 function and never a breakpoint per grid point. Catmull-Rom reproduces
constants exactly, which makes gamma = 1 repeat trial 0 to rounding. The update is applied to the
knot values: before t_l they are kept as they were, and the clamp is applied to them after Q and
again where the spline is evaluated (a cubic between clamped knots may overshoot).

Arrays are lanes-first here: knots (lanes, K), recorded signals (lanes, n + 1).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

PAD_S = 2.0  # s of odd reflection at each end before filtering (about 10 time constants of Q at 1 Hz)
SQRT2 = 2.0 ** 0.5
COMBINED = (SQRT2 - 1.0) ** 0.25  # |H|^2 of one pass is 2^-1/2 at f_Q: tan(pi f_Q dt) = 0.802 tan(pi f_c dt)


def butter2(f_q, dt):
    """(b, a) of one pass: second-order Butterworth, bilinear with prewarping (scipy.signal.butter),
    its cutoff set so that forward-backward filtering is -3 dB at f_q. Each coefficient (lanes,)."""
    k = jnp.tan(jnp.pi * f_q * dt) / COMBINED
    k2 = k * k
    d = 1.0 + SQRT2 * k + k2
    b0 = k2 / d
    return (b0, 2.0 * b0, b0), (2.0 * (k2 - 1.0) / d, (1.0 - SQRT2 * k + k2) / d)


def _lfilter(b, a, x, z):
    """Direct form II transposed along axis 0 of x (n, lanes); z: the initial state (2, lanes)."""
    (b0, b1, b2), (a1, a2) = b, a

    def step(z, xn):
        y = b0 * xn + z[0]
        return jnp.stack([b1 * xn - a1 * y + z[1], b2 * xn - a2 * y]), y

    return jax.lax.scan(step, z, x)[1]


def _zi(b, a):
    """scipy.signal.lfilter_zi for order 2: the state of a unit step's steady response."""
    (b0, b1, b2), (a1, a2) = b, a
    B0, B1 = b1 - a1 * b0, b2 - a2 * b0
    z0 = (B0 + B1) / (1.0 + a1 + a2)
    return jnp.stack([z0, B1 - a2 * z0])


def filtfilt(b, a, x, padlen):
    """Zero-phase filtering of x (n, lanes) along axis 0, as scipy.signal.filtfilt(b, a, x, axis=0,
    padtype='odd', padlen=padlen): odd reflection at both ends, steady-state initial conditions."""
    x = jnp.asarray(x)
    head = 2.0 * x[:1] - x[padlen:0:-1]
    tail = 2.0 * x[-1:] - x[-2:-padlen - 2:-1]
    ext = jnp.concatenate([head, x, tail])
    zi = _zi(b, a)
    y = _lfilter(b, a, ext, zi * ext[0])
    y = _lfilter(b, a, y[::-1], zi * y[-1])[::-1]
    return y[padlen:padlen + x.shape[0]]


def q_filter(x, f_q, dt):
    """Q of docs/MODEL.md 8.6 on x (lanes, n): per lane f_q, dt the grid spacing."""
    n = x.shape[-1]
    b, a = butter2(f_q, dt)
    return filtfilt(b, a, x.T, min(n - 1, int(round(PAD_S / dt)))).T


def knot_stride(n_intervals: int, dt: float, f_q_max: float) -> int:
    """Grid points per knot interval: the largest divisor of the grid's interval count whose
    spacing is <= 1 / (4 f_Q) for the largest f_Q of the batch."""
    limit = max(1, int(1.0 / (4.0 * f_q_max * dt) + 1e-9))
    return max(d for d in range(1, min(limit, n_intervals) + 1) if n_intervals % d == 0)


def coefficients(v):
    """Per-interval cubic coefficients (..., K - 1, 4) in u = (t - t_i)/h of the Catmull-Rom spline
    through knot values v (..., K): tangents (v_{i+1} - v_{i-1})/2, one-sided at the ends."""
    inner = 0.5 * (v[..., 2:] - v[..., :-2])
    m = jnp.concatenate([v[..., 1:2] - v[..., :1], inner, v[..., -1:] - v[..., -2:-1]], axis=-1)
    v0, v1, m0, m1 = v[..., :-1], v[..., 1:], m[..., :-1], m[..., 1:]
    dv = v1 - v0
    return jnp.stack([v0, m0, 3.0 * dv - 2.0 * m0 - m1, m0 + m1 - 2.0 * dv], axis=-1)


def _horner(c, u):
    return c[..., 0] + u * (c[..., 1] + u * (c[..., 2] + u * c[..., 3]))


def evaluate(c, t_end, t):
    """The spline with coefficients c (lanes, K - 1, 4), or (K - 1, 4) for one lane, at times t
    (..., lanes), e.g. several grid points of one step: one gather per call."""
    k = c.shape[-2]
    s = t * (k / t_end)
    i = jnp.clip(jnp.floor(s), 0, k - 1)
    ii = i.astype(jnp.int32)
    if c.ndim == 2:
        ci = c[ii]
    else:  # rows of the flattened table: a plain row gather
        ci = c.reshape(-1, 4)[jnp.arange(c.shape[0]) * k + ii]
    return _horner(ci, s - i)


def on_grid(c, stride):
    """The spline on the save grid (lanes, K - 1, 4) -> (lanes, (K - 1) stride + 1), knots every `stride` points."""
    u = jnp.arange(stride, dtype=c.dtype) / stride
    inner = _horner(c[..., None, :], u)  # (lanes, K - 1, stride)
    return jnp.concatenate([inner.reshape(c.shape[:-2] + (-1,)), _horner(c[..., -1, :], 1.0)[..., None]], axis=-1)


def update(v, e, de, p, dt, stride):
    """One learning step: knots v (lanes, K) of trial j and its recorded e, e' (lanes, n + 1) on the
    save grid -> (knots of trial j + 1, M^_j on the grid). p: Params with (lanes,) leaves."""
    tr, afc = p.trial, p.afc
    m_j = on_grid(coefficients(v), stride)
    col = lambda x: jnp.asarray(x)[..., None]
    raw = q_filter(m_j + col(tr.A_T) * e + col(tr.B_T) * de, tr.f_Q, dt)[..., ::stride]
    new = (1.0 - col(tr.gamma)) * raw + col(tr.gamma * afc.mass0)
    t_knot = jnp.arange(v.shape[-1], dtype=v.dtype) * (stride * dt)
    new = jnp.where(t_knot >= col(tr.t_l), new, v)
    return jnp.clip(new, col(afc.mass_min), col(afc.mass_max)), m_j


def initial_knots(p, n_knots, dtype):
    """Trial 0: M^_0 everywhere, (lanes, K)."""
    m0 = jnp.asarray(p.afc.mass0, dtype)
    return jnp.broadcast_to(m0[..., None], m0.shape + (n_knots,))
