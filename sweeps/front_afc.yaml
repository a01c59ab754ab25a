# Trade-off front (docs/MODEL.md 9.4) of AFC around PD (filtered loop; the tuning holds M^ at M^_0, as the linear loop does): comfort (a_w) against road holding (dynamic
# tyre load / F_st) on the rational class C road at 20 m/s, mean over payloads 0/150/300 kg, with
# the travel RMS held to the passive car's worst lane (10.4 mm) and the actuator's force RMS to
# 3.3 kN (10 kN peak at 3 sigma). Every point is re-simulated on a held-out set: payloads 0/200/400
# kg, 10 and 30 m/s, classes B and D, unilateral tyre, bump stops at 8 cm, a 10 kN actuator with a
# 10 ms lag; the validation runs AFC with its learned M^ (mass: ilc). Run: python -m afcjax.tune sweeps/front_afc.yaml (results/tune-front_afc/).
name: front_afc
controller: afc
loop: filtered
mass: ilc
tune:
  kp: {init: 0.3, bounds: [0.001, 30]}
  kd: {init: 0.05, bounds: [0.001, 5]}
  afc.tau_f: {init: 0.005, bounds: [0.0005, 0.05]}   # s
base:
  disturbance:
    constant: {on: 0}
    harmonic: {on: 0}
    road: {class: C, speed: 20}
batch:
  axes:
    vehicle.payload: [0, 150, 300]
front:
  objectives: [spectral_aw, spectral_tyre_load_rms]
  limits: {spectral_travel_rms: 0.0104, spectral_force_rms: 3300}
  weights: 16
  validate:
    base:
      tyre: {unilateral: 1}
      stops: {gap: 0.08}
      actuator: {f_max: 10000, tau: 0.01}
    axes:
      vehicle.payload: [0, 200, 400]
      disturbance.road.speed: [10, 30]
      disturbance.road.class: [B, D]
optimizer: {name: lbfgs, steps: 200}
