"""Simulated trade-off fronts (docs/MODEL.md 9.4: the slow front, ride metrics of an ISO road batch
through the integrator) against independent references: a fresh `simulate` at a point's gains,
central finite differences of the forward-mode gradient, and the same problem solved unbatched."""
import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest

from afcjax.simulation import core
from afcjax.analysis import front as Fr
from afcjax.reports import front_report
from afcjax import tune
from afcjax.files import tunefile

FILE = """\
name: simfront
controller: pd
tune:
  kp: {init: 0.3, bounds: [0.001, 30]}
  kd: {init: 0.05, bounds: [0.001, 5]}
model: {road: iso8608, t_end: 3, road_lines: 32}
base:
  disturbance:
    constant: {on: 0}
    harmonic: {on: 0}
    road: {class: C, speed: 20, onset: 0.5, fade: 0.5}
batch:
  axes:
    vehicle.payload: [0, 300]
front:
  objectives: [aw, ride_tyre_load_rms]
  limits: {fa_rms: 3300}
  weights: 2
  validate:
    base: {actuator: {tau: 0.01}}
    axes: {vehicle.payload: [0, 400]}
    t_end: 3
    road_lines: 4
optimizer: {name: lbfgs, steps: 4}
"""
RIDE = {"disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0, "disturbance.road.gd0": 256e-6,
        "disturbance.road.speed": 20.0, "disturbance.road.onset": 0.5, "disturbance.road.fade": 0.5}


def _simulate(gains, payloads, **kw):
    over = {**RIDE, "vehicle.payload": payloads, **gains, **kw.pop("over", {})}
    return core.simulate("pd", road="iso8608", ride=True, overrides=over, **kw).metrics


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("simfront")
    (tmp / "f.yaml").write_text(FILE)
    rc = tune.main([str(tmp / "f.yaml"), "--out", str(tmp / "out"), "--quiet"])
    spec = tunefile.load(tmp / "f.yaml")
    return rc, tmp / "out", spec


@pytest.fixture(scope="module")
def front(run):
    """The same Front as the file's (one program shape: the compilation cache serves it)."""
    spec = run[2]
    static, batch = front_report.lanes(spec)
    return Fr.Front(static, batch, spec.front["knobs"], spec.front["settings"])


def test_a_simulated_front_file_end_to_end(run):
    """Exit 0, the outputs, and a point's objectives and validation equal to fresh simulations."""
    rc, out, _ = run
    assert rc == 0
    for name in ("front.csv", "nondominated.csv", "front.png", "history.csv"):
        assert (out / name).stat().st_size > 0
    f = pd.read_csv(out / "front.csv")
    assert list(f.kind) == ["anchor", "anchor", "front", "front"]
    for _, row in f.iterrows():
        gains = {"gains.kp": row.kp, "gains.kd": row.kd}
        m = _simulate(gains, [0.0, 300.0], t_end=3.0, road_lines=32)
        assert row.aw == pytest.approx(m.aw.mean(), rel=1e-7)  # front.csv keeps 8 digits
        assert row.ride_tyre_load_rms == pytest.approx(m.ride_tyre_load_rms.mean(), rel=1e-7)
        assert row.worst_fa_rms == pytest.approx(m.fa_rms.max(), rel=1e-7)
        assert row.feasible == (m.fa_rms.max() <= 3300.0)
        v = _simulate(gains, [0.0, 400.0], t_end=3.0, road_lines=4, over={"actuator.tau": 0.01})
        assert row.val_aw == pytest.approx(v.aw.mean(), rel=1e-7)


def test_forward_gradient_matches_central_differences(front):
    """d(mean a_w)/du through the adaptive loop (forward mode) against central differences of the
    same simulated value, at rtol 1e-8 (h = 1e-4 on the unit box; at the default rtol 1e-6 the
    differences are noise of 3e-3). The default-tolerance gradient the front uses is within 2e-5 of
    the tight one (measured 1.5e-5)."""
    static, batch, _ = core.configure(front.static_config, {**RIDE, "vehicle.payload": [0.0, 300.0], "solver.rtol": 1e-8,
                                                            "solver.atol": 1e-11}, "float64")
    tight = Fr.simulated_evaluator(static, batch, front.knobs)
    u = jnp.array([0.4, 0.6])
    mean_aw = lambda values: lambda u: jnp.mean(values(u)[0]["aw"])
    g = np.asarray(core.jit(jax.jacfwd(mean_aw(tight)))(u))
    value = core.jit(mean_aw(tight))
    h = 1e-4
    fd = [(float(value(u + h * e)) - float(value(u - h * e))) / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose(g, fd, rtol=1e-5)
    assert np.all(np.abs(g) > 1e-3)  # both gains move a_w: the check is not 0 = 0
    np.testing.assert_allclose(np.asarray(core.jit(jax.jacfwd(mean_aw(front.values)))(u)), g, rtol=2e-5)


def test_simulated_problems_batched_equal_one_at_a_time(front):
    """One weight vector's problem in the vmapped batch and alone, from the same start: the same J."""
    s = front.settings
    u0 = np.array([k.to_unit(k.init) for k in front.knobs])
    F, L, _ = front.metrics(u0[None])
    F0 = F[0]
    W = np.array([[0.5, 0.5], [0.8, 0.2]])
    batched = front.solve(u0, W, np.zeros(2), F0, False)
    u, j, *_ = core.jit(front.run_one)(jnp.asarray(u0), jnp.asarray(W[0]), jnp.zeros(2), jnp.asarray(F0),
                                         jnp.asarray(False), jnp.full(2, jnp.inf))
    assert batched["J"][0] == pytest.approx(float(j), rel=5e-8)  # measured 1.8e-8 after 4 L-BFGS steps
    # the optimum is flat: after 4 steps u agrees to 1.1e-6 where J agrees to 1.8e-8
    np.testing.assert_allclose(batched["u"][0], np.asarray(u), rtol=5e-6, atol=1e-9)
    assert batched["J"][0] < Fr.chebyshev(F, W[0], np.zeros(2), F0, L, s)[0]  # it improved on its start


def test_a_spectral_front_refined_by_simulated_steps(tmp_path, run):
    """front.refine: the spectral points re-solved on the file's batch. The refined settings equal the
    simulated file's above (so the program is shared); each point's ref_* columns equal a fresh simulate
    at its refined gains."""
    text = FILE.replace("objectives: [aw, ride_tyre_load_rms]", "objectives: [spectral_aw, spectral_tyre_load_rms]")
    text = text.replace("limits: {fa_rms: 3300}", "limits: {spectral_force_rms: 3300}\n  refine: {steps: 4}")
    (tmp_path / "r.yaml").write_text(text)
    spec = tunefile.load(tmp_path / "r.yaml")
    assert front_report.refined_settings(spec.front["settings"], 4) == run[2].front["settings"]
    assert tune.main([str(tmp_path / "r.yaml"), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    f = pd.read_csv(tmp_path / "out" / "front.csv")
    assert {"ref_kp", "ref_kd", "ref_aw", "ref_ride_tyre_load_rms", "ref_worst_fa_rms", "ref_feasible",
            "ref_converged", "ref_steps", "ref_nondominated"} <= set(f.columns)
    for _, row in f.iterrows():
        m = _simulate({"gains.kp": row.ref_kp, "gains.kd": row.ref_kd}, [0.0, 300.0], t_end=3.0, road_lines=32)
        assert row.ref_aw == pytest.approx(m.aw.mean(), rel=1e-7)
        assert row.ref_ride_tyre_load_rms == pytest.approx(m.ride_tyre_load_rms.mean(), rel=1e-7)
        assert row.ref_feasible == (m.fa_rms.max() <= 3300.0)
        v = _simulate({"gains.kp": row.ref_kp, "gains.kd": row.ref_kd}, [0.0, 400.0], t_end=3.0, road_lines=4,
                      over={"actuator.tau": 0.01})
        assert row.val_aw == pytest.approx(v.aw.mean(), rel=1e-7)  # the refined gains are the ones validated
    assert (tmp_path / "out" / "front.png").stat().st_size > 0


def test_no_envelope_efficiency_off_the_rational_road(front):
    """The LQ envelope is the rational road's (waviness 2): another waviness gets NaN, not a crash."""
    from afcjax.physics import params as P

    U = np.array([[0.4, 0.6]])
    assert np.all(np.isfinite(list(front_report.efficiency(front, U, front.batch).values())))
    other = P.set_path(front.batch, "disturbance.road.waviness", np.full(2, 2.5))
    assert all(np.isnan(v).all() for v in front_report.efficiency(front, U, other).values())
