"""Independent numpy model of MODEL.md, solved with scipy's DOP853 piecewise between breakpoints.

Written from MODEL.md directly (not from afcjax.model) so the cross-check tests both the
integrator and the model code.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.integrate import solve_ivp

PAPER = dict(ms0=290.0, payload=0.0, mu=59.0, ks=18812.0, c=3000.0, kt=250000.0, g=9.81, w=1.0,
             Fc=3500.0, tc=0.0, Fh=100.0, fh=1.0, th=0.0, a=0.08, Tb=4.0, tb=5.0,
             kp=0.3, kd=0.05, ka=29500.0, A=600.0, B=550.0, M0=290.0, tau_f=0.005, Ts=0.001, r=0.04)


def road(p, t):
    s = (t - p["tb"]) / p["Tb"]
    return p["a"] * np.sin(2 * np.pi * s) if 0 <= s <= 1 else 0.0


def force(p, t):
    fc = p["Fc"] if t >= p["tc"] else 0.0
    fh = p["Fh"] * np.sin(2 * np.pi * p["fh"] * (t - p["th"])) if t >= p["th"] else 0.0
    return fc + fh


def rhs(t, x, p, controller, loop, mass, hold=0.0):
    zs, vs, zu, vu, q, M = x
    ms = p["ms0"] + p["payload"]
    S = p["ks"] * (zu - zs) + p["c"] * (vu - vs) - force(p, t) - p["w"] * p["payload"] * p["g"]
    e, de = p["r"] - zs, -vs
    pd = p["ka"] * (p["kp"] * e + p["kd"] * de)
    if controller == "passive":
        fa = 0.0
    elif controller == "pd":
        fa = pd
    elif loop == "filtered":
        fa = pd + q
    elif loop == "ideal":
        fa = ms / M * pd - S
    else:
        fa = hold
    acc = (S + fa) / ms
    accu = (p["kt"] * (road(p, t) - zu) - p["ks"] * (zu - zs) - p["c"] * (vu - vs) - fa) / p["mu"]
    dq = (fa - M * acc - q) / p["tau_f"] if (controller == "afc" and loop == "filtered") else 0.0
    dM = p["A"] * e + p["B"] * de if (controller == "afc" and mass == "ilc") else 0.0
    return np.array([vs, acc, vu, accu, dq, dM])


def _pieces(controller, loop, mass, t_end, rtol, atol, p):
    """(a, b, dense solution, held command) for each piece between breakpoints, in order."""
    x = np.array([0, 0, 0, 0, 0, p["M0"]], float)
    bps = {0.0, t_end, p["tc"], p["th"], p["tb"], p["tb"] + p["Tb"], max(t_end - 2.0, 0.0)}
    sampled = controller == "afc" and loop == "sampled"
    if sampled:
        n = int(round(t_end / p["Ts"]))
        bps |= {k * p["Ts"] for k in range(n + 1)}
    edges = sorted(b for b in bps if 0 <= b <= t_end)
    hold = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if sampled:  # F^_d[k] = F_a[k-1] - M^ zs''(t_k) under the held force, then hold the new command
            acc = rhs(a, x, p, controller, loop, mass, hold)[1]
            e, de = p["r"] - x[0], -x[1]
            hold = p["ka"] * (p["kp"] * e + p["kd"] * de) + hold - x[5] * acc
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                        args=(p, controller, loop, mass, hold))
        yield a, b, sol.sol, hold
        x = sol.y[:, -1]


def solve(controller, loop="filtered", mass="ilc", t_end=20.0, t_eval=None, rtol=1e-10, atol=1e-12, **over):
    """z_s on t_eval from piecewise DOP853 runs (pieces end at every breakpoint)."""
    p = dict(PAPER, **over)
    t_eval = np.asarray(t_eval)
    out = np.full(t_eval.shape, np.nan)
    for a, b, sol, _ in _pieces(controller, loop, mass, t_end, rtol, atol, p):
        sel = (t_eval >= a) & (t_eval <= b)
        if sel.any():
            out[sel] = sol(t_eval[sel])[0]
    return out


def outputs(p, t, X, controller, loop, mass, hold):
    """Every signal the metrics need, from states X (6, n) at times t (n,), by MODEL.md directly."""
    out = {}
    for i, (ti, x) in enumerate(zip(t, X.T)):
        zs, vs, zu, vu, q, M = x
        d = rhs(ti, x, p, controller, loop, mass, hold)
        ms = p["ms0"] + p["payload"]
        S = p["ks"] * (zu - zs) + p["c"] * (vu - vs) - force(p, ti) - p["w"] * p["payload"] * p["g"]
        row = dict(zs=zs, zu=zu, M=M, e=p["r"] - zs, acc=d[1], fa=d[1] * ms - S, ft=p["kt"] * (zu - road(p, ti)), S=S)
        for k, v in row.items():
            out.setdefault(k, np.empty(len(t)))[i] = v
    return out


def run(controller, loop="filtered", mass="ilc", t_end=20.0, rtol=1e-11, atol=1e-13, dt_save=1e-3, h_quad=2.5e-4,
        **over):
    """(metrics, grid signals): every metric of MODEL.md section 5 from this model's own dense
    solution, and its signals on the save grid. Extremes are taken on the save grid (a grid point
    at a sample instant sees the new held command); integrals by composite Simpson on each piece
    between breakpoints (nodes at most h_quad apart)."""
    p = dict(PAPER, **over)
    n = int(round(t_end / dt_save))
    grid = np.arange(n + 1) * dt_save
    g = {}  # grid signals
    quad = dict(e2=0.0, te=0.0, a2=0.0, f2=0.0, ft=0.0, ft2=0.0, ess=0.0)
    last = None
    for a, b, sol, hold in _pieces(controller, loop, mass, t_end, rtol, atol, p):
        sel = (grid >= a) & ((grid < b) | (b == t_end))
        if sel.any():
            for k, v in outputs(p, grid[sel], sol(grid[sel]), controller, loop, mass, hold).items():
                g.setdefault(k, []).append(v)
        m = max(1, int(np.ceil((b - a) / (2 * h_quad))))
        ts = np.linspace(a, b, 2 * m + 1)
        w = np.ones(2 * m + 1)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        w *= (b - a) / (6 * m)
        o = outputs(p, ts, sol(ts), controller, loop, mass, hold)
        window = ts >= t_end - 2.0 if a >= t_end - 2.0 else np.zeros_like(ts, bool)  # a piece edge at T - 2
        for k, f in (("e2", o["e"] ** 2), ("te", ts * np.abs(o["e"])), ("a2", o["acc"] ** 2), ("f2", o["fa"] ** 2),
                     ("ft", o["ft"]), ("ft2", o["ft"] ** 2), ("ess", np.abs(o["e"]) * window)):
            quad[k] += float(w @ f)
        last = sol(b)
    g = {k: np.concatenate(v) for k, v in g.items()}
    T = t_end
    ms = p["ms0"] + p["payload"]
    var_ft = max(quad["ft2"] / T - (quad["ft"] / T) ** 2, 0.0)
    after = grid >= 2.0
    return dict(
        zs_min=g["zs"].min(), zs_max=g["zs"].max(), zs_final=last[0],
        e_rms=np.sqrt(quad["e2"] / T), e_max_after_2s=np.abs(g["e"][after]).max(), e_ss=quad["ess"] / min(2.0, T),
        itae=quad["te"], accel_rms=np.sqrt(quad["a2"] / T), accel_peak=np.abs(g["acc"]).max(),
        travel_max=np.abs(g["zs"] - g["zu"]).max(), tyre_load_rms=np.sqrt(var_ft) / ((ms + p["mu"]) * p["g"]),
        fa_peak=np.abs(g["fa"]).max(), fa_rms=np.sqrt(quad["f2"] / T),
        mhat_min=g["M"].min(), mhat_max=g["M"].max(), mhat_final=last[5],
    ), g


@functools.lru_cache(maxsize=None)
def run_cached(controller, loop="filtered", mass="ilc", **over):
    """run(), computed once per process for each configuration (several test files share them)."""
    return run(controller, loop, mass, **over)
