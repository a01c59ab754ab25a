"""A compiled per-scenario peer: the paper's AFC scenario in numba, one scalar Dormand-Prince loop
per scenario, `prange` over scenarios (what a Python user who wants speed writes by hand).

The same outputs as afcjax's sweep run: the same tableau and Shampine dense output, the same step
controller (safety 0.9, factor in [0.2, 10], at most 0.9 after a rejection, Hairer's first step),
the same error norm (RMS over the 8 padded dynamic rows), the same cap of h just under 5 save-grid
points, breakpoint landing (stages clipped to the left limit, a fresh f after landing), the
quadratures as extra states outside the norm, and the extremes on the 1 ms grid from the dense
output; the same divergence bounds. Model: docs/MODEL.md sections 1-4 (filtered loop, ILC, PD
outer law, ideal actuator), written here from the model, not from afcjax's code.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from afcjax.simulation import dopri

# Dormand-Prince 5(4) and Shampine's dense output: afcjax's own coefficients, as numpy arrays
# (numba freezes global arrays into the compiled code).
C, B, E, P = (np.array(x) for x in (dopri.C, dopri.B, dopri.E, dopri.DENSE_LIST))
A = np.zeros((7, 6))
for _i, _row in enumerate(dopri.A):
    A[_i, :len(_row)] = _row
# afcjax's own XLA options allow reassociation and FMA contraction and keep NaN/inf semantics
# (core.CPU_OPTIONS); the same here, with numpy's error model (no ZeroDivisionError checks) and
# the helpers inlined by numba: 654 -> 1 089 scen/s (2 048 scenarios, 2 threads; NOTES.md).
FLAGS = dict(fastmath={"reassoc", "contract"}, error_model="numpy", inline="always")
ND, NQ = 6, 7  # dynamic states zs vs zu vu q M; quadratures int e^2, t|e|, a^2, fa^2, Ft, Ft^2, |e| (last 2 s)
NORM_ROWS = 8  # afcjax pads the dynamic rows to 8; the padding rows are zero and in the norm
LAND = 1.01
K_GRID = 5  # save-grid points one step may cover
# parameters (the paper's, docs/MODEL.md): ms0, mu, ks, c, kt, g, Fc, Fh, fh, a, tb, Tb, kp, kd, ka, A, B, M0, tau_f, r
PAPER = np.array([290.0, 59.0, 18812.0, 3000.0, 250000.0, 9.81, 3500.0, 100.0, 1.0, 0.08, 5.0, 4.0,
                  0.3, 0.05, 29500.0, 600.0, 550.0, 290.0, 0.005, 0.04])


@njit(cache=False, **FLAGS)
def _rhs(t, y, pr, payload, t_end, out):
    """dy/dt for the 6 dynamic states and the 7 quadratures; returns F_a."""
    ms0, mu, ks, c, kt, g, Fc, Fh, fh, a, tb, Tb, kp, kd, ka, A_, B_, M0, tau_f, r = pr
    zs, vs, zu, vu, q, M = y[0], y[1], y[2], y[3], y[4], y[5]
    m_s = ms0 + payload
    s = (t - tb) / Tb
    zr = a * math.sin(2 * math.pi * s) if 0.0 <= s <= 1.0 else 0.0
    fd = Fc + Fh * math.sin(2 * math.pi * fh * t)  # both from t = 0
    S = ks * (zu - zs) + c * (vu - vs) - fd - payload * g
    e = r - zs
    de = -vs
    fa = ka * (kp * e + kd * de) + q
    a_s = (S + fa) / m_s
    ft = kt * (zu - zr)
    out[0] = vs
    out[1] = a_s
    out[2] = vu
    out[3] = (-ft - ks * (zu - zs) - c * (vu - vs) - fa) / mu
    out[4] = (fa - M * a_s - q) / tau_f
    out[5] = A_ * e + B_ * de
    out[6] = e * e
    out[7] = t * abs(e)
    out[8] = a_s * a_s
    out[9] = fa * fa
    out[10] = ft
    out[11] = ft * ft
    out[12] = abs(e) if t >= t_end - 2.0 else 0.0
    return fa


@njit(cache=False, **FLAGS)
def _norm(err, y0, y1, rtol, atol):
    s = 0.0
    for i in range(ND):
        sc = atol + rtol * max(abs(y0[i]), abs(y1[i]))
        s += (err[i] / sc) ** 2
    return math.sqrt(s / NORM_ROWS)


@njit(cache=False, **FLAGS)
def _diverged(y, f, pr):
    """afcjax's bounds: |z_s| > 1 m, |z_s - z_u| > 1 m, tyre deflection > 0.5 m (from f's k_t (z_u - z_r) row)."""
    return abs(y[0]) > 1.0 or abs(y[0] - y[2]) > 1.0 or abs(f[10]) > 0.5 * pr[4]


@njit(cache=False, **FLAGS)
def _observe(t, y, dy, pr, omax):
    """Running maxima of zs, -zs, |zs''|, |F_a|, |e| after 2 s, travel, M^, -M^ at a grid point."""
    ka, kp, kd, r = pr[14], pr[12], pr[13], pr[19]
    e = r - y[0]
    fa = ka * (kp * e - kd * y[1]) + y[4]
    vals = (y[0], -y[0], abs(dy[1]), abs(fa), abs(e) if t >= 2.0 else 0.0, abs(y[0] - y[2]), y[5], -y[5])
    for i in range(8):
        if vals[i] > omax[i]:
            omax[i] = vals[i]


@njit(cache=False, **FLAGS)
def _solve_one(payload, pr, rtol, atol, t_end, n_grid, max_steps, bps, rec, rec_stride):
    """One scenario. Returns (metrics (16,), accepted, rejected, status); rec: z_s every rec_stride grid points."""
    n = ND + NQ
    dt = t_end / n_grid
    h_cap = K_GRID * dt / LAND * (1 - 1e-6)
    y = np.zeros(n)
    y[5] = pr[17]
    ks_ = np.zeros((7, n))
    ytmp = np.zeros(n)
    f0 = np.zeros(n)
    _rhs(0.0, y, pr, payload, t_end, f0)
    # Hairer's first step over the norm rows (as scipy's select_initial_step)
    d0 = 0.0
    d1 = 0.0
    for i in range(ND):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / NORM_ROWS)
    d1 = math.sqrt(d1 / NORM_ROWS)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    for i in range(n):
        ytmp[i] = y[i] + h0 * f0[i]
    f1 = np.zeros(n)
    _rhs(h0, ytmp, pr, payload, t_end, f1)
    d2 = 0.0
    for i in range(ND):
        sc = atol + abs(y[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / NORM_ROWS) / h0
    big = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if big <= 1e-15 else (0.01 / big) ** 0.2
    h = min(min(100 * h0, h1), h_cap)
    omax = np.full(8, -np.inf)
    _observe(0.0, y, f0, pr, omax)
    if rec.shape[0] > 0:
        rec[0] = y[0]
    t = 0.0
    j = 1
    n_acc = 0
    n_rej = 0
    status = 0
    f = f0.copy()
    y5 = np.zeros(n)
    err = np.zeros(ND)
    Q = np.zeros((4, ND))
    yj = np.zeros(ND)
    dyj = np.zeros(ND)
    while True:
        if _diverged(y, f, pr):
            status = 2
            break
        t_stop = t_end
        for b in bps:
            if b > t and b < t_stop:
                t_stop = b
        land = t + LAND * h >= t_stop
        h_prop = h
        if land:
            h = t_stop - t
        t_left = np.nextafter(t_stop, -np.inf) if land else np.inf
        for i in range(n):
            ks_[0, i] = f[i]
        for st in range(1, 6):
            for i in range(n):
                acc = 0.0
                for k in range(st):
                    acc += A[st, k] * ks_[k, i]
                ytmp[i] = y[i] + h * acc
            _rhs(min(t + C[st] * h, t_left), ytmp, pr, payload, t_end, ks_[st])
        for i in range(n):
            acc = 0.0
            for k in range(6):
                acc += B[k] * ks_[k, i]
            y5[i] = y[i] + h * acc
        _rhs(min(t + h, t_left), y5, pr, payload, t_end, ks_[6])
        for i in range(ND):
            acc = 0.0
            for k in range(7):
                acc += E[k] * ks_[k, i]
            err[i] = h * acc
        en = _norm(err, y, y5, rtol, atol)
        if not math.isfinite(en):
            en = np.inf
        accept = en <= 1.0
        t_new = t_stop if land else t + h
        finishing = t_new >= t_end
        if accept:
            # every save-grid point in [t, t_new) from the dense output
            for jj in range(4):
                for i in range(ND):
                    acc = 0.0
                    for k in range(7):
                        acc += P[k, jj] * ks_[k, i]
                    Q[jj, i] = acc
            while j < n_grid and j * dt < t_new:
                tj = j * dt
                th = (tj - t) / h
                for i in range(ND):
                    yj[i] = y[i] + (h * th) * (Q[0, i] + th * (Q[1, i] + th * (Q[2, i] + th * Q[3, i])))
                    dyj[i] = Q[0, i] + th * (2 * Q[1, i] + th * (3 * Q[2, i] + th * (4 * Q[3, i])))
                _observe(tj, yj, dyj, pr, omax)
                if rec.shape[0] > 0 and j % rec_stride == 0:
                    rec[j // rec_stride] = yj[0]
                j += 1
        factor = 0.9 * (en ** -0.2) if en > 0 else 0.9 * (1e-10 ** -0.2)
        factor = min(max(factor, 0.2), 10.0)
        if not accept:
            factor = min(factor, 0.9)
        h_next = h * factor
        if accept and land:
            h_next = max(h_next, h_prop)
        h = min(h_next, h_cap)
        if accept:
            bad = False
            for i in range(n):
                if not math.isfinite(y5[i]):
                    bad = True
            n_acc += 1
            if bad:
                status = 2
                break
            t = t_new
            for i in range(n):
                y[i] = y5[i]
            if land:
                _rhs(t, y, pr, payload, t_end, f)
            else:
                for i in range(n):
                    f[i] = ks_[6, i]
            if finishing:
                break
        else:
            n_rej += 1
        if n_acc + n_rej >= max_steps:
            status = 1
            break
    m = np.full(16, np.nan)
    if status == 0 and _diverged(y, f, pr):
        status = 2
    if status == 0:
        _observe(t, y, f, pr, omax)  # t_end
        if rec.shape[0] > 0 and n_grid % rec_stride == 0:
            rec[-1] = y[0]
        T = t_end
        m_s = pr[0] + payload
        wheel = (m_s + pr[1]) * pr[5]
        q = y[ND:]
        mean = q[4] / T
        vals = (-omax[1], omax[0], y[0], math.sqrt(q[0] / T), omax[4], q[6] / min(2.0, T), q[1],
                math.sqrt(q[2] / T), omax[2], omax[5], math.sqrt(max(q[5] / T - mean * mean, 0.0)) / wheel,
                omax[3], math.sqrt(q[3] / T), -omax[7], omax[6], y[5])
        for i in range(16):
            m[i] = vals[i]
    return m, n_acc, n_rej, status


METRICS = ("zs_min", "zs_max", "zs_final", "e_rms", "e_max_after_2s", "e_ss", "itae", "accel_rms", "accel_peak",
           "travel_max", "tyre_load_rms", "fa_peak", "fa_rms", "mhat_min", "mhat_max", "mhat_final")


@njit(parallel=True, cache=False, **FLAGS)
def solve_batch(payloads, pr, rtol, atol, t_end, n_grid, max_steps, bps, rec, rec_stride):
    """Every scenario (prange: one thread per core); rec (n_rec, n_pts): z_s of the first n_rec scenarios."""
    n = payloads.shape[0]
    out = np.empty((n, 16))
    steps = np.empty((n, 3), np.int64)
    empty = np.empty(0)
    for i in prange(n):
        r = rec[i] if i < rec.shape[0] else empty
        m, a, b, s = _solve_one(payloads[i], pr, rtol, atol, t_end, n_grid, max_steps, bps, r, rec_stride)
        out[i] = m
        steps[i, 0] = a
        steps[i, 1] = b
        steps[i, 2] = s
    return out, steps


def run(payloads, rtol=1e-6, atol=1e-9, t_end=20.0, dt_save=1e-3, n_rec=0, rec_dt=0.01):
    """(metrics DataFrame-ready dict, accepted, rejected, status, recorded z_s (n_rec, n_pts))."""
    n_grid = int(round(t_end / dt_save))
    stride = int(round(rec_dt / dt_save))
    rec = np.full((n_rec, n_grid // stride + 1), np.nan)
    bps = np.array([PAPER[10], PAPER[10] + PAPER[11], t_end - 2.0])
    max_steps = int(2000 * t_end) + 1000
    out, steps = solve_batch(np.asarray(payloads, float), PAPER, rtol, atol, t_end, n_grid, max_steps, bps, rec, stride)
    return dict(zip(METRICS, out.T)), steps[:, 0], steps[:, 1], steps[:, 2], rec
