# Ride on a random road: comfort (ISO 2631-1 aw), road holding (dynamic tyre load, lift-off) and
# working space, for passive, PD, hook (skyhook, docs/MODEL.md 9.3) and AFC, over speed x payload on an ISO 8608 class C road.
# The tyre is unilateral: a wheel that would need a pulling tyre leaves the road instead, and
# liftoff_share says for how much of the window. The harmonic force is off; the constant 3500 N
# force and the 0.04 m reference step stay, and their transients are over by t_w = 6 s.
# The window [6, 36] s covers 300 m at the lowest speed; 4 seeds per cell, averaged (reduce: mean).
name: ride
description: Speed 10-40 m/s x payload 0-500 kg on a class C road (unilateral tyre), passive vs PD vs hook vs AFC.
model: {road: iso8608, t_end: 36}
base:
  disturbance:
    harmonic: {on: 0}
    road: {class: C}
  tyre: {unilateral: 1}
controllers: [passive, pd, hook, afc]
axes:
  disturbance.road.speed: {linspace: [10, 40, 7]}   # m/s
  vehicle.payload: {linspace: [0, 500, 6]}          # kg
  disturbance.road.seed: [0, 1, 2, 3]
metrics: [aw, ride_tyre_load_rms, liftoff_share, ride_travel_max, vdv, power_mean]
plot:
  x: disturbance.road.speed
  y: vehicle.payload
  reduce: mean
  ratio_to: passive   # heatmap_<metric>_vs_passive.png: each controller's cells / passive's
