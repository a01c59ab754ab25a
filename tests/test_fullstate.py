"""A full-state law, declared from outside afcjax with `registry.register`: it reads the body,
the wheel and the road (z_r and its integral, the rational road's two shaping-filter states,
docs/MODEL.md 9.2). References: the LQ envelope's own optimum (its gain as this law reproduces
the envelope's mean squares), a scipy solve of the same car and law written out here, and a
trade-off front tuned on the `rational` metrics, whose converged points lie on the envelope."""
import jax
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference as R
from afcjax import envelope, linear, registry
from afcjax.analysis import front as Fr, spectral
from afcjax.physics import controllers, declare, params as P
from afcjax.simulation import core

GAINS = ("k_e", "k_de", "k_zu", "k_vu", "k_zr", "k_ri")  # on e, e', z_u, z_u', z_r, int z_r dt
UNITS = ("N/m", "N s/m", "N/m", "N s/m", "N/m", "N/(m s)")


def full_state(p, m):
    g = p.gains
    return g.k_e * m.e + g.k_de * m.de + g.k_zu * m.zu + g.k_vu * m.vu + g.k_zr * m.zr + g.k_ri * m.road_int


LAW = controllers.Law(full_state, GAINS, ("road_int",),
                      declares={n: declare.param(0.0, u, declare.FINITE, f"full-state gain {n}", tunable=True)
                                for n, u in zip(GAINS, UNITS)})
BASE = {"disturbance.road.gd0": float(P.class_gd0(2)), "disturbance.road.speed": 20.0,
        "disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0}


@pytest.fixture(scope="module")
def law():
    registry.register("full_state", LAW)
    yield "full_state"
    registry.unregister("full_state")


def law_gains(K) -> dict:
    """The envelope's u = -K x, x = (z_s - z_u, z_s', z_u - z_r, z_u', r1, r2), as this law's
    actuator force: u less the passive spring and damper, in e = r - z_s, e' = -z_s', z_r = r2 and
    int z_r dt = r1 (up to a constant, which moves the operating point only)."""
    ks, c = P.Vehicle.ks, P.Vehicle.c
    g = (K[0] - ks, K[1] - c, K[0] - K[2] - ks, -K[3] - c, K[2] - K[5], -K[4])
    return {f"gains.{n}": float(v) for n, v in zip(GAINS, g)}


def test_the_envelopes_gain_as_a_law_has_the_envelopes_mean_squares(law):
    """At (rho_t, rho_d) = (10, 1e4) the LQ optimum's accel, tyre-load and travel RMS equal the
    law's `rational` spectral metrics at that gain (measured: 3e-14 relative)."""
    frame, K = envelope.lq(10.0, 1e4, BASE)
    m = spectral.analyse(law, overrides={**BASE, **law_gains(K[0])}, road="rational")
    assert m.status[0] == "ok"
    for mine, theirs in (("spectral_accel_rms", "accel_rms"), ("spectral_tyre_load_rms", "tyre_load_rms"),
                         ("spectral_travel_rms", "travel_rms")):
        assert m[mine][0] == pytest.approx(frame[theirs][0], rel=1e-12), mine
    lin, met = linear.analyse(law, overrides={**BASE, **law_gains(K[0])})
    assert lin.states[-1] == "road_int" and met["max_real_pole"][0] < 0  # the road's zero pole is not the loop's


def test_full_state_law_simulates_as_the_car_written_out(law):
    """The law on the bump road (force, harmonic and the 0.04 m step on) against scipy's DOP853 on
    the quarter car with this force and a state for int z_r dt (measured: 6e-14 m)."""
    gains = law_gains(envelope.lq(10.0, 1e4, BASE)[1][0])
    t = np.linspace(0.0, 10.0, 201)
    res = core.simulate(law, t_end=10.0, trajectory_dt=0.05, overrides={**gains, "solver.rtol": 1e-10,
                                                                         "solver.atol": 1e-12})
    p = dict(R.PAPER)
    k = [gains[f"gains.{n}"] for n in GAINS]

    def rhs(t, x):
        zs, vs, zu, vu, ri = x
        zr = R.road(p, t)
        f = k[0] * (p["r"] - zs) - k[1] * vs + k[2] * zu + k[3] * vu + k[4] * zr + k[5] * ri
        S = p["ks"] * (zu - zs) + p["c"] * (vu - vs) - R.force(p, t)
        return [vs, (S + f) / p["ms0"], vu, (-p["kt"] * (zu - zr) - p["ks"] * (zu - zs) - p["c"] * (vu - vs) - f) / p["mu"], zr]

    x, out = np.zeros(5), []
    for a, b in ((0.0, p["tb"]), (p["tb"], p["tb"] + p["Tb"]), (p["tb"] + p["Tb"], 10.0)):  # the bump's kinks
        sel = t[(t >= a) & ((t <= b) if b == 10.0 else (t < b))]
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)
        out.append(sol.sol(sel)[0])
        x = sol.y[:, -1]
    np.testing.assert_allclose(res.traj["zs"][0], np.concatenate(out), rtol=0, atol=1e-12)


def test_a_front_tuned_on_the_rational_road_reaches_the_envelope(law):
    """Six gains in linear space, from the passive car (all 0): z_s'' RMS (the envelope's comfort)
    against tyre load, with the travel held to 10.4 mm, one payload. Every point that converged off
    its bounds has eta = 1 to 1e-4 (measured: 1 +- 1e-13 at five of six; the tyre end needs gains
    past 1e5 and stops on them). The unit box of six gains over +-1e5 is badly scaled: two of the
    five take about 680 steps, and at 600 they had not converged (eta 1 - 9e-5 and 1 - 1.7e-3)."""
    knobs = tuple(Fr.Knob(f"gains.{n}", 0.0, -1e5, 1e5, False) for n in GAINS)
    settings = Fr.Settings(objectives=("spectral_accel_rms", "spectral_tyre_load_rms"),
                           limits=(("spectral_travel_rms", 0.0104),), steps=1000)
    p, _ = core.batch_params({**BASE, "vehicle.payload": [150.0]})
    static = core.finalize_static(P.Static(law, "filtered", "fixed", "bump_hole", 20.0, 1e-3), p)
    fr = Fr.Front(static, p, knobs, settings, bucket=4)
    W = Fr.weight_vectors(2, 6)
    _, f, _, _ = fr.anchors_and_front(W)
    lanes = jax.tree_util.tree_map(lambda x: np.repeat(np.asarray(x), len(W)), p)
    eta = envelope.efficiency(lanes, f["F"][:, 0] ** 2, f["F"][:, 1] ** 2, f["L"][:, 0] ** 2)["envelope_efficiency"]
    free = f["converged"] & (np.asarray(fr.on_bound(f["u"])) == "")
    assert free.sum() >= 4, (f["converged"], fr.on_bound(f["u"]))
    assert np.all(eta[free] >= 1 - 1e-4) and np.all(eta <= 1 + 1e-9), eta
