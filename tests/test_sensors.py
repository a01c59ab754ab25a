"""Sensor errors and actuator limits in the loop (docs/MODEL.md 8.3): zero errors change nothing,
a bias shifts the estimate by exactly -M^ b_a and the steady error by M^ b_a / (K_a K_p), the noise
has its RMS and band and is the same per seed whatever the batch, the one-sample delay and the
slew limit do what they say, against the independent reference where it applies."""
import jax.numpy as jnp
import numpy as np
import pytest
import reference

import afcjax
from afcjax.simulation import core
from afcjax.physics import model, params as P, sensors

QUIET = {"disturbance.harmonic.on": 0.0, "disturbance.road.height": 0.0}


def _run(static, over):
    p, _ = core.batch_params(over)
    static = core.finalize_static(static, p)
    return core.to_frame(core.compiled(static)(p), static), static


@pytest.mark.parametrize("loop", ["filtered", "sampled"])
def test_zero_sensor_errors_change_nothing(loop):
    """The sensor branch compiled in with every error 0 against the program without it."""
    over = {"vehicle.payload": [0.0, 150.0, 300.0]}
    base, s0 = _run(P.Static("afc", loop, t_end=6.0), over)
    with_sensors, s1 = _run(P.Static("afc", loop, t_end=6.0).with_branches(sensors=True, noise=sensors.CHANNELS), over)
    assert s0.branches.sensors is False and s1.branches.sensors is True
    assert base.status.tolist() == with_sensors.status.tolist() == ["ok"] * 3
    assert base.steps.tolist() == with_sensors.steps.tolist()
    for k in afcjax.simulation.metrics.METRICS:
        if k in base and base[k].notna().all():
            np.testing.assert_allclose(with_sensors[k], base[k], rtol=1e-12, atol=1e-15, err_msg=k)


def test_accelerometer_bias_shifts_the_raw_estimate_by_minus_mhat_ba():
    static = P.Static("afc", "filtered", ride=False).with_branches(
        sensors=True, lag=False, saturation=False, stops=False, unilateral=False, slew=False, delay=False)
    lay = model.layout(static)
    f = model.vector_field(static)
    rng = np.random.default_rng(3)
    y = jnp.asarray(rng.normal(size=lay.n_state) * 0.01).at[lay.row("mhat")].set(310.0).at[lay.row("q")].set(800.0)
    dq = {}
    for b in (0.0, 0.7):
        p = P.with_overrides(P.Params(), {"sensors.accel_bias": b})
        dq[b] = f(1.3, y, p)[lay.row("q")]
    shift = (dq[0.7] - dq[0.0]) * P.AFC.tau_f  # dq = (F_m - M^ a_m - q) / tau_f
    assert float(shift) == pytest.approx(-310.0 * 0.7, rel=1e-12)


def test_fixed_mass_steady_error_under_a_bias():
    """q -> F_a - M^ b_a at rest, so K_a K_p e = M^ b_a (MODEL.md 8.3); a scale error changes nothing at rest."""
    b = np.array([-0.5, 0.5])
    over = {**QUIET, "sensors.accel_bias": b, "sensors.accel_scale": 0.1, "solver.rtol": 1e-9, "solver.atol": 1e-12}
    m = afcjax.simulate("afc", mass="fixed", overrides=over).metrics
    g = P.Gains()
    want = 290.0 * b / (g.ka * g.kp)  # e = r - z_s
    np.testing.assert_allclose(0.04 - m.zs_final, want, rtol=1e-6)


def test_noise_has_its_rms_and_band():
    s = P.Sensors(accel_noise=0.2, force_noise=30.0, bandwidth=50.0, seed=11.0)
    c = sensors.coefficients(s, jnp.float64)
    t = np.arange(0, 200.0, 1e-3)
    n = sensors.continuous(c, jnp.asarray(t))
    for name, rms in (("accel", 0.2), ("force", 30.0), ("position", 0.0)):
        x = np.asarray(n[name])
        assert np.sqrt(np.mean(x**2)) == pytest.approx(rms, rel=0.02, abs=1e-15), name
    spec = np.abs(np.fft.rfft(np.asarray(n["accel"]) * np.hanning(len(t)))) ** 2  # Hann: little leakage
    f = np.fft.rfftfreq(len(t), 1e-3)
    assert spec[f > 50.1].sum() < 1e-8 * spec.sum()  # nothing above the bandwidth
    assert spec[(f > 25) & (f <= 50)].sum() == pytest.approx(0.5 * spec.sum(), rel=0.1)  # flat in its band
    draws = sensors.sampled(s, jnp.arange(20000.0))
    assert np.std(np.asarray(draws["accel"])) == pytest.approx(0.2, rel=0.03)


@pytest.mark.parametrize("loop", ["filtered", "sampled"])
def test_noise_is_the_same_per_seed_whatever_the_batch(loop):
    over = {"sensors.accel_noise": 0.3, "sensors.force_noise": 20.0, "sensors.position_noise": 1e-4}
    batch = afcjax.simulate("afc", loop=loop, t_end=4.0, overrides={**over, "sensors.seed": [5.0, 9.0, 12.0]}).metrics
    alone = afcjax.simulate("afc", loop=loop, t_end=4.0, overrides={**over, "sensors.seed": [9.0, 9.0]}).metrics
    assert batch.steps[1] == alone.steps[0]
    for k in ("e_rms", "e_max_after_2s", "fa_peak", "accel_rms"):
        assert batch[k][1] == pytest.approx(alone[k][0], rel=1e-12), k
    assert batch.e_rms[0] != batch.e_rms[1]  # another seed, another realisation


def test_bias_and_scale_match_the_reference():
    """The filtered loop with accelerometer and force-sensor errors, against tests/reference.py."""
    over = {"sensors.accel_bias": 0.3, "sensors.accel_scale": -0.05, "sensors.force_bias": 40.0,
            "sensors.force_scale": 0.03, "solver.rtol": 1e-9, "solver.atol": 1e-12}
    r = afcjax.simulate("afc", t_end=8.0, overrides=over, trajectory_dt=0.01)
    ref = reference.solve("afc", t_end=8.0, t_eval=r.t, ba=0.3, ka_s=-0.05, bf=40.0, kf_s=0.03)
    assert np.max(np.abs(r.traj["zs"][0] - ref)) < 1e-9


def test_one_sample_delay_matches_the_reference():
    over = {"afc.delay": 1.0, "afc.Ts": 0.002, "solver.rtol": 1e-9, "solver.atol": 1e-12}
    r = afcjax.simulate("afc", loop="sampled", mass="fixed", t_end=6.0, overrides=over, trajectory_dt=0.01)
    ref = reference.solve("afc", "sampled", "fixed", t_end=6.0, t_eval=r.t, Ts=0.002, cdelay=True)
    assert r.metrics.status[0] == "ok"
    assert np.max(np.abs(r.traj["zs"][0] - ref)) < 1e-9
    undelayed = afcjax.simulate("afc", loop="sampled", mass="fixed", t_end=6.0, trajectory_dt=0.01,
                                overrides={**over, "afc.delay": 0.0})
    assert np.max(np.abs(undelayed.traj["zs"][0] - ref)) > 1e-6  # the delay is visible


def test_slew_rate_limit_binds():
    over = {"actuator.tau": 0.005, "actuator.slew": [1e5, np.inf]}
    r = afcjax.simulate("afc", t_end=3.0, overrides=over, trajectory_dt=1e-3)
    rate = np.abs(np.diff(r.traj["fa"], axis=1)) / 1e-3
    assert rate[0].max() <= 1e5 * (1 + 1e-3)  # 2e-4 over measured: the dense output across the kink of the clip
    assert rate[1].max() > 2e5  # without the limit the lag alone moves faster
