"""Linear analysis from the project's own vector field (docs/MODEL.md section 8.5).

The operating point is the lane's equilibrium under `mass: fixed` at M^ = M^_0, with z_r = 0,
F_d = F_c (no harmonic) and the reference r. jax.jacfwd of model.vector_field_inputs there gives
(A, B, C, D) for the inputs (z_r, F_d) and the outputs OUTPUTS; there is no second model. Rows
with no dynamics in the configuration (quadratures, padding, Wk) are left out. Eigenvalues,
damping and the frequency responses are computed in numpy over all lanes at once.

The `sampled` loop is analysed exactly over one period: the plant's matrix exponential with the
held force frozen, composed with the linearised update map; its spectral radius rho and growth
rate sigma = ln(rho) / T_s say whether, and how fast, it diverges. Its frequency responses are not
computed (NaN): a sampled loop's response is not one transfer function of the continuous input.
"""
from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..simulation import core
from ..physics import model, params as P

INPUTS = ("zr", "fd")  # road height (m), external force on the body (N, downward)
OUTPUTS = ("zs", "accel", "travel", "tyre_force", "fa")  # m, m/s^2, m (z_s - z_u), N (k_t (z_u - z_r)), N
from ..simulation.metrics import LINEAR_METRICS  # noqa: E402  (max_real_pole, min_damping, wheel_hop_damping, spectral_radius, growth_rate)
HELD = ("hold", "pending")  # rows that change only at sample instants
# Rows whose rate is an input alone (a full-state law's int z_r dt): 0 at the operating point, not
# solved for there, and no mode of the loop (their zero eigenvalue is the road's, not the car's).
INPUT_INTEGRALS = ("road_int",)
GROUPS = {"zs": "body", "vs": "body", "zu": "wheel hop", "vu": "wheel hop", "q": "filter", "fa": "actuator lag",
          "integ": "integrator", "hold": "held force", "pending": "held force", "road_int": "road"}
NEWTON_STEPS = 3  # affine away from the clip: one step lands, the others polish the rounding
T_OP = 1.0e6  # the time the vector field is evaluated at: after every onset and window


class Linearised(NamedTuple):
    static: P.Static  # the configuration analysed (mass fixed)
    states: tuple  # state names, in the rows of A
    A: np.ndarray  # (n, k, k) continuous-time; for `sampled`, the plant with the held force frozen
    B: np.ndarray  # (n, k, 2)
    C: np.ndarray  # (n, 5, k)
    D: np.ndarray  # (n, 5, 2)
    x0: np.ndarray  # (n, k) the operating point
    status: np.ndarray  # (n,) "ok", "saturated" (the command at equilibrium is clipped) or "no_equilibrium"
    M: np.ndarray | None  # (n, k, k) `sampled`: the exact one-period closed-loop map
    Ts: np.ndarray | None  # (n,) sample periods


def analysis_static(static: P.Static) -> P.Static:
    """The configuration linearised: M^ fixed; no noise, stops, unilateral tyre or ride states, and
    no clip (the clip has no derivative at a saturated point: the unclipped equilibrium's command
    is compared with F_max instead, and such a point is reported `saturated`). The road enters as an
    input, so no road table is built (its cells are shared by the lanes, which are vmapped here)."""
    return dataclasses.replace(static, mass="fixed", ride=False).with_branches(
        sensors=False, noise=(), stops=False, unilateral=False, slew=False, saturation=False, road_table=())


def _rows(static):
    lay = model.layout(static)
    names = [n for n in lay.names if n != "mhat"]  # M^ is a parameter here (mass fixed)
    return lay, names


def state_names(static: P.Static) -> tuple:
    """The rows of A (and of Linearised.states) for a configuration."""
    return tuple(_rows(analysis_static(static))[1])


def linearise(static: P.Static, p: P.Params) -> Linearised:
    """(A, B, C, D) at each lane's operating point; p's leaves are (lanes,) arrays."""
    static = analysis_static(static)
    lay, names = _rows(static)
    cont = np.array([n not in HELD for n in names])
    sampled = static.sampled
    p = P.set_path(p, "disturbance.harmonic.on", jnp.zeros_like(p.disturbance.harmonic.on))
    p = model.prepare(static, p)
    A, B, C, D, x, cmd, res, J_U = (np.asarray(a) for a in _compiled(static)(p))
    A = np.where(cont[None, :, None], A, 0.0)  # held rows do not move between samples
    f_max = np.broadcast_to(np.asarray(p.actuator.f_max, float), cmd.shape)
    status = np.where(~np.isfinite(res) | (res > 1e-6 * (1 + np.abs(x).max(-1))), "no_equilibrium",
                      np.where(np.abs(cmd) >= f_max, "saturated", "ok")).astype(object)
    M = Ts = None
    if sampled:
        from scipy.linalg import expm

        Ts = np.broadcast_to(np.asarray(p.afc.Ts, float), cmd.shape)
        Phi = expm(A * Ts[:, None, None])
        M = np.einsum("nij,njk->nik", J_U, Phi)  # flow over one period, then the update at its end
    return Linearised(static, tuple(names), A, B, C, D, x, status, M, Ts)


def lane_jacobians(static: P.Static, solve=jnp.linalg.solve):
    """one(q) -> (A, B, C, D, x, cmd, res, J_U) for one lane of Prepared params q: the operating
    point by Newton's method, and jax.jacfwd of the vector field there. Pure JAX; `solve` is the
    Newton step's linear solver (lqi.solve_small where no LAPACK call may appear: the differentiable
    spectral path of afcjax.analysis.spectral)."""
    lay, names = _rows(static)
    idx = np.array([lay.row(n) for n in names])
    cont = np.array([n not in HELD for n in names])
    free = np.flatnonzero([n not in INPUT_INTEGRALS for n in names])
    f_u = model.vector_field_inputs(static)
    sampled = static.sampled
    update = model.sample_update(static) if sampled else None

    def full(x, q):
        y = model.initial_state(q, jnp.float64, static)
        return y.at[idx].set(x)

    def u0(q):
        return jnp.stack([jnp.zeros_like(q.vehicle.ms0), q.disturbance.constant.on * q.disturbance.constant.force])

    def residual(x, q):
        y = full(x, q)
        r = f_u(T_OP, y, tuple(u0(q)), q)[idx]
        if sampled:  # the held rows: a fixed point of the update map
            r = jnp.where(cont, r, update(T_OP, y, q)[idx] - y[idx])
        return r

    def one(q):
        x = jnp.zeros(len(names))
        for _ in range(NEWTON_STEPS):
            J = jax.jacfwd(residual)(x, q)[free][:, free]
            x = x.at[free].add(-solve(J, residual(x, q)[free]))
        y = full(x, q)
        u = tuple(u0(q))

        def f_x(x, u):
            return f_u(T_OP, full(x, q), u, q)[idx]

        def g(x, u):
            yy = full(x, q)
            st = model.with_road(model.layout(static).view(yy), lambda: u[0])
            fa, _, _, _ = model.actuator(static, q, u[1], st, None)
            a_s = f_u(T_OP, yy, u, q)[model.VS]
            return jnp.stack([yy[model.ZS], a_s, yy[model.ZS] - yy[model.ZU], q.vehicle.kt * (yy[model.ZU] - u[0]), fa])

        uu = jnp.stack(u)
        A = jax.jacfwd(f_x)(x, u)
        B = jax.jacfwd(lambda v: f_x(x, tuple(v)))(uu)
        C = jax.jacfwd(g)(x, u)
        D = jax.jacfwd(lambda v: g(x, tuple(v)))(uu)
        st = model.with_road(model.layout(static).view(y), lambda: u[0])
        _, _, cmd, _ = model.actuator(static, q, u[1], st, None)
        res = jnp.max(jnp.abs(residual(x, q)))
        J_U = jax.jacfwd(lambda z: update(T_OP, full(z, q), q)[idx])(x) if sampled else jnp.zeros((len(names),) * 2)
        return A, B, C, D, x, cmd, res, J_U

    return one


@functools.lru_cache(maxsize=32)
def _compiled(static: P.Static):
    """jit(vmap(per-lane operating point and Jacobians)) for one configuration, compiled once."""
    return core.jit(jax.vmap(lane_jacobians(static)))


def participation(V) -> np.ndarray:
    """|v_ki w_ik|: each state's share in each mode (scale-free), (n, k states, k modes)."""
    W = np.linalg.inv(V)
    return np.abs(V * np.swapaxes(W, -1, -2))


ROUNDING = 64 * np.finfo(float).eps  # relative to ||A||_F: eig's backward error is a few eps ||A||


def modes(lin: Linearised) -> dict:
    """Per lane and mode: eigenvalue (continuous-time equivalent for `sampled`), natural frequency
    (Hz), damping ratio, label (the state group with the largest participation) and, for `sampled`,
    the discrete eigenvalue."""
    sampled = lin.M is not None
    mat = lin.M if sampled else lin.A
    keep = [i for i, n in enumerate(lin.states) if (sampled or n not in HELD) and n not in INPUT_INTEGRALS]
    mat = mat[:, keep][:, :, keep]
    names = [lin.states[i] for i in keep]
    ok = np.all(np.isfinite(mat), axis=(1, 2))
    mu, V = np.linalg.eig(np.where(ok[:, None, None], mat, 0.0))
    s = np.log(mu.astype(complex)) / lin.Ts[:, None] if sampled else mu
    if not sampled:  # a real part within the eigensolver's rounding (~eps ||A||) is 0: an undamped mode, not unstable
        tol = ROUNDING * np.linalg.norm(np.where(ok[:, None, None], mat, 0.0), axis=(1, 2))[:, None]
        s = np.where(np.abs(s.real) <= tol, 1j * s.imag + 0.0, s)  # + 0.0: no -0.0
    part = participation(V)
    groups = sorted(set(GROUPS[n] for n in names))
    share = np.stack([part[:, [i for i, n in enumerate(names) if GROUPS[n] == g], :].sum(1) for g in groups], 1)
    label = np.asarray(groups, object)[np.argmax(share, 1)]
    wn = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(wn > 0, -s.real / wn, np.nan) + 0.0
    bad = ~ok[:, None]
    return dict(eig=np.where(bad, np.nan, s), freq_hz=np.where(bad, np.nan, wn / (2 * np.pi)),
                damping=np.where(bad, np.nan, zeta), label=label, wheel_share=share[:, groups.index("wheel hop")],
                discrete=np.where(bad, np.nan, mu) if sampled else None)


def metrics(lin: Linearised) -> dict:
    """LINEAR_METRICS per lane (NaN where a metric does not apply or the point is not ok)."""
    m = modes(lin)
    s, zeta = m["eig"], m["damping"]
    cplx = np.abs(s.imag) > 1e-9 * np.maximum(np.abs(s), 1e-300)
    with np.errstate(invalid="ignore"):
        min_damp = np.where(cplx.any(1), np.nanmin(np.where(cplx, zeta, np.inf), 1), np.nan)
    wheel = np.argmax(np.where(cplx & (s.imag > 0), m["wheel_share"], -1.0), 1)
    has_wheel = (cplx & (s.imag > 0)).any(1)
    out = dict(max_real_pole=np.nanmax(s.real, 1), min_damping=min_damp,
               wheel_hop_damping=np.where(has_wheel, np.take_along_axis(zeta, wheel[:, None], 1)[:, 0], np.nan),
               spectral_radius=np.full(len(s), np.nan), growth_rate=np.full(len(s), np.nan))
    if lin.M is not None:
        rho = np.max(np.abs(m["discrete"]), 1)
        out.update(spectral_radius=rho, growth_rate=np.log(rho) / lin.Ts)
    ok = lin.status == "ok"
    return {k: np.where(ok, v, np.nan) for k, v in out.items()}


def frequency_response(lin: Linearised, freqs_hz) -> np.ndarray:
    """H (n, n_f, outputs, inputs), complex: C (j w I - A)^-1 B + D. NaN for `sampled`."""
    f = np.asarray(freqs_hz, float)
    n, k = lin.A.shape[:2]
    if lin.M is not None:
        return np.full((n, f.size, len(OUTPUTS), len(INPUTS)), np.nan + 0j)
    jw = 2j * np.pi * f[None, :, None, None] * np.eye(k)
    X = np.linalg.solve(jw - lin.A[:, None], np.broadcast_to(lin.B[:, None], (n, f.size) + lin.B.shape[1:]))
    return np.einsum("noi,nfij->nfoj", lin.C, X) + lin.D[:, None]


def to_control(lin: Linearised, lane: int = 0):
    """A python-control StateSpace of one lane (continuous loops): inputs INPUTS, outputs OUTPUTS."""
    import control

    if lin.M is not None:
        raise ValueError("the sampled loop is a discrete-time map; use Linearised.M (one period) instead")
    return control.ss(lin.A[lane], lin.B[lane], lin.C[lane], lin.D[lane], states=list(lin.states),
                      inputs=list(INPUTS), outputs=list(OUTPUTS))


def analyse(controller: str = "afc", *, loop: str = "filtered", mass: str = "ilc", outer: str = "pd",
            overrides: dict | None = None) -> tuple[Linearised, dict]:
    """(Linearised, metrics) for a batch given by dotted-path overrides, like simulate()."""
    static, p, _ = core.configure(P.Static(controller, loop, mass, outer=outer), overrides)
    lin = linearise(static, p)
    return lin, metrics(lin)
