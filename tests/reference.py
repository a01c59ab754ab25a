"""Independent numpy model of MODEL.md, solved with scipy's DOP853 piecewise between breakpoints.

Written from MODEL.md directly (not from afcjax.physics.model) so the cross-check tests both the
integrator and the model code.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.integrate import solve_ivp

PAPER = dict(ms0=290.0, payload=0.0, mu=59.0, ks=18812.0, c=3000.0, kt=250000.0, g=9.81, w=1.0,
             Fc=3500.0, tc=0.0, Fh=100.0, fh=1.0, th=0.0, a=0.08, Tb=4.0, tb=5.0,
             kp=0.3, kd=0.05, ka=29500.0, A=600.0, B=550.0, M0=290.0, tau_f=0.005, Ts=0.001, r=0.04,
             # MODEL.md 8.1-8.2: road "bump" or "iso" (lines: (n cycles/m, amplitude m, phase cycles)
             # flattened), speed v, fade; unilateral tyre; ride metrics over [tb + fade + delay, t_end]
             road="bump", lines=None, v=20.0, fade=1.0, unilateral=False, ride=False, delay=0.0,
             # MODEL.md 8.4, 9.3: the outer law under AFC ("pd", "pid", "lqi", "hook"); PID's ki; LQI's weights
             outer="pd", ki=0.5, c_sky=2500.0, c_gnd=0.0, Q=(1e4, 100.0, 100.0, 1.0, 1e5), ru=1e-6,
             # MODEL.md 8.3: accelerometer and force-sensor scale and bias; one-sample delay (sampled)
             ka_s=0.0, ba=0.0, kf_s=0.0, bf=0.0, cdelay=False)


def estimate(p, fa, acc, M):
    """F_m - M^ a_m with the sensors' scale and bias errors."""
    return (1 + p["kf_s"]) * fa + p["bf"] - M * ((1 + p["ka_s"]) * acc + p["ba"])


def lqi_gain(p):
    """K of u = -K (zs - r, zs', zu, zu', int e): scipy's CARE on the nominal passive plant."""
    from scipy.linalg import solve_continuous_are

    ms, mu, ks, c, kt = p["ms0"], p["mu"], p["ks"], p["c"], p["kt"]
    A = np.array([[0, 1, 0, 0, 0], [-ks / ms, -c / ms, ks / ms, c / ms, 0], [0, 0, 0, 1, 0],
                  [ks / mu, c / mu, -(ks + kt) / mu, -c / mu, 0], [-1, 0, 0, 0, 0.0]])
    B = np.array([[0], [1 / ms], [0], [-1 / mu], [0.0]])
    X = solve_continuous_are(A, B, np.diag(p["Q"]), np.array([[p["ru"]]]))
    return (B.T @ X)[0] / p["ru"]


def outer_force(p, law, x):
    """The outer law's force from MODEL.md 4 and 8.4; x = (zs, vs, zu, vu, q, M, I, ...)."""
    zs, vs, zu, vu, I = x[0], x[1], x[2], x[3], x[6]
    e, de = p["r"] - zs, -vs
    if law == "pd":
        return p["ka"] * (p["kp"] * e + p["kd"] * de)
    if law == "pid":
        return p["ka"] * (p["kp"] * e + p["ki"] * I + p["kd"] * de)
    if law == "hook":  # MODEL.md 9.3: PD's position term, skyhook on zs', groundhook on zu'
        return p["ka"] * p["kp"] * e - p["c_sky"] * vs + p["c_gnd"] * vu
    return -float(p["K"] @ np.array([zs - p["r"], vs, zu, vu, I]))


def road(p, t):
    if callable(p["road"]):  # a road written out by a test (z_r(t); pieces end at tb and tb + Tb)
        return float(p["road"](t))
    if p["road"] == "iso":  # the sum of sines written out, with the raised-cosine fade-in
        if t < p["tb"]:
            return 0.0
        n, amp, ph = p["lines"]
        s = (t - p["tb"]) / p["fade"] if p["fade"] > 0 else 1.0
        fade = 1.0 if s >= 1 else 0.5 * (1 - np.cos(np.pi * s))
        return fade * float(np.sum(amp * np.sin(2 * np.pi * (n * p["v"] * (t - p["tb"]) + ph))))
    s = (t - p["tb"]) / p["Tb"]
    return p["a"] * np.sin(2 * np.pi * s) if 0 <= s <= 1 else 0.0


def wk_stages():
    """ISO 2631-1 Annex A's Wk as four biquads (num, den) in s, each realised by scipy.signal."""
    from scipy.signal import tf2ss

    w = lambda f: 2 * np.pi * f
    w1, w2, w3, w4, w5, w6 = w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35)
    q1 = q2 = 1 / np.sqrt(2)
    q4, q5, q6 = 0.63, 0.91, 0.91
    tfs = [([1, 0, 0], [1, w1 / q1, w1**2]), ([w2**2], [1, w2 / q2, w2**2]),
           ([w4**2 / w3, w4**2], [1, w4 / q4, w4**2]), ([1, w5 / q5, w5**2], [1, w6 / q6, w6**2])]
    return [tuple(np.atleast_2d(m) for m in tf2ss(n, d)) for n, d in tfs]


WK = wk_stages()


def wk(xw, u):
    """(dx of the cascade's 8 states, weighted output) for input u."""
    out, i = [], 0
    for A, B, C, D in WK:
        x = xw[i:i + A.shape[0]]
        out.append(A @ x + B[:, 0] * u)
        u = float(C[0] @ x + D[0, 0] * u)
        i += A.shape[0]
    return np.concatenate(out), u


def contact(p, zu, zr):
    """(k_t (z_u - z_r) as the wheel feels it, unfloored): F0 - first is the contact force."""
    ft = p["kt"] * (zu - zr)
    f0 = (p["ms0"] + p["mu"]) * p["g"]
    return (min(ft, f0) if p["unilateral"] else ft), ft


def force(p, t):
    fc = p["Fc"] if t >= p["tc"] else 0.0
    fh = p["Fh"] * np.sin(2 * np.pi * p["fh"] * (t - p["th"])) if t >= p["th"] else 0.0
    return fc + fh


def rhs(t, x, p, controller, loop, mass, hold=0.0):
    zs, vs, zu, vu, q, M = x[:6]
    ms = p["ms0"] + p["payload"]
    S = p["ks"] * (zu - zs) + p["c"] * (vu - vs) - force(p, t) - p["w"] * p["payload"] * p["g"]
    e, de = p["r"] - zs, -vs
    law = p["outer"] if controller == "afc" else controller
    u = 0.0 if controller == "passive" else outer_force(p, law, x)
    if controller != "afc":
        fa = u
    elif loop == "filtered":
        fa = u + q
    elif loop == "ideal":
        fa = ms / M * u - S
    else:
        fa = hold
    acc = (S + fa) / ms
    accu = (-contact(p, zu, road(p, t))[0] - p["ks"] * (zu - zs) - p["c"] * (vu - vs) - fa) / p["mu"]
    dq = (estimate(p, fa, acc, M) - q) / p["tau_f"] if (controller == "afc" and loop == "filtered") else 0.0
    dM = p["A"] * e + p["B"] * de if (controller == "afc" and mass == "ilc") else 0.0
    dI = e if law in ("pid", "lqi") else 0.0
    out = np.array([vs, acc, vu, accu, dq, dM, dI])
    return np.concatenate([out, wk(x[7:], acc)[0]]) if p["ride"] else out


def _lift_event(p):
    """Zero of the would-be contact force F0 + k_t (z_r - z_u): where a unilateral tyre's kink is."""
    def ev(t, x, *args):
        return (p["ms0"] + p["mu"]) * p["g"] - p["kt"] * (x[2] - road(p, t))
    ev.terminal = True
    return ev


def _pieces(controller, loop, mass, t_end, rtol, atol, p):
    """(a, b, dense solution, held command) for each piece between breakpoints, in order; a
    unilateral tyre also ends a piece at each lift-off and touch-down (scipy event location)."""
    p["K"] = lqi_gain(p)  # once per run; read by outer_force under LQI
    x = np.zeros(15 if p["ride"] else 7)
    x[5] = p["M0"]
    ends = (p["tb"], p["tb"] + p["fade"]) if p["road"] == "iso" else (p["tb"], p["tb"] + p["Tb"])
    bps = {0.0, t_end, p["tc"], p["th"], *ends, max(t_end - 2.0, 0.0)}
    if p["ride"]:
        bps.add(ride_start(p))
    sampled = controller == "afc" and loop == "sampled"
    if sampled:
        n = int(round(t_end / p["Ts"]))
        bps |= {k * p["Ts"] for k in range(n + 1)}
    edges = sorted(b for b in bps if 0 <= b <= t_end)
    hold = pending = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if sampled:  # F^_d[k] = F_a[k-1] - M^ zs''(t_k) under the held force, then hold the new command
            acc = rhs(a, x, p, controller, loop, mass, hold)[1]
            new = outer_force(p, p["outer"], x) + estimate(p, hold, acc, x[5])
            if p["cdelay"]:  # computed at t_k, applied from t_{k+1}
                hold, pending = pending, new
            else:
                hold = new
        while a < b:
            sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                            args=(p, controller, loop, mass, hold), events=_lift_event(p) if p["unilateral"] else None)
            end = sol.t[-1]
            if end < b and end - a < 1e-12:  # stopped at its own start (the event it began on): cross it
                sol = solve_ivp(rhs, (a, min(a + 1e-9, b)), x, method="DOP853", rtol=rtol, atol=atol,
                                dense_output=True, args=(p, controller, loop, mass, hold))
                end = sol.t[-1]
            yield a, end, sol.sol, hold
            x, a = sol.y[:, -1], end


def ride_start(p):
    return p["tb"] + p["fade"] + p["delay"]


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
        zs, vs, zu, vu, q, M = x[:6]
        d = rhs(ti, x, p, controller, loop, mass, hold)
        ms = p["ms0"] + p["payload"]
        S = p["ks"] * (zu - zs) + p["c"] * (vu - vs) - force(p, ti) - p["w"] * p["payload"] * p["g"]
        zr = road(p, ti)
        ft, free = contact(p, zu, zr)
        fa = d[1] * ms - S
        row = dict(zs=zs, zu=zu, zr=zr, M=M, e=p["r"] - zs, acc=d[1], fa=fa, ft=ft, S=S,
                   lift=float(free > (p["ms0"] + p["mu"]) * p["g"]), power=abs(fa * (vs - vu)))
        if p["ride"]:
            row["aw"] = wk(x[7:], d[1])[1]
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
    tw = ride_start(p)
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
        if p["ride"] and a >= tw:  # tw is a piece edge
            d = o["zs"] - o["zu"]
            for k in ("aw2", "aw4", "acc2", "wft", "wft2", "lift", "power", "wd", "wd2"):
                f = {"aw2": o["aw"] ** 2, "aw4": o["aw"] ** 4, "acc2": o["acc"] ** 2, "wft": o["ft"],
                     "wft2": o["ft"] ** 2, "lift": o["lift"], "power": o["power"], "wd": d, "wd2": d**2}[k]
                quad[k] = quad.get(k, 0.0) + float(w @ f)
        last = sol(b)
    g = {k: np.concatenate(v) for k, v in g.items()}
    T = t_end
    ms = p["ms0"] + p["payload"]
    var_ft = max(quad["ft2"] / T - (quad["ft"] / T) ** 2, 0.0)
    after = grid >= 2.0
    wheel = (ms + p["mu"]) * p["g"] + p["Fc"]  # F_st: the static contact force, payload and constant force included
    ride = {}
    if p["ride"]:
        Tw, inw = T - tw, grid >= tw
        ride = dict(aw=np.sqrt(quad["aw2"] / Tw), vdv=quad["aw4"] ** 0.25, liftoff_share=quad["lift"] / Tw,
                    ride_accel_rms=np.sqrt(quad["acc2"] / Tw), power_mean=quad["power"] / Tw,
                    ride_tyre_load_rms=np.sqrt(max(quad["wft2"] / Tw - (quad["wft"] / Tw) ** 2, 0.0)) / wheel,
                    ride_travel_max=np.abs(g["zs"] - g["zu"])[inw].max(),
                    ride_travel_rms=np.sqrt(max(quad["wd2"] / Tw - (quad["wd"] / Tw) ** 2, 0.0)))
    return dict(**ride,
        zs_min=g["zs"].min(), zs_max=g["zs"].max(), zs_final=last[0],
        e_rms=np.sqrt(quad["e2"] / T), e_max_after_2s=np.abs(g["e"][after]).max(), e_ss=quad["ess"] / min(2.0, T),
        itae=quad["te"], accel_rms=np.sqrt(quad["a2"] / T), accel_peak=np.abs(g["acc"]).max(),
        travel_max=np.abs(g["zs"] - g["zu"]).max(), tyre_load_rms=np.sqrt(var_ft) / wheel,
        fa_peak=np.abs(g["fa"]).max(), fa_rms=np.sqrt(quad["f2"] / T),
        mhat_min=g["M"].min(), mhat_max=g["M"].max(), mhat_final=last[5],
    ), g


@functools.lru_cache(maxsize=None)
def run_cached(controller, loop="filtered", mass="ilc", **over):
    """run(), computed once per process for each configuration (several test files share them)."""
    return run(controller, loop, mass, **over)
