"""One fact in one place, for metrics: a metric registered from outside afcjax (one
metrics.Metric, with an integral of its own and its formula) is computed by every simulation,
matches the independent scipy model, is accepted by sweep and tune files, and labels its axis,
without editing any afcjax module. The built-in tables are generated from the declarations."""
import textwrap

import numpy as np
import pytest

import afcjax
from afcjax.physics import integrals, model, params as P
from afcjax.simulation import metrics as M
from afcjax.reports import plots
from afcjax import registry
from afcjax.files import sweepfile, tunefile

import reference

E4 = M.Metric("m", "fourth-power mean track error", integrals=(integrals.Integral("e4", lambda s: s.e**4),),
              formula=lambda w: (w.integral("e4") / w.T) ** 0.25)
SHORT = {"solver.rtol": 1e-10, "solver.atol": 1e-12}


@pytest.fixture
def metric():  # per test: the other tests see the built-in metrics only
    registry.register_metric("e4_mean", E4)
    yield "e4_mean"
    registry.unregister_metric("e4_mean")
    assert "e4_mean" not in M.METRICS and "e4" not in integrals.RUN_ROW


def reference_e4(t_end, h=2.5e-4):
    """(int e^4 dt / T)^(1/4) from the reference model's dense solution: composite Simpson on each
    piece between its breakpoints, as reference.run integrates its own metrics."""
    p, total = dict(reference.PAPER), 0.0
    for a, b, sol, _ in reference._pieces("pd", "filtered", "ilc", t_end, 1e-11, 1e-13, p):
        m = max(1, int(np.ceil((b - a) / (2 * h))))
        ts = np.linspace(a, b, 2 * m + 1)
        w = np.ones(2 * m + 1)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        total += float(w * (b - a) / (6 * m) @ (p["r"] - sol(ts)[0]) ** 4)
    return (total / t_end) ** 0.25


def test_registered_metric_matches_the_independent_model(metric):
    m = afcjax.simulate("pd", t_end=8.0, overrides=SHORT).metrics
    ref = reference_e4(8.0)
    assert float(m[metric][0]) == pytest.approx(ref, rel=1e-12)  # measured 4e-16
    assert float(m[metric][0]) != pytest.approx(float(m["e_rms"][0]), rel=1e-3)  # not e_rms under another name
    # its own quadrature row, after the built-in ones; the physics is untouched
    plain = afcjax.simulate("pd", t_end=8.0, overrides=SHORT).metrics
    assert int(plain["steps"][0]) == int(m["steps"][0]) and float(plain["e_rms"][0]) == float(m["e_rms"][0])
    assert integrals.RUN_ROW["e4"] == len(integrals.BUILT_IN_RUN)


def test_registered_metric_is_declared_everywhere(metric, tmp_path):
    assert metric in M.METRICS and metric in M.SWEEP_METRICS and metric in M.WEIGHTABLE
    assert M.UNITS[metric] == "m" and metric not in M.RIDE_METRICS
    assert plots.metric_label(metric) == "fourth-power mean track error (m)"
    f = tmp_path / "s.yaml"
    f.write_text(textwrap.dedent(f"""\
        name: s
        controllers: [pd]
        model: {{t_end: 2.0}}
        axes:
          vehicle.payload: {{values: [0, 100]}}
        metrics: [{metric}, e_rms]
        """))
    assert list(sweepfile.load(f).metrics) == [metric, "e_rms"]
    t = tmp_path / "t.yaml"
    t.write_text(textwrap.dedent(f"""\
        name: t
        controller: pd
        model: {{t_end: 2.0}}
        tune:
          kp: {{init: 0.3, bounds: [0.03, 3]}}
        objective: {{weights: {{{metric}: 1.0}}, aggregate: mean}}
        batch:
          axes:
            vehicle.payload: {{values: [0]}}
        optimizer: {{name: adam, learning_rate: 0.1, steps: 2, tol: 0}}
        """))
    assert tunefile.load(t).weights == {metric: 1.0}


def test_a_metric_without_a_formula_or_with_a_clashing_integral_is_refused():
    with pytest.raises(ValueError, match="needs a formula"):
        registry.register_metric("bad", M.Metric("m", "no formula"))
    with pytest.raises(ValueError, match="share a name"):
        registry.register_metric("bad", E4._replace(integrals=(integrals.Integral("e2", lambda s: s.e),)))
    with pytest.raises(ValueError, match="exists already"):
        registry.register_metric("e_rms", E4)
    assert "bad" not in M.DECLARED and len(integrals.RUN) == len(integrals.BUILT_IN_RUN)


def test_the_metric_tables_come_from_the_declarations():
    """Each table is the declared metrics of its source, in declaration order; nothing is listed by hand."""
    by = lambda *src: tuple(k for k, m in M.DECLARED.items() if m.source in src)
    assert M.METRICS == by("run", "ride") and M.RIDE_METRICS == by("ride") and M.FRONT_LIMITS == by("limit")
    assert M.LINEAR_METRICS == by("linear", "spectral", "envelope")
    assert all(M.DECLARED[k].formula is not None for k in M.METRICS)
    assert set(M.METRICS) | set(M.LINEAR_METRICS) | set(M.FRONT_LIMITS) | set(by("learning", "solver")) == set(M.DECLARED)
    # every integral a formula reads is a row of the state
    lay = model.layout(P.Static("afc", road="iso8608"))
    assert lay.ride is not None and len(integrals.RUN) <= lay.ride - lay.quad
