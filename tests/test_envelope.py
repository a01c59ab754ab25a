"""The LQ envelope (docs/MODEL.md 9.2) against tests/envelope_reference.py (the plant, road, Riccati
and Lyapunov solves written again in numpy/scipy from the specification), and the efficiency of
every controller through its Lagrange dual: strong duality at the returned multipliers, eta <= 1
for the default gains and for gain sweeps, and the a_w dual against a scipy maximisation.

Compiles are the cost here, so every lq() call goes through `_lq`, which pads its points to one
batch shape (one compile), and every controller's rational metrics and efficiency come from one
cached batch (`_controllers`)."""
import functools

import envelope_reference as ER
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize

from afcjax.simulation import core
from afcjax import envelope
from afcjax.analysis import spectral

RHO_T = (0.0, 1.0, 30.0, 1e3)  # (m/s^2)^2; 0 is the wheel-hop-undamped corner
RHO_D = (1e-2, 1.0, 1e3, 1e7)  # 1/s^4
PAYLOADS = (0.0, 300.0)
SPEEDS = (10.0, 30.0)
LANES = len(RHO_T) * len(RHO_D) * len(PAYLOADS) * len(SPEEDS)  # 128: every lq() call has this shape


def _lq(rho_t, rho_d, payload, speed):
    """envelope.lq at these points (payload and speed per point), padded to LANES points."""
    n = len(rho_t)
    assert n <= LANES
    pad = lambda x, fill: np.concatenate([np.asarray(x, float), np.full(LANES - n, fill)])
    frame, K = envelope.lq(pad(rho_t, 1.0), pad(rho_d, 1.0), {"vehicle.payload": pad(payload, 0.0),
                                                              "disturbance.road.speed": pad(speed, 20.0)})
    return frame.iloc[:n].reset_index(drop=True), K[:n]


@functools.lru_cache(maxsize=None)
def _grid():
    """The envelope on the full grid RHO_T x RHO_D x PAYLOADS x SPEEDS, one lq() call."""
    rt, rd, m, v = (x.ravel() for x in np.meshgrid(RHO_T, RHO_D, PAYLOADS, SPEEDS, indexing="ij"))
    frame, K = _lq(rt, rd, m, v)
    return rt, rd, m, v, frame, K


def test_envelope_matches_the_scipy_reference():
    rt, rd, m, v, frame, K = _grid()
    assert frame.ok.all()
    np.testing.assert_array_equal(frame.rho_tyre, rt)
    np.testing.assert_array_equal(frame.rho_travel, rd)
    worst = dict.fromkeys(("accel_rms", "tyre_load_rms", "travel_rms", "J", "aw", "K"), 0.0)
    for i in range(len(rt)):
        ref = ER.lq_reference(rt[i], rd[i], payload=m[i], speed=v[i], eps=1e-3)  # MODEL.md 9.2: eps = 1e-3
        for key in ("accel_rms", "tyre_load_rms", "travel_rms", "J", "aw"):
            worst[key] = max(worst[key], abs(frame[key][i] / ref[key] - 1))
        worst["K"] = max(worst["K"], np.max(np.abs(K[i] / ref["K"] - 1)))  # elementwise: no entry of K is 0 here
    # measured (2 cores, x64): accel 1.2e-11, tyre 7.2e-12, travel 7.2e-12, J 6.7e-12, aw 1.9e-11,
    # K elementwise 1.9e-11 (worst at rho_t = 0, where the wheel hop is nearly undamped)
    assert max(worst.values()) < 1e-9, worst


def test_envelope_moves_as_the_weights_ask():
    """Exchange argument of LQ (optima at two weights, each no better at the other's weight): a
    larger rho_t gives a tyre load no larger and a + rho_d d no smaller; a larger rho_d a travel
    no larger and a + rho_t t no smaller. On this grid every step is strict (measured), so a
    weight that the solve ignored would fail. And J (from the Riccati solution) equals
    a + rho_t t + rho_d d (from the closed-loop covariance), two separate solves."""
    rt, rd, m, v, frame, _ = _grid()
    shape = (len(RHO_T), len(RHO_D), len(PAYLOADS), len(SPEEDS))
    a, t, d = (frame[k].to_numpy().reshape(shape) ** 2 for k in ("accel_rms", "tyre_load_rms", "travel_rms"))
    rt, rd = rt.reshape(shape), rd.reshape(shape)
    assert np.all(np.diff(t, axis=0) < 0) and np.all(np.diff(a + rd * d, axis=0) > 0)
    assert np.all(np.diff(d, axis=1) < 0) and np.all(np.diff(a + rt * t, axis=1) > 0)
    J = frame.accel_rms**2 + frame.rho_tyre * frame.tyre_load_rms**2 + frame.rho_travel * frame.travel_rms**2
    np.testing.assert_allclose(frame.J, J, rtol=1e-9)  # measured 1.4e-11


# ---- controllers: rational metrics, efficiency and the envelope at the dual's multipliers ----

def _grid_over(**axes):
    keys = list(axes)
    mesh = np.meshgrid(*(np.asarray(axes[k], float) for k in keys), indexing="ij")
    return {k.replace("__", "."): x.ravel() for k, x in zip(keys, mesh)}


BASE = _grid_over(vehicle__payload=PAYLOADS, disturbance__road__speed=SPEEDS)  # 4 lanes
CASES = {  # name: (analyse arguments, overrides)
    "passive": (dict(controller="passive", mass="fixed"), BASE),
    "pd": (dict(controller="pd", mass="fixed"), BASE),
    "pid": (dict(controller="pid", mass="fixed"), BASE),
    "lqi": (dict(controller="lqi", mass="fixed"), BASE),
    "hook": (dict(controller="hook", mass="fixed"), BASE),
    "afc": (dict(controller="afc", mass="fixed"), BASE),
    "afc_hook": (dict(controller="afc", mass="fixed", outer="hook"), BASE),
    "afc_lqi": (dict(controller="afc", mass="fixed", outer="lqi"), BASE),
    # gain sweeps (at 20 m/s): passive damping from nearly none to 4x the paper's (6000 and 12000
    # put the dual's optimum at rho_t = 0: the tyre constraint is slack), PD's kp x kd, and
    # skyhook x groundhook with a negative groundhook gain
    "passive_c": (dict(controller="passive", mass="fixed"),
                  _grid_over(vehicle__payload=PAYLOADS, vehicle__c=[100, 300, 1000, 6000, 12000])),
    "pd_gains": (dict(controller="pd", mass="fixed"),
                 _grid_over(vehicle__payload=PAYLOADS, gains__kd=[0.005, 0.2], gains__kp=[0.05, 1.0])),
    "hook_gains": (dict(controller="hook", mass="fixed"),
                   _grid_over(vehicle__payload=PAYLOADS, gains__c_sky=[0.0, 500.0, 8000.0], gains__c_gnd=[-1500.0, 1500.0])),
}


def _rational(kw, over, chunk=len(BASE["vehicle.payload"])):
    """spectral.analyse(road="rational") in batches of BASE's 4 lanes (the last one padded), so
    that each loop compiles once, for BASE and its gain sweeps alike (and for test_spectral.py)."""
    n = max(np.size(v) for v in over.values())
    m = -(-n // chunk) * chunk
    full = {k: np.concatenate([np.broadcast_to(np.asarray(v, float), (n,)), np.full(m - n, np.ravel(v)[-1])])
            for k, v in over.items()}
    parts = [spectral.analyse(overrides={k: v[i:i + chunk] for k, v in full.items()}, road="rational", **kw)
             for i in range(0, m, chunk)]
    return pd.concat(parts, ignore_index=True).iloc[:n]


@functools.lru_cache(maxsize=None)
def _controllers():
    """{case: frame} with the rational metrics, the efficiency (one efficiency() call for every
    lane of every case) and the envelope at the returned multipliers (one lq() call)."""
    frames = {}
    for name, (kw, over) in CASES.items():
        f = _rational(kw, over)
        assert (f.status == "ok").all(), (name, list(f.status))
        f["payload"] = np.broadcast_to(np.asarray(over["vehicle.payload"], float), len(f))
        f["speed"] = np.broadcast_to(np.asarray(over.get("disturbance.road.speed", 20.0), float), len(f))
        frames[name] = f
    case_of = np.concatenate([np.full(len(f), i) for i, f in enumerate(frames.values())])
    cat = lambda k: np.concatenate([f[k].to_numpy() for f in frames.values()])
    payload, speed = cat("payload"), cat("speed")
    ms = {k: cat(f"spectral_{k}") ** 2 for k in ("accel_rms", "aw", "tyre_load_rms", "travel_rms")}
    p, _ = core.batch_params({"vehicle.payload": payload, "disturbance.road.speed": speed})
    eff = envelope.efficiency(p, ms["accel_rms"], ms["tyre_load_rms"], ms["travel_rms"], ms["aw"])
    env, _ = _lq(eff["envelope_rho_tyre"], eff["envelope_rho_travel"], payload, speed)
    for i, (name, f) in enumerate(frames.items()):
        sel = case_of == i
        for k, x in eff.items():
            f[k] = x[sel]
        for k in ("accel_rms", "tyre_load_rms", "travel_rms", "ok"):
            f[f"env_{k}"] = env[k].to_numpy()[sel]
    return frames


@pytest.mark.parametrize("case", list(CASES))
def test_strong_duality_at_the_returned_multipliers(case):
    """The envelope point at (rho_t, rho_d) from efficiency() is the least-acceleration loop with
    the controller's own tyre load and travel: its E[z_s''^2] is the dual value eta^2 sigma_a^2,
    its travel is the controller's (rho_d > 0 always) and so is its tyre load where rho_t > 0;
    where rho_t = 0 its tyre load is at most the controller's (the constraint is slack)."""
    f = _controllers()[case]
    assert f.env_ok.all() and np.isfinite(f.envelope_efficiency).all()
    dual = f.envelope_efficiency**2 * f.spectral_accel_rms**2
    # mean squares, relative; measured worst over all cases: accel 8.3e-10 (hook_gains), travel
    # 7.6e-10 (afc), tyre 5.5e-10 (hook_gains); most lanes 1e-11 or less. The dual stops at
    # |log(sigma*^2 / c)| < envelope.TOL = 1e-8, and its last evaluation of the optimum is a
    # different program from lq()'s (inside jacfwd and the Newton loop), so 1e-8 is the contract.
    np.testing.assert_allclose(f.env_accel_rms**2, dual, rtol=1e-8)
    np.testing.assert_allclose(f.env_travel_rms**2, f.spectral_travel_rms**2, rtol=1e-8)
    tight = f.envelope_rho_tyre > 0
    np.testing.assert_allclose(f.env_tyre_load_rms[tight] ** 2, f.spectral_tyre_load_rms[tight] ** 2, rtol=1e-8)
    assert np.all(f.env_tyre_load_rms[~tight] <= f.spectral_tyre_load_rms[~tight])


def test_both_branches_of_the_dual_are_exercised():
    rho_t = np.concatenate([f.envelope_rho_tyre.to_numpy() for f in _controllers().values()])
    assert (rho_t > 0).sum() >= 40 and (rho_t == 0).sum() >= 4
    # slack lanes (rho_t = 0), measured: the stiffly damped passive cars (c = 6000 and 12000 N s/m,
    # both payloads; their envelope tyre loads are 0.90-0.99 of theirs) and AFC around LQI at 300 kg, 30 m/s
    f = _controllers()["passive_c"]
    c = CASES["passive_c"][1]["vehicle.c"]
    slack = f.envelope_rho_tyre.to_numpy() == 0
    assert sorted(c[slack]) == [6000.0, 6000.0, 12000.0, 12000.0]


@pytest.mark.parametrize("case", list(CASES))
def test_no_controller_lies_below_the_envelope(case):
    """eta <= 1 and eta_aw <= 1 for every lane (MODEL.md 9.2: a point below the envelope is a bug).
    Measured: the largest eta is 0.973 (hook, c_sky = 500, c_gnd = -1500 N s/m), the largest
    eta_aw 0.947, the smallest eta 0.109 (passive, c = 100 N s/m, 300 kg)."""
    f = _controllers()[case]
    for k in ("envelope_efficiency", "envelope_efficiency_aw"):
        assert np.all(np.isfinite(f[k])), (k, f[k].tolist())
        assert np.all(f[k] > 0.05), (k, f[k].tolist())
        assert np.all(f[k] <= 1 + 1e-9), (k, f[k].tolist())


@pytest.mark.parametrize("case,lane", [("pd", 1), ("afc", 3)])  # 0 kg, 30 m/s; 300 kg, 30 m/s
def test_aw_efficiency_matches_a_scipy_maximisation_of_the_dual(case, lane):
    """sigma_aw*^2 = max_rho [J*_eps(rho) - rho . c] - eps sigma_a^2, with J*_eps from the reference
    and the maximum by scipy's BFGS in log rho (the dual's gradient is c* - c, by the envelope
    theorem), started from the acceleration dual's multipliers."""
    f = _controllers()[case].iloc[lane]
    a, aw, t, d = (f[k] ** 2 for k in ("spectral_accel_rms", "spectral_aw", "spectral_tyre_load_rms", "spectral_travel_rms"))
    eps = 1e-3  # MODEL.md 9.2

    def negative_dual(x):
        rt, rd = np.exp(x)
        r = ER.lq_reference(rt, rd, payload=f.payload, speed=f.speed, eps=eps)
        value = r["J_eps"] - rt * t - rd * d - eps * a
        grad = np.array([rt * (r["tyre_load_rms_eps"] ** 2 - t), rd * (r["travel_rms_eps"] ** 2 - d)])
        return -value, -grad

    x0 = np.log([f.envelope_rho_tyre, f.envelope_rho_travel])
    res = minimize(negative_dual, x0, jac=True, method="BFGS", options=dict(gtol=1e-12))
    eta = np.sqrt(-res.fun / aw)
    # measured: 8.9e-16 (pd), 1.4e-14 (afc); 1.1e-13 at worst over 19 lanes of pd, afc, lqi and the sweeps
    assert f.envelope_efficiency_aw == pytest.approx(eta, rel=1e-11)


def test_lq_refuses_weights_outside_the_domain():
    for rt, rd in [(1.0, 0.0), (1.0, -1.0), (1.0, np.nan), (-1e-9, 1.0), (np.nan, 1.0), ([1.0, -1.0], 1.0),
                   (1.0, [1.0, 0.0])]:
        with pytest.raises(ValueError, match=r"rho_tyre must be >= 0 and rho_travel > 0"):
            envelope.lq(rt, rd)


def test_efficiency_of_a_lane_without_metrics_is_nan():
    """A NaN tyre-load or travel mean square (a lane that is not ok) gives NaN, not a number."""
    p, _ = core.batch_params({"vehicle.payload": [0.0, 0.0, 0.0]})
    a, t, d = 2.163063**2, 0.156096**2, 0.00711**2
    e = envelope.efficiency(p, [a, a, a], [t, np.nan, t], [d, d, np.nan], [a, a, a])
    assert np.isfinite(e["envelope_efficiency"][0]) and np.isnan(e["envelope_efficiency"][1:]).all()
    assert np.isnan(e["envelope_efficiency_aw"][1:]).all()
