"""Cost and accuracy of the spectral ride metrics and the LQ envelope (docs/MODEL.md 9.1-9.2).

Rows (PD unless said; class C; a GRID x GRID map of payload 0-300 kg x speed 10-30 m/s):
  linearise           afcjax.linear.linearise alone (the Jacobians and the operating point)
  band                the band quadrature of every output after linearise (numpy, BAND_POINTS nodes)
  rational            the rational road's Lyapunov solve (jit, pure jnp), per lane
  envelope dual       envelope.efficiency (comfort in z_s'' and in a_w) at each lane's metrics
  gradient            d(rational accel + aw + tyre + travel mean squares)/d(kp, kd, ka) over 1 024 lanes, by
                      jax.grad, against the forward evaluation: the ratio the trade-off tuner pays
Then the band quadrature's convergence (relative change at 1/4, 1/2, 2x BAND_POINTS) and the
rational-against-band gaps per controller at 10 and 30 m/s.

    python benchmarks/spectral.py [--grid 200]
"""
from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax.simulation import core
from afcjax import envelope, linear
from afcjax.physics import model, params as P
from afcjax.analysis import spectral

CONTROLLERS = {"passive": {}, "pd": {}, "pid": {}, "lqi": {}, "hook": {}, "afc": dict(mass="fixed")}


def timed(fn, repeat=3):
    fn()  # compile / warm
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return float(np.median(walls))


def grid_overrides(n):
    m, v = np.meshgrid(np.linspace(0, 300, n), np.linspace(10, 30, n), indexing="ij")
    return {"vehicle.payload": m.ravel(), "disturbance.road.speed": v.ravel(), "disturbance.road.gd0": 256e-6}


def static_of(controller="pd", **kw):
    return P.Static(controller, **{"loop": "filtered", "mass": "ilc", **kw})


def cost_rows(n_grid):
    over = grid_overrides(n_grid)
    n = n_grid**2
    p, _ = core.batch_params(over)
    static = core.finalize_static(static_of(), p)
    lin = linear.linearise(static, p)
    rows = {"linearise": timed(lambda: linear.linearise(static, p), 1) / n,
            "band": timed(lambda: spectral.variances(lin, p, "band"), 1) / n,
            "rational": timed(lambda: spectral.variances(lin, p, "rational"), 3) / n}
    var, _ = spectral.variances(lin, p, "rational")
    rows["scipy peer: solve_continuous_lyapunov per lane"], ref = scipy_peer(lin, p, min(n, 2000))
    gap = float(np.max(np.abs(var["accel"][:len(ref)] / ref - 1)))
    print(f"  (rational accel variance against the scipy peer: max relative gap {gap:.1e})")
    m = min(n, 512)  # the dual is costlier (tens of ms a lane): timed on the first lanes of the map
    sub = jax.tree_util.tree_map(lambda x: np.broadcast_to(np.asarray(x), (n,))[:m], p)
    args = [var[k][:m] for k in ("accel", "tyre_load", "travel", "aw")]
    rows["envelope dual (z_s'' and a_w)"] = timed(lambda: envelope.efficiency(sub, *args), 1) / m
    return rows


def scipy_peer(lin, p, m):
    """The rational variances as a scipy user would get them: one solve_continuous_lyapunov per lane
    of the same augmented loop (loop, road filter, Wk), built here in numpy. s/lane, and max rel gap."""
    from scipy.linalg import solve_continuous_lyapunov

    Aw, Bw, Cw, Dw = spectral.wk_state_space()
    gd0 = np.broadcast_to(np.asarray(p.disturbance.road.gd0, float), (lin.A.shape[0],))
    v = np.broadcast_to(np.asarray(p.disturbance.road.speed, float), (lin.A.shape[0],))
    out = []
    t0 = time.perf_counter()
    for i in range(m):
        A, B, C, D = lin.A[i], lin.B[i, :, 0], lin.C[i], lin.D[i, :, 0]
        k = A.shape[0]
        wc = 2 * np.pi * spectral.N_C * v[i]
        W = 2 * np.pi**2 * spectral.N0**2 * gd0[i] * v[i]
        Aa = np.zeros((k + 10, k + 10))
        Aa[:k, :k], Aa[:k, k + 1] = A, B
        Aa[k:k + 2, k:k + 2] = [[0, 1], [-wc**2, -np.sqrt(2) * wc]]
        Aa[k + 2:, :k], Aa[k + 2:, k + 1], Aa[k + 2:, k + 2:] = np.outer(Bw[:, 0], C[1]), Bw[:, 0] * D[1], Aw
        g = np.zeros(k + 10)
        g[k + 1] = 1.0
        X = solve_continuous_lyapunov(Aa, -W * np.outer(g, g))
        c = np.concatenate([C[1], [0.0, D[1]], np.zeros(8)])
        out.append(c @ X @ c)
    return (time.perf_counter() - t0) / m, np.asarray(out)


def gradient_ratio(n=1024):
    over = grid_overrides(32)
    p, _ = core.batch_params({k: (v[:n] if np.ndim(v) else v) for k, v in over.items()})
    static = core.finalize_static(static_of(), p)
    one = spectral.rational_lane(static)
    q = model.prepare(linear.analysis_static(static), spectral._lanes(p, n))

    def total(g):
        qq = P.set_path(P.set_path(P.set_path(q, "gains.kp", g[0] + 0 * q.gains.kp), "gains.kd", g[1] + 0 * q.gains.kd),
                        "gains.ka", g[2] + 0 * q.gains.ka)
        var, _ = jax.vmap(one)(qq)
        return sum(jnp.sum(v) for k, v in var.items() if k != "force")

    g0 = jnp.array([0.3, 0.05, 29500.0])
    fwd = jax.jit(total)
    grad = jax.jit(jax.value_and_grad(total))
    t_f = timed(lambda: fwd(g0).block_until_ready())
    t_g = timed(lambda: jax.block_until_ready(grad(g0)))
    return t_f, t_g


def convergence():
    out = {}
    for c, kw in CONTROLLERS.items():
        lin, _ = linear.analyse(c, overrides={"vehicle.payload": [0.0, 300.0]}, **kw)
        p, _ = core.batch_params({"vehicle.payload": [0.0, 300.0]})
        ref = spectral.band_variances(lin, p.disturbance.road, 4 * spectral.BAND_POINTS - 3)
        out[c] = {f: max(float(np.max(np.abs(spectral.band_variances(lin, p.disturbance.road, pts)[k] / ref[k] - 1)))
                         for k in ("accel", "aw", "tyre_load", "travel"))
                  for f, pts in (("1/4", (spectral.BAND_POINTS - 1) // 4 + 1), ("1/2", (spectral.BAND_POINTS - 1) // 2 + 1),
                                 ("1", spectral.BAND_POINTS))}
    return out


def gaps():
    out = {}
    for c, kw in CONTROLLERS.items():
        over = {"vehicle.payload": [0.0, 300.0, 0.0, 300.0], "disturbance.road.speed": [10.0, 10.0, 30.0, 30.0]}
        b = spectral.analyse(c, overrides=over, road="band", **kw)
        r = spectral.analyse(c, overrides=over, road="rational", **kw)
        out[c] = {k: (float((r[k] / b[k] - 1).min()), float((r[k] / b[k] - 1).max())) for k in spectral.METRICS}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=200)
    a = ap.parse_args(argv)
    print(f"## cost per lane, PD, {a.grid} x {a.grid} lanes ({jax.device_count()} device(s))")
    rows = cost_rows(a.grid)
    for k, s in rows.items():
        print(f"  {k:48s} {1e6 * s:10.1f} us/lane")
    print(f"  rational against the scipy peer: {rows['scipy peer: solve_continuous_lyapunov per lane'] / rows['rational']:.1f}x faster")
    t_f, t_g = gradient_ratio()
    print(f"## gradient of the rational metrics in (kp, kd, ka), 1 024 lanes: forward {1e3 * t_f:.1f} ms, "
          f"value and gradient {1e3 * t_g:.1f} ms, ratio {t_g / t_f:.2f}")
    print(f"## band quadrature: max relative change against {4 * spectral.BAND_POINTS - 3} nodes")
    for c, row in convergence().items():
        print(f"  {c:8s} " + "  ".join(f"{f} x BAND_POINTS: {v:.1e}" for f, v in row.items()))
    print("## rational / band - 1 (min, max) over payload 0, 300 kg x speed 10, 30 m/s")
    for c, row in gaps().items():
        print(f"  {c:8s} " + "  ".join(f"{k.replace('spectral_', '')}: {100 * lo:+.2f} to {100 * hi:+.2f}%"
                                       for k, (lo, hi) in row.items()))


if __name__ == "__main__":
    main()
