"""Spectral ride metrics (docs/MODEL.md 9.1): the invariant points of Hedrick and Butsuen on
every continuous loop, the `rational` road's Lyapunov variances against a closed loop written out
by hand and solved by scipy, the `band` quadrature against scipy's adaptive quadrature of the same
hand-written loop and against itself on a finer grid, `rational` against `band` at their measured
gaps, the statuses of loops with no stationary variance, and the gradient of the rational
metrics against central differences.

Every batch has the 4 lanes of BASE (payload 0 and 300 kg x 10 and 30 m/s), so each loop's
linearisation and rational program compile once (tests/test_envelope.py uses the same batches)."""
import functools
import math

import envelope_reference as ER
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sla

from afcjax.simulation import core
from afcjax import linear
from afcjax.physics import model, params as P
from afcjax.analysis import spectral

BASE = {"vehicle.payload": np.array([0.0, 300.0, 0.0, 300.0]), "disturbance.road.speed": np.array([10.0, 10.0, 30.0, 30.0])}
LOOPS = {  # every continuous loop; non-AFC controllers ignore the mass law, AFC's M^ is fixed (a linear loop)
    "passive": dict(controller="passive", mass="fixed"),
    "pd": dict(controller="pd", mass="fixed"),
    "pid": dict(controller="pid", mass="fixed"),
    "lqi": dict(controller="lqi", mass="fixed"),
    "hook": dict(controller="hook", mass="fixed"),
    "afc": dict(controller="afc", mass="fixed"),
    "afc_hook": dict(controller="afc", mass="fixed", outer="hook"),
    "afc_lqi": dict(controller="afc", mass="fixed", outer="lqi"),
    "afc_pid": dict(controller="afc", mass="fixed", outer="pid"),
}
METRICS = ["spectral_accel_rms", "spectral_aw", "spectral_tyre_load_rms", "spectral_travel_rms", "spectral_force_rms"]
V = P.Vehicle()


@functools.lru_cache(maxsize=None)
def _linear(case):
    return linear.analyse(**LOOPS[case], overrides=BASE)[0]


@functools.lru_cache(maxsize=None)
def _spectral(case, road, extra=()):
    """spectral.analyse on BASE (plus extra: ((path, 4 values), ...)) for one loop and road model."""
    return spectral.analyse(**LOOPS[case], overrides={**BASE, **{k: list(v) for k, v in extra}}, road=road)


# ---- invariant points --------------------------------------------------------------------------

@pytest.mark.parametrize("case", list(LOOPS))
def test_invariant_points(case):
    """From m_s z_s'' + m_u z_u'' = k_t (z_r - z_u) (the controller's force is internal): at
    omega_1 = sqrt(k_t / m_u) |z_s'' / z_r| = k_t / m_s, at omega_2 = sqrt(k_t / (m_s + m_u))
    |(z_s - z_u) / z_r| = (m_s + m_u) / m_s, with m_s = m_s0 + payload, whatever the controller.
    Away from them (0.9 and 1.1 times) the same ratios miss on every loop and lane (measured: by
    5.5e-4 at least, passive at 300 kg and 0.9 omega_2; 0.4% to 70% elsewhere), so this is not a
    comparison that any transfer function passes."""
    lin = _linear(case)
    assert (lin.status == "ok").all()
    ms = V.ms0 + BASE["vehicle.payload"]
    acc, trav = linear.OUTPUTS.index("accel"), linear.OUTPUTS.index("travel")
    zr = linear.INPUTS.index("zr")
    lanes = np.arange(len(ms))
    for scale, close in ((1.0, True), (0.9, False), (1.1, False)):
        w1 = scale * math.sqrt(V.kt / V.mu)
        w2 = scale * np.sqrt(V.kt / (ms + V.mu))  # one per lane
        H1 = linear.frequency_response(lin, [w1 / (2 * math.pi)])[:, 0, acc, zr]
        H2 = linear.frequency_response(lin, w2 / (2 * math.pi))[lanes, lanes, trav, zr]
        e1 = np.abs(np.abs(H1) / (V.kt / ms) - 1)
        e2 = np.abs(np.abs(H2) / ((ms + V.mu) / ms) - 1)
        if close:
            # measured worst over every loop and lane: 1.4e-14 (omega_1, AFC around LQI), 3.2e-15 (omega_2)
            assert e1.max() < 1e-12 and e2.max() < 1e-12, (e1, e2)
        else:
            assert e1.min() > 1e-4 and e2.min() > 1e-4, (scale, e1, e2)


# ---- rational road: an independent closed loop -------------------------------------------------

def _hand_loop(controller, payload, speed, c_gnd=0.0):
    """(A, g, W, rows, F_st) of MODEL.md's quarter car with PD, hook or no force, states
    (z_s, z_s', z_u, z_u', r1, r2), the rational road r1' = r2, r2' = -w_c^2 r1 - sqrt(2) w_c r2 + xi,
    z_r = r2, E[xi xi] = W delta: m_s z_s'' = k_s (z_u - z_s) + c (z_u' - z_s') + F_a,
    m_u z_u'' = k_t (z_r - z_u) - k_s (z_u - z_s) - c (z_u' - z_s') - F_a, F_a = k_a (k_p (r - z_s) - k_d z_s')
    (PD) or k_a k_p (r - z_s) - c_sky z_s' + c_gnd z_u' (hook): r is constant, so it adds no variance."""
    g = P.Gains()
    ms, mu, ks, c, kt = V.ms0 + payload, V.mu, V.ks, V.c, V.kt
    fa = {"passive": np.zeros(6),  # F_a as a row on the state
          "pd": np.array([-g.ka * g.kp, -g.ka * g.kd, 0, 0, 0, 0]),
          "hook": np.array([-g.ka * g.kp, -g.c_sky, 0, c_gnd, 0, 0])}[controller]
    spring = np.array([-ks, -c, ks, c, 0, 0])  # k_s (z_u - z_s) + c (z_u' - z_s')
    accel = (spring + fa) / ms
    wheel = (np.array([0, 0, -kt, 0, 0, kt]) - spring - fa) / mu
    wc = 2 * math.pi * 0.0123 * speed
    A = np.array([[0, 1, 0, 0, 0, 0], accel, [0, 0, 0, 1, 0, 0], wheel,
                  [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, -wc**2, -math.sqrt(2) * wc]], float)
    W = 2 * math.pi**2 * 0.1**2 * P.Road().gd0 * speed
    f_st = (V.ms0 + payload + mu) * V.g + P.Constant().force
    rows = {"accel": accel, "travel": np.array([1.0, 0, -1, 0, 0, 0]),
            "tyre_load": np.array([0, 0, kt, 0, 0, -kt]) / f_st, "force": fa}
    return A, np.eye(6)[5], W, rows


def _hand_rational(controller, payload, speed, c_gnd=0.0):
    """RMS values from scipy's Lyapunov solve, a_w with the reference's Wk (scipy tf2ss biquads)."""
    A, g, W, rows = _hand_loop(controller, payload, speed, c_gnd)
    Aw, Bw, Cw, _ = ER.wk_state_space()
    n = Aw.shape[0]
    Aa = np.block([[A, np.zeros((6, n))], [Bw @ rows["accel"][None, :], Aw]])  # Wk driven by z_s''
    ga = np.concatenate([g, np.zeros(n)])
    X = sla.solve_continuous_lyapunov(Aa, -W * np.outer(ga, ga))
    out = {f"spectral_{k}_rms": math.sqrt(r @ X[:6, :6] @ r) for k, r in rows.items()}
    out["spectral_aw"] = math.sqrt((Cw @ X[6:, 6:] @ Cw.T).item())
    return out


HAND = [("passive", ()), ("pd", ()), ("hook", ()), ("hook", (("gains.c_gnd", (-800.0, 1500.0, 800.0, -1500.0)),))]


@pytest.mark.parametrize("case,extra", HAND)
def test_rational_matches_a_hand_written_loop(case, extra):
    f = _spectral(case, "rational", extra)
    assert (f.status == "ok").all()
    c_gnd = dict(extra).get("gains.c_gnd", (0.0,) * 4)
    worst = 0.0
    for i in range(4):
        ref = _hand_rational(case, BASE["vehicle.payload"][i], BASE["disturbance.road.speed"][i], c_gnd[i])
        for k in METRICS:
            if case == "passive" and k == "spectral_force_rms":
                assert f[k][i] == 0.0
                continue
            worst = max(worst, abs(f[k][i] / ref[k] - 1))
    # measured: 2.3e-13 (passive), 8.7e-14 (PD), 7.9e-14 (hook), 2.2e-13 (hook with c_gnd)
    assert worst < 1e-11, worst


# ---- band road: against scipy quadrature and a finer grid --------------------------------------

def _hand_band(controller, payload, speed, output):
    """int over the ISO band of |H(j 2 pi v n)|^2 G_d(n) dn for the hand-written loop without
    road states (the road height an input), by scipy's adaptive quad in ln n."""
    A, _, _, rows = _hand_loop(controller, payload, speed)
    Ap, b = A[:4, :4], A[:4, 5]  # z_r enters through column r2
    c, d = rows[output][:4], rows[output][5]
    gd0 = P.Road().gd0

    def integrand(ln_n):
        n = math.exp(ln_n)
        h = c @ np.linalg.solve(2j * math.pi * speed * n * np.eye(4) - Ap, b) + d
        return abs(h) ** 2 * gd0 * (n / 0.1) ** -2 * n

    lo, hi = math.log(2.83 / 256), math.log(2.83)
    val, _ = si.quad(integrand, lo, hi, epsabs=0, epsrel=1e-12, limit=400, points=np.linspace(lo, hi, 12)[1:-1])
    return val


@pytest.mark.parametrize("case", ["passive", "pd"])
def test_band_matches_scipy_quadrature(case):
    f = _spectral(case, "band")
    worst = 0.0
    for i in range(4):
        m, v = BASE["vehicle.payload"][i], BASE["disturbance.road.speed"][i]
        for out in ("accel", "travel", "tyre_load"):
            k = f"spectral_{out}_rms"
            ref = math.sqrt(_hand_band(case, m, v, out))
            worst = max(worst, abs(f[k][i] / ref - 1))
    # measured: 2.7e-13 (passive), 2.6e-13 (PD)
    assert worst < 1e-11, worst


@pytest.mark.parametrize("case", list(LOOPS))
def test_band_has_converged(case):
    lin = _linear(case)
    p, _ = core.batch_params(BASE)
    coarse = spectral.band_variances(lin, p.disturbance.road, spectral.BAND_POINTS)
    # half the step; the count must stay odd (band_variances refuses an even one, which would break
    # Simpson's weights at the last node: 1e-5 to 1e-3 errors, measured)
    fine = spectral.band_variances(lin, p.disturbance.road, 2 * (spectral.BAND_POINTS - 1) + 1)
    for k in spectral.OUTPUTS:
        if case == "passive" and k == "force":
            continue
        err = np.max(np.abs(coarse[k] / fine[k] - 1))
        # MODEL.md asks for 1e-4; measured worst over all loops and outputs 3.6e-12 (AFC around
        # hook), 1.2e-12 or less elsewhere: Simpson in ln n has converged to rounding
        assert err < 1e-10, (k, err)


# ---- rational against band ---------------------------------------------------------------------

# max |rational / band - 1| over BASE's lanes, measured per loop: (accel, aw, tyre load, travel);
# the test allows 1.25 x that + 1e-4.
# Tyre load: 6-7% at 10 m/s, where the band's top, 2.83 cycles/m, is 28 Hz and the tyre load
# -k_t z_r above the wheel hop still has power there (a 1e-4 to 50 cycles/m band brings passive's
# gap to 0.3%); 1.6-2% at 30 m/s. Travel: 1.55% for passive at 300 kg and 30 m/s (its 0.9 Hz body
# mode is 2.4x the rational road's 0.37 Hz cut-on), 7.9% (PID) and 7.4% (LQI): the height-holding
# loops' travel sees the low end. MODEL.md 9.1 quotes 0.5% for passive travel: that holds at 10 m/s
# (0.06%) but not at 30 m/s.
GAPS = {
    "passive": (0.0043, 0.00064, 0.067, 0.015),
    "pd": (0.0043, 0.00063, 0.065, 0.0039),
    "pid": (0.0043, 0.00062, 0.065, 0.080),
    "lqi": (0.0039, 0.00052, 0.065, 0.074),
    "hook": (0.0044, 0.00062, 0.064, 0.0020),
    "afc": (0.0034, 0.00039, 0.016, 0.00077),
    "afc_hook": (0.0030, 0.00035, 0.015, 0.00065),
    "afc_lqi": (0.0040, 0.00048, 0.020, 0.041),
    "afc_pid": (0.0034, 0.00040, 0.017, 0.0016),
}


@pytest.mark.parametrize("case", list(LOOPS))
def test_rational_against_band_at_the_measured_gaps(case):
    band, rational = _spectral(case, "band"), _spectral(case, "rational")
    assert (band.status == "ok").all() and (rational.status == "ok").all()
    for k, gap in zip(METRICS[:4], GAPS[case]):
        err = np.max(np.abs(rational[k] / band[k] - 1))
        assert err < 1.25 * gap + 1e-4, (k, err, gap)
    assert np.max(np.abs(rational.spectral_accel_rms / band.spectral_accel_rms - 1)) < 0.005  # MODEL.md: 0.5%


# ---- loops with no stationary variance ---------------------------------------------------------

@pytest.mark.parametrize("road", spectral.ROAD_MODELS)
def test_loops_without_a_stationary_variance(road):
    kp = (("gains.kp", (0.0, 0.3, 0.0, 0.3)),)  # AFC around PD with K_p = 0: an exact zero pole
    f = _spectral("afc", road, kp)
    assert list(f.status) == ["marginal", "ok", "marginal", "ok"]
    assert f.loc[[0, 2], METRICS].isna().all().all() and f.loc[[1, 3], METRICS].notna().all().all()
    np.testing.assert_allclose(f.loc[[1, 3], METRICS], _spectral("afc", road).loc[[1, 3], METRICS], rtol=1e-12)
    f = _spectral("pd", road, (("gains.kp", (-1.0, 0.3, -2.0, 0.3)),))  # k_a k_p < -k_s: a static divergence
    assert list(f.status) == ["unstable", "ok", "unstable", "ok"]
    assert f.loc[[0, 2], METRICS].isna().all().all()
    for loop, status in (("ideal", "marginal"), ("sampled", "sampled_loop")):  # undamped wheel hop; no transfer function
        f = spectral.analyse("afc", loop=loop, mass="fixed", overrides=BASE, road=road)
        assert (f.status == status).all(), (loop, list(f.status))
        assert f[METRICS].isna().all().all()
    with pytest.raises(ValueError, match="kp > 0"):  # MODEL.md 9.3: AFC around hook without K_p is refused
        spectral.analyse("afc", mass="fixed", outer="hook", overrides={**BASE, "gains.kp": [0.0, 0.3, 0.3, 0.3]}, road=road)


# ---- gradient ----------------------------------------------------------------------------------

GRAD_PATHS = ("gains.kd", "gains.kp")
GRAD_STEP = 1e-4  # relative central-difference step


def test_rational_gradient_matches_central_differences():
    """jax.jacrev of PD's rational variances through spectral.rational_lane (operating point,
    Jacobians, Lyapunov solve with its implicit derivative) on one lane, against central
    differences of spectral.analyse's rational metrics (the same 4-lane batch shape as above)."""
    static = P.Static("pd", "filtered", "fixed", outer="pd")
    p, _ = core.batch_params({})
    static = core.finalize_static(static, p)
    one = spectral.rational_lane(static)
    base = jax.tree_util.tree_map(lambda x: jnp.asarray(x[0]), p)
    keys = ("accel", "aw", "tyre_load", "travel")

    def variances(theta):
        q = base
        for path, x in zip(GRAD_PATHS, theta):
            q = P.set_path(q, path, x)
        var, _ = one(model.prepare(linear.analysis_static(static), q))
        return jnp.stack([var[k] for k in keys])

    theta = np.array([P.get_path(P.Params(), path) for path in GRAD_PATHS], float)
    J = np.asarray(jax.jit(jax.jacrev(variances))(jnp.asarray(theta)))
    assert np.all(np.isfinite(J)) and np.all(np.abs(J) > 0)

    h = GRAD_STEP * theta
    # lanes: kd + h, kd - h, kp + h, kp - h (0 kg, 20 m/s: the defaults, as `base`)
    lanes = {path: np.array([theta[i] + (k // 2 == i) * (1 - 2 * (k % 2)) * h[i] for k in range(4)])
             for i, path in enumerate(GRAD_PATHS)}
    over = {"vehicle.payload": np.zeros(4), "disturbance.road.speed": np.full(4, 20.0), **lanes}
    f = spectral.analyse(**LOOPS["pd"], overrides=over, road="rational")
    ms = np.stack([f["spectral_accel_rms"], f["spectral_aw"], f["spectral_tyre_load_rms"], f["spectral_travel_rms"]], 1) ** 2
    fd = np.stack([(ms[0] - ms[1]) / (2 * h[0]), (ms[2] - ms[3]) / (2 * h[1])], 1)  # (outputs, gains)
    err = np.abs(J - fd) / np.abs(J).max(1, keepdims=True)
    # measured: 1.2e-8 worst (travel / kp), 5e-9 typical; the step's truncation error, h^2 = 1e-8
    assert err.max() < 1e-6, err


def test_band_refuses_an_even_node_count():
    lin, _ = linear.analyse("pd")
    p, _ = core.batch_params({})
    with pytest.raises(ValueError, match="odd number of nodes"):
        spectral.band_variances(lin, p.disturbance.road, 4098)


def test_rational_and_envelope_solves_call_no_lapack():
    """MODEL.md 9.1: pure jnp (a sharded LAPACK call deadlocked, lqi.solve_small): the rational
    metrics' program and the envelope point (the dual's body) contain no custom call."""
    from afcjax import envelope

    p, _ = core.batch_params({"vehicle.payload": [0.0, 300.0]})
    static = core.finalize_static(P.Static("pd"), p)
    q = model.prepare(linear.analysis_static(static), spectral._lanes(p, 2))
    assert "custom_call" not in spectral._rational_compiled(static).lower(q).as_text()
    one = jax.tree_util.tree_map(lambda x: x[0], q)
    text = jax.jit(lambda r: envelope.point(one, r[0], r[1], True)["J"]).lower(jnp.ones(2)).as_text()
    assert "custom_call" not in text
