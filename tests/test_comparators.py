"""The comparators (docs/MODEL.md 8.4): PID's integral action and anti-windup, the LQI gain
against scipy, its derivative, and the closed loop it gives in afcjax's own vector field."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference

import afcjax
from afcjax.simulation import core, metrics
from afcjax.physics import lqi, model, params as P

FLAT = {"disturbance.harmonic.on": 0.0, "disturbance.road.height": 0.0}
WEIGHTS = [(1e4, 100.0, 100.0, 1.0, 1e5), (1e2, 1.0, 0.0, 0.0, 1.0), (1e6, 1e4, 1e3, 10.0, 1e8), (3e5, 5.0, 0.0, 2e3, 1e3)]


def test_pid_removes_the_steady_error_that_pd_keeps():
    """Constant 3500 N: PD settles at the static error of MODEL.md's equilibrium; PID's decays to 0."""
    over = {**FLAT, "solver.rtol": 1e-9, "solver.atol": 1e-12}
    pd = afcjax.simulate("pd", t_end=40.0, overrides=over).metrics.iloc[0]
    pid = afcjax.simulate("pid", t_end=40.0, overrides=over).metrics.iloc[0]
    v, g, fc, r = P.Vehicle(), P.Gains(), 3500.0, 0.04
    # Equilibrium: k_t z_u = -F_c, k_s (z_s - z_u) = F_a - F_c, F_a = k_a k_p (r - z_s).
    zs = (g.ka * g.kp * r - fc * (1 + v.ks / v.kt)) / (v.ks + g.ka * g.kp)
    assert pd.e_ss == pytest.approx(r - zs, rel=1e-6)
    assert abs(pid.zs_final - r) < 1e-6 * abs(r - zs), pid.zs_final  # measured 2e-8 of PD's error


def _final_integral(f_max, antiwindup, t_end):
    """PID's int e at t_end, held at a constant force beyond the actuator's capacity F* > f_max."""
    static = P.Static("pid", t_end=t_end)
    p, _ = core.batch_params({**FLAT, "actuator.f_max": f_max, "gains.antiwindup": antiwindup})
    static = core.finalize_static(static, p)
    sol = jax.jit(lambda p: core.solve_one(static, p))(p)
    return float(sol.y[model.layout(static).row("integ"), 0])


def test_anti_windup_holds_the_integrator_under_saturation():
    # F* = (3500 N)(1 + ks/kt) + ks r = 4515 N: a 4 kN actuator saturates for good.
    with_aw = [_final_integral(4000.0, 1.0, t) for t in (10.0, 20.0)]
    without = [_final_integral(4000.0, 0.0, t) for t in (10.0, 20.0)]
    assert with_aw[1] == pytest.approx(with_aw[0], rel=1e-9)  # frozen once the clip holds
    assert without[1] - without[0] > 0.5 * 10.0 * 0.05  # the error (> 5 cm) keeps integrating


def test_anti_windup_recovers_faster():
    """A slow load swing that saturates the actuator each period: without anti-windup the wound-up
    integrator overshoots after every saturated spell."""
    over = {"disturbance.road.height": 0.0, "disturbance.constant.force": 1500.0,
            "disturbance.harmonic.amplitude": 3500.0, "disturbance.harmonic.freq": 0.05,
            "actuator.f_max": 3500.0, "gains.antiwindup": [1.0, 0.0]}
    m = afcjax.simulate("pid", t_end=40.0, overrides=over).metrics
    assert (m.status == "ok").all()
    assert m.e_rms[0] < 0.8 * m.e_rms[1], m.e_rms.tolist()


@pytest.mark.parametrize("q", WEIGHTS)
def test_lqi_gain_matches_scipy(q):
    p = P.Params(gains=P.Gains(q1=q[0], q2=q[1], q3=q[2], q4=q[3], q5=q[4]))
    k, ok = lqi.gain(p)
    ref = reference.lqi_gain(dict(reference.PAPER, Q=q))
    assert bool(ok)
    np.testing.assert_allclose(np.array(k), ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(ref)))


def test_lqi_closed_loop_poles_in_the_vector_field():
    """Linearise afcjax's own LQI vector field at rest: its eigenvalues are eig(A - B K) of the
    hand-written nominal plant (no payload, no disturbance)."""
    static = P.Static("lqi", ride=False).with_branches(
        saturation=False, lag=False, sensors=False, stops=False, unilateral=False, slew=False, delay=False)
    lay = model.layout(static)
    rows = [lay.row(n) for n in ("zs", "vs", "zu", "vu", "integ")]
    p = P.with_overrides(P.Params(), {**FLAT, "disturbance.constant.on": 0.0, "reference.height": 0.0})
    f = model.vector_field(static)
    y0 = model.initial_state(p, jnp.float64, static)
    J = jax.jacfwd(lambda y: f(1.0, y, p))(y0)[np.ix_(rows, rows)]
    pp = dict(reference.PAPER)
    K = reference.lqi_gain(pp)
    ms, mu, ks, c, kt = pp["ms0"], pp["mu"], pp["ks"], pp["c"], pp["kt"]
    A = np.array([[0, 1, 0, 0, 0], [-ks / ms, -c / ms, ks / ms, c / ms, 0], [0, 0, 0, 1, 0],
                  [ks / mu, c / mu, -(ks + kt) / mu, -c / mu, 0], [-1, 0, 0, 0, 0.0]])
    B = np.array([0, 1 / ms, 0, -1 / mu, 0.0])[:, None]
    want = np.sort_complex(np.linalg.eigvals(A - B @ K[None, :]))
    got = np.sort_complex(np.linalg.eigvals(np.asarray(J)))
    np.testing.assert_allclose(got, want, rtol=1e-9)


def test_lqi_gain_derivative_matches_central_differences():
    def k_of(logq):
        g = P.Gains(q1=jnp.exp(logq[0]), q2=jnp.exp(logq[1]), q5=jnp.exp(logq[2]))
        return jnp.stack(lqi.gain(P.Params(gains=g))[0])

    x = jnp.log(jnp.array([1e4, 100.0, 1e5]))
    jac = np.asarray(jax.jacfwd(k_of)(x))
    h = 1e-5
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        ref = []
        for s in (1, -1):
            q = np.exp(np.asarray(x) + s * d)
            ref.append(reference.lqi_gain(dict(reference.PAPER, Q=(q[0], q[1], 100.0, 1.0, q[2]))))
        fd = (ref[0] - ref[1]) / (2 * h)
        np.testing.assert_allclose(jac[:, i], fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))


def test_a_failed_riccati_solve_is_a_status():
    """Weights the solve cannot meet (a 1e300 ratio) fail as a row status, beside a good row."""
    m = afcjax.simulate("lqi", t_end=2.0, overrides={"gains.q1": [1e4, 1e300]}).metrics
    assert m.status.tolist() == ["ok", "riccati_failed"]
    assert np.isnan(m.e_rms[1]) and np.isfinite(m.e_rms[0])
    assert "riccati_failed" in metrics.STATUS_NAMES


def test_lqi_solve_calls_no_lapack():
    """Two CPU devices calling LAPACK at once (a sharded sweep) deadlocked: the solve is plain jnp."""
    p = P.Params(gains=P.Gains(q1=jnp.ones(4) * 1e4))
    text = jax.jit(lambda p: lqi.gain(p)).lower(p).as_text()
    assert "custom_call" not in text


HOOK_FLAT = {"solver.rtol": 1e-9, "solver.atol": 1e-12}


def test_hook_with_pd_damping_is_pd():
    """MODEL.md 9.3: c_sky = K_a K_d and c_gnd = 0 is PD's law, alone and under AFC, to 1e-12 of
    PD's own value of each metric (AFC's errors are ~100x smaller than PD's, so a relative test on
    them would measure rounding in a difference: e_ss differs by 1.2e-11 of its own tiny value)."""
    g = P.Gains()
    scale = afcjax.simulate("pd", overrides=HOOK_FLAT).metrics.iloc[0]
    for ctrl in ("pd", "afc"):
        pd = afcjax.simulate(ctrl, overrides=HOOK_FLAT).metrics.iloc[0]
        hook = afcjax.simulate("hook" if ctrl == "pd" else "afc", outer="hook" if ctrl == "afc" else "pd",
                               overrides={**HOOK_FLAT, "gains.c_sky": g.ka * g.kd, "gains.c_gnd": 0.0}).metrics.iloc[0]
        assert hook.steps == pd.steps
        for k in ("zs_max", "zs_min", "zs_final", "e_rms", "e_ss", "e_max_after_2s", "itae", "accel_rms", "fa_rms",
                  "fa_peak", "travel_max"):
            assert abs(hook[k] - pd[k]) <= 1e-12 * max(abs(pd[k]), abs(scale[k])), (ctrl, k, hook[k], pd[k])
        # sqrt(E[F^2] - E[F]^2) cancels ~3 digits: measured 2.1e-12 relative
        assert hook.tyre_load_rms == pytest.approx(pd.tyre_load_rms, rel=1e-11)


@pytest.mark.parametrize("c_sky,c_gnd", [(2500.0, 0.0), (1800.0, -600.0), (4000.0, 900.0)])
def test_hook_matches_the_reference_model(c_sky, c_gnd):
    """hook's groundhook term (absolute wheel velocity) against tests/reference.py's DOP853 solution."""
    r = afcjax.simulate("hook", overrides={**HOOK_FLAT, "gains.c_sky": c_sky, "gains.c_gnd": c_gnd}, trajectory_dt=0.01)
    _, grid = reference.run("hook", c_sky=c_sky, c_gnd=c_gnd)
    err = np.max(np.abs(r.traj["zs"][0] - grid["zs"][::10]))
    assert err < 1e-10, err  # measured below 1e-11 m


def test_afc_around_hook_needs_a_position_term():
    with pytest.raises(ValueError, match="AFC around hook needs gains.kp > 0"):
        afcjax.simulate("afc", outer="hook", overrides={"gains.kp": [0.3, 0.0]})
