"""One fact in one place: a law registered from outside afcjax, with a gain of its own, is a
controller everywhere (simulation, checks, sweep warnings, axis labels, tuning) without editing
any afcjax module; and the parameter tables are generated from the field declarations."""
import dataclasses
import textwrap

import jax
import numpy as np
import pytest

from afcjax.physics import controllers, declare, params as P
from afcjax.simulation import core
from afcjax.reports import plots
from afcjax import registry
from afcjax.files import sweepfile, tunefile
from afcjax.analysis.objective import make_objective, value_and_grad


def pd_body(p, m):
    """PD plus extra body damping: F = ka (kp e + kd e') + c_body e'. It equals PD with
    kd' = kd + c_body / ka, which is the independent reference below."""
    g = p.gains
    return g.ka * (g.kp * m.e + g.kd * m.de) + g.c_body * m.de


LAW = controllers.Law(pd_body, ("kp", "kd", "ka", "c_body"),
                      declares={"c_body": declare.param(400.0, "N s/m", declare.NONNEGATIVE, "extra body damping",
                                                        tunable=True)})
SHORT = {"disturbance.road.onset": 0.5, "disturbance.road.duration": 1.0, "solver.rtol": 1e-10, "solver.atol": 1e-12}


@pytest.fixture
def law():  # per test: the other tests of this module see the built-in laws only
    registry.register("pd_body", LAW)
    yield "pd_body"
    registry.unregister("pd_body")
    assert "gains.c_body" not in P.PATHS and "pd_body" not in P.CONTROLLERS


def test_registered_law_simulates_as_its_pd_equivalent(law):
    """The force is PD's with kd + c_body/ka: the same trajectory to rounding."""
    ka, kd, c = P.Gains.ka, P.Gains.kd, 400.0
    new = core.simulate(law, t_end=2.0, overrides=SHORT).metrics
    ref = core.simulate("pd", t_end=2.0, overrides={**SHORT, "gains.kd": kd + c / ka}).metrics
    assert int(new["steps"][0]) == int(ref["steps"][0])
    for m in ("e_rms", "accel_rms", "fa_rms", "itae", "tyre_load_rms"):  # measured: 5e-15 at most
        assert float(new[m][0]) == pytest.approx(float(ref[m][0]), rel=1e-12, abs=0), m
    afc = core.simulate("afc", outer=law, mass="fixed", t_end=2.0, overrides=SHORT).metrics
    afc_ref = core.simulate("afc", mass="fixed", t_end=2.0, overrides={**SHORT, "gains.kd": kd + c / ka}).metrics
    assert float(afc["e_rms"][0]) == pytest.approx(float(afc_ref["e_rms"][0]), rel=1e-12, abs=0)


def test_registered_gain_is_declared_everywhere(law):
    assert law in P.CONTROLLERS and law in P.OUTERS
    assert "gains.c_body" in P.PATHS and P.UNITS["gains.c_body"] == "N s/m"
    assert plots.axis_label("gains.c_body") == "c body (N s/m)"
    assert "c_body" in P.tunable_gains()
    assert P.uses(P.Static(law), "gains.c_body") and P.uses(P.Static("afc", outer=law), "gains.c_body")
    assert not P.uses(P.Static("pd"), "gains.c_body") and not P.uses(P.Static(law), "gains.ki")
    with pytest.raises(ValueError, match=r"'gains.c_body' must be a number >= 0; got -5"):
        P.check_value("gains.c_body", [-5.0])


def test_registered_law_in_a_sweep_file_warns_only_for_the_others(law, tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(textwrap.dedent(f"""\
        name: s
        controllers: [pd, {law}]
        axes:
          gains.c_body: {{values: [0, 400]}}
        metrics: [e_rms]
        """))
    spec = sweepfile.load(f)
    assert len(spec.warnings) == 1 and "gains.c_body" in spec.warnings[0] and "'pd'" in spec.warnings[0]
    f.write_text(f.read_text().replace("[0, 400]", "[0, -1]"))
    with pytest.raises(ValueError, match=r"gains.c_body.*must be a number >= 0"):
        sweepfile.load(f)


def test_registered_gain_is_tunable(law, tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text(textwrap.dedent(f"""\
        name: t
        controller: {law}
        model: {{t_end: 2.0}}
        tune:
          c_body: {{init: 400, bounds: [40, 4000]}}
        objective: {{weights: {{e_rms: 1.0}}, aggregate: mean}}
        batch:
          axes:
            vehicle.payload: {{values: [0]}}
        optimizer: {{name: adam, learning_rate: 0.2, steps: 2, tol: 0}}
        """))
    spec = tunefile.load(f)
    assert list(spec.tune) == ["c_body"]
    from afcjax import tune

    hist, gains, _ = tune.optimise(spec, quiet=True)  # the tuner itself moves the new gain
    assert len(hist) == 2 and hist.c_body[1] != hist.c_body[0] and 40 <= gains["c_body"] <= 4000
    batch, _ = core.batch_params(SHORT)
    static = core.finalize_static(P.Static(law, t_end=2.0), batch)
    obj = make_objective(static, batch, ("c_body",), {"e_rms": 1.0}, {}, 1.0, "mean", 0.0)
    x = np.log([400.0])
    _, grad, _ = jax.jit(value_and_grad(obj))(x)
    eps = 1e-4
    prim = jax.jit(lambda z: obj(z)[0])
    fd = (float(prim(x + eps)) - float(prim(x - eps))) / (2 * eps)
    assert float(grad[0]) == pytest.approx(fd, rel=1e-4) and fd != 0.0


def test_tables_are_generated_from_the_declarations():
    """Every parameter declares a unit and a rule; the tables hold exactly the declared parameters."""
    decl = P.declarations()
    assert set(P.PATHS) <= set(decl) and set(P.UNITS) == set(P.PATHS) | set(P.DERIVED)
    for path in P.PATHS:
        spec = decl[path]
        assert isinstance(spec, declare.Spec) and spec.unit and spec.rule.text, path
        default = P.get_path(P.Params(), path)
        assert not P.unphysical(path, default), (path, default)  # every default is allowed by its own rule
    groups = {p for p in decl if p not in P.PATHS}
    assert groups == {f.name for f in dataclasses.fields(P.Params)} | {"disturbance.constant", "disturbance.harmonic",
                                                                        "disturbance.road"}


def test_register_refuses_a_name_or_gain_that_exists():
    with pytest.raises(ValueError, match="exists already"):
        registry.register("pd", LAW)
    clash = LAW._replace(gains=("kp", "kd", "ka"), declares={"kp": declare.param(1.0, "1")})
    with pytest.raises(ValueError, match="exist already: kp"):
        registry.register("other", clash)
    assert "other" not in P.CONTROLLERS and "other" not in controllers.LAWS
    for bad, match in ((LAW._replace(gains=("kp", "typo")), "no one declares: typo"),
                       (LAW._replace(states=("xstate",)), "unknown states xstate"),
                       (LAW._replace(states=("integ",)), "needs integral_gain"),
                       (LAW._replace(declares={"c_body": dataclasses.field(default=1.0)}), "declare.param")):
        with pytest.raises(ValueError, match=match):
            registry.register("other", bad)
        assert "other" not in controllers.LAWS and "gains.c_body" not in P.PATHS  # rolled back


def test_two_laws_may_not_declare_one_gain_differently():
    registry.register("first", LAW)
    try:
        other = LAW._replace(declares={"c_body": declare.param(1.0, "N s/m", declare.FINITE)})
        with pytest.raises(ValueError, match="declare it once"):
            registry.register("second", other)
        assert P.UNITS["gains.c_body"] == "N s/m" and P.Gains.c_body == 400.0 and "second" not in controllers.LAWS
    finally:
        registry.unregister("first")


def test_parameter_reference_is_current():
    """docs/PARAMETERS.md is what `python -m afcjax.sweep --list-params` prints today."""
    from pathlib import Path

    from afcjax.files import paramdoc

    committed = (Path(__file__).parent.parent / "docs" / "PARAMETERS.md").read_text()
    assert committed == paramdoc.markdown(), "regenerate: python -m afcjax.sweep --list-params > docs/PARAMETERS.md"
    assert all(f"| {p} |" in committed for p in P.PATHS)


def test_metric_reference_is_current():
    """docs/METRICS.md is what `python -m afcjax.sweep --list-metrics` prints today, one row per declared column."""
    from pathlib import Path

    from afcjax.simulation import metrics as M
    from afcjax.files import paramdoc

    committed = (Path(__file__).parent.parent / "docs" / "METRICS.md").read_text()
    assert committed == paramdoc.metrics_markdown(), "regenerate: python -m afcjax.sweep --list-metrics > docs/METRICS.md"
    assert all(committed.count(f"| `{k}` |") == 1 for k in M.DECLARED)
