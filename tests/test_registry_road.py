"""One fact in one place, for roads: a road registered from outside afcjax (one roads.Profile)
is a road everywhere (simulation against the independent scipy model, `model.road` in a sweep
file, its fields' "does not read" warnings, the schema) without editing any afcjax module."""
import textwrap

import jax.numpy as jnp
import numpy as np
import pytest

import afcjax
from afcjax.physics import params as P, roads
from afcjax import registry
from afcjax.files import schema, sweepfile

import reference


def ramp(road, t, lines, m):
    """A ramp of `height` over `duration` from the onset, held after it (kinks at both ends)."""
    return road.height * jnp.clip((t - road.onset) / road.duration, 0.0, 1.0)


RAMP = roads.Profile(ramp, lambda road: [road.onset, road.onset + road.duration], ("height", "onset", "duration"),
                     words="a ramp")


@pytest.fixture
def road():  # per test: the other tests see the built-in roads only
    registry.register_road("ramp", RAMP)
    yield "ramp"
    registry.unregister_road("ramp")
    assert "ramp" not in P.ROADS and P.uses(P.Static("pd", road="bump_hole"), "disturbance.road.duration")


def test_registered_road_simulates_as_the_independent_model(road):
    over = {"solver.rtol": 1e-9, "solver.atol": 1e-12, "disturbance.road.onset": 1.0, "disturbance.road.duration": 0.5,
            "disturbance.road.height": 0.05}
    r = afcjax.simulate("pd", road=road, t_end=4.0, overrides=over, trajectory_dt=0.01)
    assert r.metrics["status"][0] == "ok"
    ref = reference.solve("pd", t_end=4.0, t_eval=r.t, tb=1.0, Tb=0.5,
                          road=lambda t: 0.05 * np.clip((t - 1.0) / 0.5, 0.0, 1.0))
    err = np.max(np.abs(r.traj["zs"][0] - ref))
    assert err <= 1e-11, err  # measured 1.1e-12 m; the same road without its breakpoints: 3.3e-11 m
    assert np.ptp(r.traj["zs"][0]) > 0.01  # the ramp moved the body


def test_registered_road_is_declared_everywhere(road):
    assert road in P.ROADS
    st = P.Static("pd", road=road)
    assert P.uses(st, "disturbance.road.height") and P.uses(st, "disturbance.road.duration")
    assert not P.uses(st, "disturbance.road.freq") and not P.uses(st, "disturbance.road.gd0")
    assert not P.uses(P.Static("pd", road="sine"), "disturbance.road.duration")  # the built-ins keep their reads
    assert road in schema.sweep_schema()["properties"]["model"]["properties"]["road"]["enum"]


def test_registered_road_in_a_sweep_file_warns_for_what_it_does_not_read(road, tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(textwrap.dedent(f"""\
        name: s
        controllers: [pd]
        model: {{road: {road}, t_end: 2.0}}
        axes:
          disturbance.road.duration: {{values: [0.5, 1.0]}}
          disturbance.road.freq: {{values: [1.0, 2.0]}}
        metrics: [e_rms]
        """))
    spec = sweepfile.load(f)
    assert len(spec.warnings) == 1 and "disturbance.road.freq" in spec.warnings[0], spec.warnings
    f.write_text(f.read_text().replace(road, "rampp"))
    with pytest.raises(ValueError, match=r"model.road.*ramp"):
        sweepfile.load(f)


def test_a_road_reading_an_unknown_field_is_refused():
    with pytest.raises(ValueError, match="reads names disturbance.road fields"):
        registry.register_road("bad", RAMP._replace(reads=("height", "slope")))
    with pytest.raises(ValueError, match="exists already"):
        registry.register_road("step", RAMP)
    assert "bad" not in P.ROADS
