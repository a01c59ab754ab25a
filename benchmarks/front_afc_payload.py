"""Why AFC's validation parts from its spectral front: passive against AFC at the front's corner
gains (K_p, K_d at their floors, tau_f = 50 ms) on the fronts' held-out set (payload 0/200/400 kg x
10/30 m/s x classes B/D, unilateral tyre, stops at 8 cm, 10 kN / 10 ms actuator), with M^ fixed
at 290 kg and learned (ilc). Prints a_w per scenario (payload outer, then speed, then class) and
the final M^.

    python benchmarks/front_afc_payload.py
"""
import afcjax  # noqa: F401
import numpy as np  # noqa: F401
from afcjax.simulation import core
from afcjax.physics import params as P
from afcjax.files.scenarios import Space
grid = Space({"vehicle.payload": [0, 200, 400], "disturbance.road.speed": [10, 30], "disturbance.road.class": [1, 3]}, None).all()
base = {"disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0, "tyre.unilateral": 1.0, "stops.gap": 0.08, "actuator.f_max": 1e4, "actuator.tau": 0.01}
for label, ctl, kw, g in [("passive", "passive", {}, {}), ("afc fixed", "afc", dict(mass="fixed"), {"afc.tau_f": 0.05, "gains.kp": 0.001, "gains.kd": 0.001}),
                          ("afc ilc", "afc", dict(mass="ilc"), {"afc.tau_f": 0.05, "gains.kp": 0.001, "gains.kd": 0.001}),
                          ("afc ilc, no lag", "afc", dict(mass="ilc"), {"afc.tau_f": 0.05, "gains.kp": 0.001, "gains.kd": 0.001, "actuator.tau": 0.0})]:
    r = core.simulate(ctl, road="iso8608", t_end=26.0, ride=True, overrides=P.resolve_derived({**base, **grid, **g}), **kw)
    m = r.metrics
    print(label, "aw mean", round(m.aw.mean(), 4), "status", m.status.unique().tolist(), "aw", m.aw.round(3).tolist(), "mhat_final", m.mhat_final.round(0).tolist(), flush=True)

# The lag alone, on the rational road of the tuning (payloads 0/150/300 kg, class C, 20 m/s).
from afcjax.analysis import spectral  # noqa: E402

lanes = {"disturbance.road.gd0": float(P.class_gd0(2)), "disturbance.road.speed": 20.0, "disturbance.constant.on": 0.0,
         "disturbance.harmonic.on": 0.0, "vehicle.payload": [0.0, 150.0, 300.0]}
for label, kw, g in [("passive", dict(controller="passive"), {}),
                     ("afc corner", dict(controller="afc", mass="fixed"), {"afc.tau_f": 0.05, "gains.kp": 0.001, "gains.kd": 0.001}),
                     ("hook comfort end", dict(controller="hook"), {"gains.kp": 0.3604, "gains.c_sky": 354.4, "gains.c_gnd": -1894.7})]:
    for tau in (0.0, 0.01):
        f = spectral.analyse(overrides={**lanes, **g, "actuator.tau": tau}, road="rational", **kw)
        print(f"{label}: actuator tau {tau} s: rational a_w {f.spectral_aw.mean():.4f}, tyre load {f.spectral_tyre_load_rms.mean():.4f}")
