"""Spectral ride metrics of the linear loops: RMS values on an ISO 8608 road without integration
(docs/MODEL.md 9.1).

The loop is the one of afcjax.linear (operating point, M^ fixed, bilateral tyre, no clip), driven
by the road height z_r alone (the external force is constant, so it adds no variance). Outputs:
z_s'', a_w (z_s'' through Wk), the dynamic tyre load k_t (z_u - z_r) / F_st, the travel z_s - z_u
about its mean, and the actuator force. The road is always the ISO road of
`disturbance.road.{gd0, waviness, speed}`, whatever `model.road` is. Two road models:

- `band`: sigma_y^2 = int |H_y(j 2 pi v n)|^2 G_d(n) dn over the realisation's band
  n in [2.83/256, 2.83] cycles/m, any waviness; Simpson's rule in ln n on BAND_POINTS points
  (numpy, modal form of H). benchmarks/spectral.py shows its convergence.
- `rational` (waviness 2): z_r is the output of a 2-state shaping filter driven by white noise, and
  sigma^2 comes from one Lyapunov solve of the loop with the road and Wk states (lyapunov.solve):
  exact for that road, pure jnp from the vector field on, differentiable in every parameter.
"""
from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from ..simulation import core
from .. import linear
from . import lyapunov
from ..physics import model, params as P, ride
from ..physics.lqi import solve_small
from ..physics.roads import BANDS, N0, N_MAX

OUTPUTS = ("accel", "aw", "tyre_load", "travel", "force")  # m/s^2, m/s^2, 1 (of F_st), m, N
from ..simulation.metrics import SPECTRAL_METRICS as METRICS  # noqa: E402
from ..physics.params import SPECTRAL_ROADS as ROAD_MODELS  # noqa: E402
BAND = (N_MAX / 2**BANDS, N_MAX)  # the realisation's band (docs/MODEL.md 8.1), cycles/m
N_C = 0.0123  # rational road: cut-on of the shaping filter, cycles/m (matches the band's road variance)
BAND_POINTS = 2049  # Simpson nodes in ln n: within 2.5e-12 of 8 193 nodes on every loop measured (benchmarks/NOTES.md)
C_ROWS = {name: linear.OUTPUTS.index(row) for name, row in
          (("accel", "accel"), ("travel", "travel"), ("tyre_load", "tyre_force"), ("force", "fa"))}


wheel_load = model.wheel_load  # F_st, the normaliser of every tyre load (docs/MODEL.md 8.2, 9.1)


@functools.lru_cache(maxsize=1)
def wk_state_space():
    """(A, B, C, D) of afcjax/physics/ride.py's Wk cascade (8 states), by differentiating its own equations."""
    x0, u0 = np.zeros(ride.N_STATES), 0.0
    dx = lambda x, u: jnp.stack(ride.derivatives(list(x), u)[0])
    y = lambda x, u: ride.derivatives(list(x), u)[1]
    with jax.ensure_compile_time_eval():  # constants, also when first asked for inside a trace
        A, B = jax.jacfwd(dx, (0, 1))(x0, u0)
        C, D = jax.jacfwd(y, (0, 1))(x0, u0)
    n = ride.N_STATES
    return tuple(np.asarray(m, float).reshape(shape) for m, shape in ((A, (n, n)), (B, (n, 1)), (C, (1, n)), (D, (1, 1))))


def rational_road(road):
    """(A_r (2, 2), W): r1' = r2, r2' = -w_c^2 r1 - sqrt(2) w_c r2 + xi, z_r = r2, E[xi xi] = W delta,
    so that z_r's one-sided PSD tends to G_d(n0) n0^2 v / f^2 above the cut-on w_c = 2 pi n_c v."""
    v = road.speed
    wc = 2 * math.pi * N_C * v
    A = jnp.stack([jnp.stack([jnp.zeros_like(wc), jnp.ones_like(wc)]), jnp.stack([-wc**2, -math.sqrt(2) * wc])])
    return A, 2 * math.pi**2 * N0**2 * road.gd0 * v


def check_rational(p):
    """The rational road (and the envelope on it) is the waviness-2 road: ValueError otherwise."""
    w = np.atleast_1d(np.asarray(p.disturbance.road.waviness, float))
    if np.any(w != 2.0):
        raise ValueError(f"the rational road (model.spectral_road 'rational', and the LQ envelope) has waviness 2 "
                         f"only; got disturbance.road.waviness {w[w != 2][0]:g}; use spectral_road 'band' for others")


def _solve_vec(J, r):
    return solve_small(J, r[:, None])[0][:, 0]


def rational_lane(static: P.Static):
    """one(q) -> ({output: variance}, stable) for one lane of Prepared params q (continuous loops).
    Pure jnp from the vector field (linear.lane_jacobians with a LAPACK-free Newton step)."""
    jac = linear.lane_jacobians(linear.analysis_static(static), solve=_solve_vec)
    Aw, Bw, Cw, Dw = (jnp.asarray(m) for m in wk_state_space())
    names = linear.state_names(static)
    # A full-state law's int z_r dt is the road filter's r1 (r1' = r2 = z_r) up to a constant: one state
    road_int = names.index("road_int") if "road_int" in names else None

    def one(q):
        A, B, C, D = jac(q)[:4]
        k = A.shape[0]
        Ar, W = rational_road(q.disturbance.road)
        e_r = jnp.zeros(2).at[1].set(1.0)  # z_r = r2
        bz, ca, da = B[:, 0], C[1], D[1, 0]
        z = lambda r, c: jnp.zeros((r, c))
        Aa = jnp.concatenate([
            jnp.concatenate([A, jnp.outer(bz, e_r), z(k, 8)], 1),
            jnp.concatenate([z(2, k), Ar, z(2, 8)], 1),
            jnp.concatenate([jnp.outer(Bw[:, 0], ca), jnp.outer(Bw[:, 0], da * e_r), Aw], 1)])
        g = jnp.zeros(k + 10).at[k + 1].set(1.0)  # the white noise drives r2'
        row = lambda c, d, w: jnp.concatenate([c, d * e_r, w])
        if road_int is not None:  # r1's column joins road_int's, and r1 goes
            keep = np.array([i for i in range(k + 10) if i != k])
            Aa = Aa.at[:, road_int].add(Aa[:, k])[keep][:, keep]
            g = g[keep]
            row = lambda c, d, w, full=row: full(c, d, w)[keep]  # r1's entry is 0 in every output row
        X, err = lyapunov.solve_checked(Aa, W * jnp.outer(g, g))
        rows = {name: row(C[i], D[i, 0], jnp.zeros(8)) for name, i in C_ROWS.items()}
        rows["aw"] = row(Dw[0, 0] * ca, Dw[0, 0] * da, Cw[0])
        var = {name: r @ X @ r for name, r in rows.items()}
        var["tyre_load"] = var["tyre_load"] / wheel_load(q) ** 2
        return var, err < 1e-8  # the sign iteration converged: every pole in the open left half plane

    return one


@functools.lru_cache(maxsize=32)
def _rational_compiled(static: P.Static):
    one = rational_lane(static)
    return core.jit(jax.vmap(lambda q: one(q)))


def _modal_response(lin: linear.Linearised, omega):
    """H (lanes, n_f, outputs of linear.OUTPUTS) from z_r, by eigendecomposition; lanes whose
    eigenvectors are ill-conditioned fall back to a solve per frequency."""
    A, b = lin.A, lin.B[:, :, 0]
    ok = np.all(np.isfinite(A), axis=(1, 2))
    A = np.where(ok[:, None, None], A, 0.0)
    lam, V = np.linalg.eig(A)
    left = np.linalg.solve(V, b.astype(complex)[..., None])[..., 0]  # (n, k)
    right = np.einsum("nok,nki->noi", lin.C, V)  # (n, outputs, k)
    H = np.einsum("noi,ni,nfi->nfo", right, left, 1.0 / (1j * omega[:, :, None] - lam[:, None, :]))
    H = H + lin.D[:, None, :, 0]
    bad = np.linalg.cond(V) > 1e8
    for i in np.flatnonzero(bad & ok):
        X = np.linalg.solve(1j * omega[i][:, None, None] * np.eye(A.shape[1]) - A[i], b[i].astype(complex)[None, :, None])
        H[i] = np.einsum("ok,fk->fo", lin.C[i], X[..., 0]) + lin.D[i, :, 0]
    return np.where(ok[:, None, None], H, np.nan)


def band_variances(lin: linear.Linearised, road, points: int = BAND_POINTS) -> dict:
    """{output: variance} per lane on the ISO band (numpy); road: the lanes' Road parameters."""
    if points < 3 or points % 2 == 0:
        raise ValueError(f"Simpson's rule needs an odd number of nodes >= 3; got {points}")
    n_lanes = lin.A.shape[0]
    gd0, w, v = (np.broadcast_to(np.asarray(x, float), (n_lanes,)) for x in (road.gd0, road.waviness, road.speed))
    ln_n = np.linspace(math.log(BAND[0]), math.log(BAND[1]), points)
    n = np.exp(ln_n)
    simpson = np.ones(points)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    simpson *= (ln_n[1] - ln_n[0]) / 3
    omega = 2 * math.pi * v[:, None] * n[None, :]
    H = _modal_response(lin, omega)
    weight = simpson * n * gd0[:, None] * (n / N0) ** (-w[:, None])  # G_d(n) dn per node
    power = lambda h: np.einsum("nf,nf->n", np.abs(h) ** 2, weight)
    out = {name: power(H[..., i]) for name, i in C_ROWS.items()}
    out["aw"] = power(H[..., C_ROWS["accel"]] * ride.response(omega / (2 * math.pi)))
    return out


def band_psd(lin: linear.Linearised, road, f_hz) -> dict:
    """{output: one-sided PSD (lanes, len(f_hz))} in time, on the ISO band (0 outside it): the
    integrand of band_variances written per Hz, G_z(f) = G_d(f / v) / v times |H|^2, with `aw`
    the acceleration through Wk (for figures; band_variances integrates the same in ln n)."""
    f = np.asarray(f_hz, float)
    n_lanes = lin.A.shape[0]
    gd0, w, v = (np.broadcast_to(np.asarray(x, float), (n_lanes,))[:, None] for x in (road.gd0, road.waviness, road.speed))
    n = f[None, :] / v
    road_psd = np.where((n >= BAND[0]) & (n <= BAND[1]), gd0 * (n / N0) ** (-w) / v, 0.0)
    H = _modal_response(lin, np.broadcast_to(2 * math.pi * f, (n_lanes, f.size)))
    out = {name: np.abs(H[..., i]) ** 2 * road_psd for name, i in C_ROWS.items()}
    out["aw"] = np.abs(H[..., C_ROWS["accel"]] * ride.response(f)[None, :]) ** 2 * road_psd
    return out


def lane_status(lin: linear.Linearised) -> np.ndarray:
    """linear's status, then `sampled_loop` (no single transfer function), `marginal` (a pole on
    the imaginary axis to rounding, as the ideal loop's undamped wheel hop or an exact zero pole)
    and `unstable`: the spectral metrics need an asymptotically stable continuous loop."""
    status = lin.status.copy()
    if lin.M is not None:
        return np.where(status == "ok", "sampled_loop", status).astype(object)
    loop = [i for i, n in enumerate(lin.states) if n not in linear.INPUT_INTEGRALS]  # the road's own zero pole is no loop's
    lam = np.linalg.eigvals(np.where(np.isfinite(lin.A), lin.A, 0.0)[:, loop][:, :, loop])
    scale = np.maximum(np.abs(lam).max(1), 1.0)
    top = lam.real.max(1)
    status = np.where((status == "ok") & (top > 1e-9 * scale), "unstable", status)
    return np.where((status == "ok") & (top >= -1e-9 * scale), "marginal", status).astype(object)


def variances(lin: linear.Linearised, p, road_model: str = "band") -> tuple[dict, np.ndarray]:
    """({output: variance}, status) per lane of a Linearised batch whose parameters are p."""
    status = lane_status(lin)
    n = len(status)
    if road_model == "rational":
        check_rational(p)
        if lin.M is not None:
            var = {k: np.full(n, np.nan) for k in OUTPUTS}
        else:
            q = model.prepare(linear.analysis_static(lin.static), _lanes(p, n))
            var, stable = _rational_compiled(lin.static)(q)
            var = {k: np.asarray(v) for k, v in var.items()}
            status = np.where((status == "ok") & ~np.asarray(stable), "unstable", status).astype(object)
    elif road_model == "band":
        if lin.M is not None:
            var = {k: np.full(n, np.nan) for k in OUTPUTS}
        else:
            var = band_variances(lin, p.disturbance.road)
            var["tyre_load"] = var["tyre_load"] / np.broadcast_to(np.asarray(wheel_load(p), float), (n,)) ** 2
    else:
        raise ValueError(f"unknown spectral road {road_model!r}; choose one of {', '.join(ROAD_MODELS)}")
    ok = status == "ok"
    return {k: np.where(ok, v, np.nan) for k, v in var.items()}, status


def _lanes(p, n):
    return jax.tree_util.tree_map(lambda x: jnp.broadcast_to(jnp.asarray(x, jnp.float64), (n,)), p)


def sweep_metrics(lin: linear.Linearised, p, road_model: str) -> tuple[dict, np.ndarray]:
    """METRICS (RMS values) and the status per lane, as a sweep's linear chunk stores them."""
    var, status = variances(lin, p, road_model)
    return {m: np.sqrt(var[k]) for m, k in zip(METRICS, ("accel", "aw", "tyre_load", "travel"))}, status


def invariant_points(vehicle) -> dict:
    """Hedrick and Butsuen's invariant points (docs/MODEL.md 9.1) of a vehicle (params.Vehicle,
    scalars or lanes): whatever the controller whose force acts between body and wheel,
    |z_s'' / z_r| = k_t / m_s at f_1 = sqrt(k_t / m_u) / 2 pi, and |(z_s - z_u) / z_r| =
    (m_s + m_u) / m_s at f_2 = sqrt(k_t / (m_s + m_u)) / 2 pi, with m_s = m_s0 + payload."""
    ms = np.asarray(vehicle.ms0) + np.asarray(vehicle.payload)
    kt, mu = np.asarray(vehicle.kt), np.asarray(vehicle.mu)
    return {"f1_hz": np.sqrt(kt / mu) / (2 * np.pi), "accel_per_road": kt / ms,
            "f2_hz": np.sqrt(kt / (ms + mu)) / (2 * np.pi), "travel_per_road": (ms + mu) / ms}


def analyse(controller: str = "afc", *, loop: str = "filtered", mass: str = "ilc", outer: str = "pd",
            overrides: dict | None = None, road: str = "band") -> pd.DataFrame:
    """Per lane: the four spectral metrics, spectral_force_rms (N), the road model and the status,
    for a batch given by dotted-path overrides (as afcjax.linear.analyse and simulate)."""
    static, p, _ = core.configure(P.Static(controller, loop, mass, outer=outer), overrides)
    lin = linear.linearise(static, p)
    var, status = variances(lin, p, road)
    frame = pd.DataFrame({k: np.sqrt(var[k]) for k in ("accel", "aw", "tyre_load", "travel", "force")})
    frame.columns = [*METRICS, "spectral_force_rms"]
    frame["spectral_road"] = road
    frame["status"] = status
    return frame
