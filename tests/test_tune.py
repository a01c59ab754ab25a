"""Gain tuning: forward-mode gradients against finite differences, descent, bounds, bad files."""
import textwrap

import jax
import numpy as np
import pytest

from afcjax.simulation import core
from afcjax.files import io, tunefile
from afcjax.physics import params as P
from afcjax import tune
from afcjax.analysis.objective import make_objective, value_and_grad

SMOOTH = {"e_rms": 10.0, "accel_rms": 0.1, "fa_rms": 1e-4}  # quadrature metrics: smooth in the gains


def objective(controller, names):
    over = {"vehicle.payload": [0.0, 300.0], "disturbance.constant.force": [3500.0, 1000.0],
            "solver.rtol": 1e-11, "solver.atol": 1e-13, "disturbance.road.onset": 0.5,
            "disturbance.road.duration": 1.0}
    batch, _ = core.batch_params(over)
    static = core.finalize_static(P.Static(controller, t_end=2.0), batch)
    return make_objective(static, batch, names, SMOOTH, {"fa_peak": 3000.0}, 1.0, "smoothmax", 0.5)


@pytest.mark.parametrize("controller,names", [("pd", ("kp", "kd", "ka")), ("afc", ("kp", "kd", "ka", "A", "B"))])
def test_gradient_matches_central_differences(controller, names):
    f = objective(controller, names)
    x = np.log([getattr(P.Gains, n) for n in names])
    val, grad, _ = jax.jit(value_and_grad(f))(x)
    prim = jax.jit(lambda z: f(z)[0])
    eps = 1e-4
    for i, n in enumerate(names):
        d = np.zeros_like(x)
        d[i] = eps
        fd = (float(prim(x + d)) - float(prim(x - d))) / (2 * eps)
        assert abs(float(grad[i]) - fd) <= 1e-4 * abs(fd) + 1e-7 * abs(float(val)), (n, float(grad[i]), fd)


TUNE = """\
name: t
controller: pd
model: {t_end: 3.0}
tune:
  kp: {init: 0.3, bounds: [0.1, 0.36]}
  kd: {init: 0.05, bounds: [0.01, 0.5]}
objective: {weights: {itae: 1.0}, aggregate: mean}
batch:
  axes:
    vehicle.payload: {values: [0, 300]}
optimizer: {name: adam, learning_rate: 0.2, steps: 4, tol: 0}
"""


def test_short_run_lowers_objective_and_respects_bounds(tmp_path):
    from afcjax.simulation import core as C

    f = tmp_path / "t.yaml"
    f.write_text(TUNE)
    spec = tunefile.load(f)
    before = C.TRACES["solve_batch"]
    hist, gains, info = tune.optimise(spec, quiet=True)
    assert C.TRACES["solve_batch"] == before + 1  # the tuner compiles once, whatever the step count
    assert hist.objective.iloc[-1] < hist.objective.iloc[0]
    assert (hist.kp <= 0.36 + 1e-12).all() and (hist.kp >= 0.1).all()
    assert gains["kp"] == pytest.approx(0.36)  # more Kp lowers ITAE: the bound binds
    table = tune.write_outputs(spec, hist, gains, info, tmp_path / "out")
    assert table.objective[1] < table.objective[0]
    for name in ("tuned.yaml", "history.csv", "convergence.png", "comparison.png", "comparison.csv"):
        assert (tmp_path / "out" / name).exists()
    import pandas as pd
    import yaml

    assert list(pd.read_csv(tmp_path / "out" / "history.csv").columns) == [
        "iteration", "objective", "kp", "kd", "grad_norm", "time_s"]
    assert yaml.safe_load((tmp_path / "out" / "tuned.yaml").read_text())["base"]["gains"]["kp"] == gains["kp"]


@pytest.mark.parametrize("change,key", [
    (("kp: {init", "kq: {init"), "tune.kq"),
    (("bounds: [0.1, 0.36]", "bounds: [0.5, 0.36]"), "tune.kp.bounds"),
    (("aggregate: mean", "aggregate: worst"), "objective.aggregate"),
    (("itae: 1.0", "itea: 1.0"), "objective.weights.itea"),
    (("controller: pd", "controller: pd\n"
      "tune2: 1"), "tune2"),
    (("steps: 4", "steps: four"), "optimizer.steps"),
    (("values: [0, 300]", "values: [0, -300]"), "batch.axes.vehicle.payload"),
])
def test_bad_tune_files(tmp_path, change, key):
    f = tmp_path / "bad.yaml"
    f.write_text(TUNE.replace(*change))
    with pytest.raises(io.FileError) as e:
        tunefile.load(f)
    assert key in str(e.value) and str(f) in str(e.value) and e.value.line


def test_afc_gains_only_for_ilc(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(textwrap.dedent(TUNE).replace("controller: pd", "controller: afc\nmass: fixed").replace(
        "kd: {init", "A: {init"))
    with pytest.raises(io.FileError, match="cannot tune 'A'"):
        tunefile.load(f)


def test_lbfgs_lowers_objective(tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text(TUNE.replace("{name: adam, learning_rate: 0.2, steps: 4, tol: 0}", "{name: lbfgs, steps: 3, tol: 0}"))
    hist, gains, _ = tune.optimise(tunefile.load(f), quiet=True)
    assert hist.objective.min() < hist.objective.iloc[0] and gains["kp"] <= 0.36 + 1e-12
