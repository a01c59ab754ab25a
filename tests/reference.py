"""Independent numpy model of MODEL.md, solved with scipy's DOP853 piecewise between breakpoints.

Written from MODEL.md directly (not from afcjax.model) so the cross-check tests both the
integrator and the model code.
"""
from __future__ import annotations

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


def solve(controller, loop="filtered", mass="ilc", t_end=20.0, t_eval=None, rtol=1e-10, atol=1e-12, **over):
    """z_s on t_eval from piecewise DOP853 runs (pieces end at every breakpoint)."""
    p = dict(PAPER, **over)
    x = np.array([0, 0, 0, 0, 0, p["M0"]], float)
    bps = {0.0, t_end, p["tc"], p["th"], p["tb"], p["tb"] + p["Tb"]}
    sampled = controller == "afc" and loop == "sampled"
    if sampled:
        n = int(round(t_end / p["Ts"]))
        bps |= {k * p["Ts"] for k in range(n + 1)}
    edges = sorted(b for b in bps if 0 <= b <= t_end)
    t_eval = np.asarray(t_eval)
    out = np.full(t_eval.shape, np.nan)
    hold = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if sampled:  # F^_d[k] = F_a[k-1] - M^ zs''(t_k) under the held force, then hold the new command
            acc = rhs(a, x, p, controller, loop, mass, hold)[1]
            e, de = p["r"] - x[0], -x[1]
            hold = p["ka"] * (p["kp"] * e + p["kd"] * de) + hold - x[5] * acc
        sel = (t_eval >= a) & (t_eval <= b)
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                        args=(p, controller, loop, mass, hold))
        if sel.any():
            out[sel] = sol.sol(t_eval[sel])[0]
        x = sol.y[:, -1]
    return out
