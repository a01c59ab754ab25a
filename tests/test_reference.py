"""afcjax against an independent numpy model solved by scipy DOP853 (tests/reference.py): the
trajectory, and every metric of MODEL.md section 5 from the reference's own quadrature and grid."""
import functools

import numpy as np
import pytest
import reference

import afcjax

CASES = [
    ("passive", "filtered", "ilc"),
    ("pd", "filtered", "ilc"),
    ("afc", "filtered", "ilc"),
    ("afc", "filtered", "fixed"),
    ("afc", "ideal", "ilc"),
    ("afc", "sampled", "ilc"),
    ("afc", "sampled", "fixed"),
    ("pid", "filtered", "ilc"),
    ("lqi", "filtered", "ilc"),
    ("afc", "filtered", "ilc", "pid"),  # AFC around PID (MODEL.md 8.4)
    ("afc", "sampled", "fixed", "lqi"),
    ("hook", "filtered", "ilc"),  # skyhook/groundhook (MODEL.md 9.3)
    ("afc", "filtered", "ilc", "hook"),
]
CASES = [c if len(c) == 4 else c + ("pd",) for c in CASES]
# Max |z_s - ref| on the 10 ms grid at rtol 1e-9 / atol 1e-12, measured 2026-12-15 (m); the test
# allows 100x. A Butcher coefficient off in its 5th digit raises it to ~4e-8 m.
ZS_ERR = {"passive": 1.6e-12, "pd": 1.1e-12, "afc-filtered": 5.2e-12, "afc-ideal": 3.5e-16, "afc-sampled": 1.3e-11,
          "pid": 1e-12, "lqi": 1e-12, "hook": 1e-12}
# Metric tolerances (relative, absolute floor) per kind, ~40-120x the worst error measured over
# CASES (2026-12-15): state extremes 2.5e-8, rate/force extremes 8.3e-8, integrals 4.3e-7.
EXTREME = (1e-6, 1e-12)
RATE_FORCE = (1e-5, 1e-9)
INTEGRAL = (2e-5, 1e-12)
TOL = {**dict.fromkeys(["zs_min", "zs_max", "zs_final", "e_max_after_2s", "travel_max", "mhat_min", "mhat_max",
                        "mhat_final", "ride_travel_max"], EXTREME),
       **dict.fromkeys(["accel_peak", "fa_peak"], RATE_FORCE),
       **dict.fromkeys(["e_rms", "e_ss", "itae", "accel_rms", "fa_rms", "tyre_load_rms", "aw", "vdv", "ride_accel_rms",
                        "ride_tyre_load_rms", "ride_travel_rms", "power_mean"], INTEGRAL),
       "liftoff_share": (0.0, 0.0)}  # no lift-off on the paper's road: exactly 0 on both sides
RIDE_CASES = [("afc", "filtered", "ilc", "pd"), ("pd", "filtered", "ilc", "pd")]  # the ride metrics on the paper's road


@functools.lru_cache(maxsize=None)
def both(controller, loop, mass, outer="pd", ride=False):
    over, ref_over = {"solver.rtol": 1e-9, "solver.atol": 1e-12}, {"outer": outer} if outer != "pd" else {}  # the paper's cases share test_paper's
    if loop == "sampled":
        over["afc.Ts"], ref_over["Ts"] = 0.002, 0.002
    if ride:
        ref_over["ride"] = True
    r = afcjax.simulate(controller, loop=loop, mass=mass, outer=outer, overrides=over, trajectory_dt=0.01,
                        ride=ride or None)
    return r, reference.run_cached(controller, loop, mass, **ref_over)


def test_every_metric_is_compared():
    assert set(TOL) == set(afcjax.simulation.metrics.METRICS)


@pytest.mark.parametrize("controller,loop,mass,outer", CASES)
def test_trajectory_matches_scipy_dop853(controller, loop, mass, outer):
    r, (_, grid) = both(controller, loop, mass, outer)
    assert r.metrics.status[0] == "ok"
    err = np.max(np.abs(r.traj["zs"][0] - grid["zs"][::10]))
    assert err <= 100 * ZS_ERR[controller if controller != "afc" else f"afc-{loop}"], err


@pytest.mark.parametrize("controller,loop,mass,outer,ride", [c + (False,) for c in CASES] + [c + (True,) for c in RIDE_CASES])
def test_metrics_match_the_reference(controller, loop, mass, outer, ride):
    r, (ref, _) = both(controller, loop, mass, outer, ride)
    m = r.metrics.iloc[0]
    assert set(ref) == set(TOL) if ride else set(ref) == set(TOL) - set(afcjax.simulation.metrics.RIDE_METRICS)
    for k, (rel, floor) in TOL.items():
        if k not in ref:
            continue
        if k.startswith("mhat") and controller != "afc":
            assert np.isnan(m[k]), k
            continue
        assert abs(m[k] - ref[k]) <= rel * abs(ref[k]) + floor, (k, m[k], ref[k])


def test_payload_and_onsets_match_scipy():
    """Non-default payload (inertia + weight) and late force onsets, against the reference."""
    over = {"solver.rtol": 1e-9, "solver.atol": 1e-12, "vehicle.payload": 150.0,
            "disturbance.constant.onset": 1.5, "disturbance.harmonic.onset": 0.7, "disturbance.harmonic.freq": 3.0}
    r = afcjax.simulate("pd", overrides=over, trajectory_dt=0.01)
    ref = reference.solve("pd", t_eval=r.t, payload=150.0, tc=1.5, th=0.7, fh=3.0)
    assert np.max(np.abs(r.traj["zs"][0] - ref)) <= 100 * 1.8e-12  # measured 1.8e-12 m
