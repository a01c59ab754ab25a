"""The public API: batching, compile-once, metrics and bad input."""
import numpy as np
import pytest

import afcjax
from afcjax.simulation import core as S


def test_batch_equals_loop_of_single_runs():
    payloads = [0.0, 150.0, 300.0]
    batch = afcjax.simulate("afc", overrides={"vehicle.payload": payloads}).metrics
    for i, m in enumerate(payloads):
        one = afcjax.simulate("afc", overrides={"vehicle.payload": m}).metrics.iloc[0]
        assert batch.steps[i] == one.steps
        for k in ("zs_min", "e_rms", "itae", "fa_peak", "mhat_final", "tyre_load_rms"):
            assert batch[k][i] == pytest.approx(one[k], rel=1e-10, abs=1e-15)


def test_second_call_with_new_values_does_not_recompile():
    afcjax.simulate("pd", overrides={"gains.kp": [0.3, 0.4]})
    before = S.TRACES["solve_batch"]
    afcjax.simulate("pd", overrides={"gains.kp": [0.5, 0.9], "vehicle.payload": [10.0, 20.0]})
    assert S.TRACES["solve_batch"] == before


def test_actuator_branches_left_out_only_when_no_scenario_needs_them():
    """Without lag or saturation in the batch those branches are not compiled; the pruned
    program must give what the full one gives, and a batch that needs them still gets them."""
    inf = float("inf")
    over = {"vehicle.payload": [0.0, 150.0, 300.0], "actuator.tau": [0.0, 0.01, 0.0], "actuator.f_max": [inf, inf, 2000.0]}
    mixed = afcjax.simulate("afc", t_end=3.0, overrides=over).metrics  # lag and saturation compiled in
    batch, _ = S.batch_params({"vehicle.payload": 0.0})
    pruned = S.finalize_static(afcjax.physics.params.Static("afc", t_end=3.0), batch)
    assert pruned.branches.lag is False and pruned.branches.saturation is False
    plain = afcjax.simulate("afc", t_end=3.0, overrides={"vehicle.payload": 0.0}).metrics.iloc[0]
    assert mixed.steps[0] == plain.steps
    for k in ("zs_min", "e_rms", "accel_peak", "fa_peak", "fa_rms", "mhat_final"):
        assert mixed[k][0] == pytest.approx(plain[k], rel=1e-10, abs=1e-15)
    # The live branches act: the lagged scenario differs from the same one without lag, and the
    # saturated one never exceeds its bound although the unsaturated force does.
    no_lag = afcjax.simulate("afc", t_end=3.0, overrides={"vehicle.payload": 150.0}).metrics.iloc[0]
    assert abs(mixed.e_rms[1] - no_lag.e_rms) > 1e-3 * no_lag.e_rms
    free = afcjax.simulate("afc", t_end=3.0, overrides={"vehicle.payload": 300.0}).metrics.iloc[0]
    assert free.fa_peak > 2000.0 >= mixed.fa_peak[2] * (1 - 1e-12)


def test_metrics_shape_and_nan_rules():
    df = afcjax.simulate("pd", overrides={"vehicle.payload": [0.0, 50.0]}).metrics
    ride = set(afcjax.simulation.metrics.RIDE_METRICS)
    assert len(df) == 2 and set(afcjax.simulation.metrics.METRICS) - ride <= set(df.columns)
    assert not ride & set(df.columns)  # the ride states and quadratures are compiled only on request
    assert df.mhat_final.isna().all() and (df.status == "ok").all()


def test_diverging_scenario_is_a_status_not_a_crash():
    """A huge fixed M^ with the sampled loop is unstable: its row says so, the other is fine."""
    df = afcjax.simulate("afc", loop="sampled", mass="fixed", t_end=3.0,
                         overrides={"afc.mass0": [290.0, 900.0], "afc.Ts": 0.002}).metrics
    assert list(df.status) == ["ok", "diverged"]
    assert np.isnan(df.e_rms[1]) and np.isfinite(df.e_rms[0])


def test_runaway_wheel_is_diverged_not_a_number():
    """The afc_mass notebook case (M^_0 = 0.1 m_s, T_s = 0.5 ms, 3 s): the body stays within 0.61 m
    while the wheel runs 13.8 m away from it. The suspension-travel bound stops it; without the
    bounds the same lane runs to the end and reports that travel as a number."""
    ms = afcjax.Params().vehicle.ms0
    r = afcjax.simulate("afc", loop="sampled", mass="fixed", t_end=3.0, overrides={
        "afc.mass0": 0.1 * ms, "afc.Ts": 0.0005,
        "bounds.suspension_travel": [1.0, np.inf], "bounds.tyre_deflection": [0.5, np.inf]}).metrics
    assert list(r.status) == ["diverged", "ok"]
    assert r.travel_max[1] > 10 and abs(r.zs_min[1]) < 1.0 and np.isnan(r.travel_max[0])


@pytest.mark.parametrize("bound", ["body_travel", "suspension_travel", "tyre_deflection"])
def test_each_bound_stops_a_lane_exactly_when_passed(bound):
    """PD on the paper's scenario, bounds at 0.95x and 1.05x the peak of that quantity in the
    unbounded run's 1 ms trajectory: below the peak the lane is diverged, above it ok."""
    free = afcjax.simulate("pd", trajectory_dt=0.001)
    tr = free.traj
    peak = {"body_travel": np.abs(tr["zs"]), "suspension_travel": np.abs(tr["zs"] - tr["zu"]),
            "tyre_deflection": np.abs(tr["zu"] - tr["zr"])}[bound].max()
    assert free.metrics.status[0] == "ok" and peak > 0.005
    df = afcjax.simulate("pd", overrides={f"bounds.{bound}": [0.95 * peak, 1.05 * peak]}).metrics
    assert list(df.status) == ["diverged", "ok"]


@pytest.mark.parametrize("kw,needle", [
    (dict(overrides={"vehicle.ms0": -1.0}), "vehicle.ms0"),
    (dict(overrides={"vehicle.kt": 0.0}), "vehicle.kt"),
    (dict(overrides={"solver.rtol": 0.0}), "solver.rtol"),
    (dict(overrides={"afc.Ts": -0.001}), "afc.Ts"),
    (dict(overrides={"vehicle.payloda": 1.0}), "vehicle.payload"),
    (dict(t_end=0.0), "t_end"),
    (dict(loop="magic"), "loop"),
    (dict(mass="guess"), "mass"),
    (dict(loop="ideal", overrides={"actuator.tau": 0.01}), "ideal"),
    (dict(loop="ideal", overrides={"actuator.tau": [0.0, 0.0, 0.01]}), "scenario 2"),
    (dict(overrides={"afc.mass_min": [0.0, 500.0], "afc.mass_max": 400.0}), "scenario 1"),
    (dict(overrides={"bounds.tyre_deflection": 0.0}), "bounds.tyre_deflection"),
])
def test_bad_values_raise_clear_errors(kw, needle):
    with pytest.raises(ValueError, match=needle.replace(".", r"\.")):
        afcjax.simulate("afc", **kw)


def test_unknown_controller():
    with pytest.raises(ValueError, match="controller"):
        afcjax.simulate("lqr")


def test_float32_stays_float32_and_is_accurate_to_its_precision():
    import reference

    r = afcjax.simulate("afc", dtype="float32", overrides={"solver.rtol": 1e-5, "solver.atol": 1e-7},
                        trajectory_dt=0.01)
    assert r.traj["zs"].dtype == np.float32 and r.metrics.status[0] == "ok"
    ref = reference.solve("afc", t_eval=r.t)
    assert np.max(np.abs(r.traj["zs"][0] - ref)) < 1e-6  # measured 1.3e-7 m; float64 gives 4e-9 m


def test_compilation_cache_location(monkeypatch, tmp_path):
    """Default under the user's cache directory; AFCJAX_CACHE_DIR moves it or turns it off."""
    monkeypatch.delenv("AFCJAX_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert afcjax.cache_dir() == str(tmp_path / "afcjax" / "xla")
    monkeypatch.setenv("AFCJAX_CACHE_DIR", "/some/where")
    assert afcjax.cache_dir() == "/some/where"
    for off in ("off", "0", "", "none"):
        monkeypatch.setenv("AFCJAX_CACHE_DIR", off)
        assert afcjax.cache_dir() is None


def test_the_actuator_lag_is_first_order_against_scipy():
    """PD through a first-order actuator lag F_a' = (u - F_a) / tau on a flat road, against the same car written
    out by hand and solved by scipy's DOP853: z_s(t) to 1e-8 m over 2 s (rtol 1e-10). Checks tau itself."""
    from scipy.integrate import solve_ivp

    v, g = afcjax.physics.params.Vehicle(), afcjax.physics.params.Gains()
    tau, r = 0.02, afcjax.physics.params.Reference().height
    over = {"actuator.tau": tau, "disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0,
            "solver.rtol": 1e-10, "solver.atol": 1e-13}
    sim = afcjax.simulate("pd", road="flat", t_end=2.0, overrides=over, trajectory_dt=1e-3)

    def rhs(t, x):
        zs, vs, zu, vu, fa = x
        u = g.ka * (g.kp * (r - zs) - g.kd * vs)
        spring = v.ks * (zu - zs) + v.c * (vu - vs)
        return [vs, (spring + fa) / v.ms0, vu, (-v.kt * zu - spring - fa) / v.mu, (u - fa) / tau]

    ref = solve_ivp(rhs, (0.0, 2.0), np.zeros(5), method="DOP853", t_eval=sim.t, rtol=1e-12, atol=1e-14).y[0]
    np.testing.assert_allclose(sim.traj["zs"][0], ref, atol=1e-8)
    assert np.max(np.abs(ref)) > 1e-3  # the car moves: the comparison is not 0 = 0
