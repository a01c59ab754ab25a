"""afcjax against an independent numpy model solved by scipy DOP853 (tests/reference.py)."""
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
]


@pytest.mark.parametrize("controller,loop,mass", CASES)
def test_matches_scipy_dop853(controller, loop, mass):
    over = {"solver.rtol": 1e-9, "solver.atol": 1e-12}
    ref_over = {}
    if loop == "sampled":
        over["afc.Ts"] = 0.002
        ref_over["Ts"] = 0.002
    r = afcjax.simulate(controller, loop=loop, mass=mass, overrides=over, trajectory_dt=0.01)
    assert r.metrics.status[0] == "ok"
    ref = reference.solve(controller, loop, mass, t_eval=r.t, **ref_over)
    assert np.max(np.abs(r.traj["zs"][0] - ref)) <= 1e-6


def test_payload_and_onsets_match_scipy():
    """Non-default payload (inertia + weight) and late force onsets, against the reference."""
    over = {"solver.rtol": 1e-9, "solver.atol": 1e-12, "vehicle.payload": 150.0,
            "disturbance.constant.onset": 1.5, "disturbance.harmonic.onset": 0.7, "disturbance.harmonic.freq": 3.0}
    r = afcjax.simulate("pd", overrides=over, trajectory_dt=0.01)
    ref = reference.solve("pd", t_eval=r.t, payload=150.0, tc=1.5, th=0.7, fh=3.0)
    assert np.max(np.abs(r.traj["zs"][0] - ref)) <= 1e-6
