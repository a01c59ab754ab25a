"""The JSON Schemas of sweep, ILC and tune files (afcjax.files.schema): valid Draft 2020-12, current in
docs/schema/, passed by every shipped file, and failed by the bad files whose fault is in the
file's shape (an unknown key, a wrong type, an out-of-range value) rather than in how its values
combine."""
from pathlib import Path

import jsonschema
import pytest
import yaml

from afcjax.files import io, schema

ROOT = Path(__file__).resolve().parent.parent
BAD = ROOT / "tests" / "badinput"
# (file, schema): each fails its schema; the loader's message for it is tested in test_badinput.py
SHAPE_FAULTS = [
    ("ride_flag_not_bool.yaml", "sweep"), ("tyre_unilateral_two.yaml", "sweep"), ("stops_negative_gap.yaml", "sweep"),
    ("outer_unknown.yaml", "sweep"), ("sensor_scale_minus_one.yaml", "sweep"), ("sensor_bandwidth_too_high.yaml", "sweep"),
    ("delay_not_a_switch.yaml", "sweep"), ("sensor_seed_fraction.yaml", "sweep"), ("negative_noise.yaml", "sweep"),
    ("actuator_bandwidth_zero.yaml", "sweep"), ("lqi_zero_integral_weight.yaml", "sweep"),
    ("sine_road_negative_freq.yaml", "sweep"), ("spectral_road_unknown.yaml", "sweep"),
    ("yaml12_base60_is_a_string.yaml", "sweep"), ("yaml12_underscore_is_a_string.yaml", "sweep"),
    ("samples_switch.yaml", "sweep"), ("name_dotdot.yaml", "sweep"),
    ("ilc_trials_missing.yaml", "ilc"), ("ilc_trials_zero.yaml", "ilc"), ("ilc_trials_fraction.yaml", "ilc"),
    ("ilc_gamma_over_one.yaml", "ilc"), ("ilc_f_q_too_high.yaml", "ilc"), ("ilc_metrics_key.yaml", "ilc"),
    ("ilc_unknown_trial_key.yaml", "ilc"), ("ilc_threshold_not_in_summary.yaml", "ilc"),
    ("front_unknown_objective.yaml", "tune"), ("front_one_objective.yaml", "tune"), ("front_unknown_key.yaml", "tune"),
    ("front_unknown_limit.yaml", "tune"), ("front_negative_limit.yaml", "tune"), ("front_liftoff_above_one.yaml", "tune"),
    ("front_weights_zero_count.yaml", "tune"), ("front_validate_unknown_axis.yaml", "tune"),
    ("front_bad_scale.yaml", "tune"), ("front_refine_steps_zero.yaml", "tune"),
]


def load(path):
    with open(path) as f:
        return yaml.load(f, Loader=io.Loader)


def kind_of(d: dict) -> str:
    return "tune" if "controllers" not in d else "ilc" if "trials" in d else "sweep"


@pytest.fixture(scope="module")
def validators():
    return {k: jsonschema.Draft202012Validator(f()) for k, f in schema.SCHEMAS.items()}


@pytest.mark.parametrize("kind", sorted(schema.SCHEMAS))
def test_the_schema_is_valid_and_current(kind):
    jsonschema.Draft202012Validator.check_schema(schema.SCHEMAS[kind]())
    assert (ROOT / "docs" / "schema" / f"{kind}.schema.json").read_text() == schema.text(kind), \
        f"docs/schema/{kind}.schema.json is stale: python -m afcjax.sweep --schema {kind} > docs/schema/{kind}.schema.json"


@pytest.mark.parametrize("path", sorted((ROOT / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_file_passes(path, validators):
    d = load(path)
    errors = [e.message for e in validators[kind_of(d)].iter_errors(d)]
    assert not errors, errors


@pytest.mark.parametrize("name,kind", SHAPE_FAULTS)
def test_a_shape_fault_fails_the_schema(name, kind, validators):
    assert not validators[kind].is_valid(load(BAD / name))


def test_the_schema_knows_every_parameter_and_derived_axis(validators):
    """Each parameter's own range: a value just inside passes, one just outside fails (switches: 0/1)."""
    from afcjax.physics import params as P

    ok = load(ROOT / "sweeps" / "payload.yaml")
    for path in ("vehicle.payload", "afc.Ts", "tyre.unilateral", "disturbance.road.seed"):
        rule, _ = P.rule(path)
        inside = 1 if rule.kind in ("switch", "integer") else (rule.lo + 1.0 if rule.lo > -1e300 else 0.0)
        assert validators["sweep"].is_valid({**ok, "base": {path: inside}}), path
        assert not validators["sweep"].is_valid({**ok, "base": {path: rule.lo - 1.0}}), path
    assert validators["sweep"].is_valid({**ok, "base": {"disturbance": {"road.class": "C"}}})
    assert not validators["sweep"].is_valid({**ok, "base": {"disturbance": {"road": {"class": "Z"}}}})
