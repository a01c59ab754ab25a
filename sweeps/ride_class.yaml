# Road class x speed for passive, hook and AFC. With a bilateral tyre and no stops every ride metric
# of a linear loop scales by exactly 2 per class (docs/MODEL.md 8.2), so this map uses the
# unilateral tyre and bump stops 8 cm from the nominal equilibrium, which make it nonlinear: the
# wheel leaves the road, and the stops take the travel beyond the gap. The constant force is off
# here (with it, passive would rest on its stops: 3500 N sags the spring 0.19 m), so the map is
# ride alone. 4 seeds per cell, averaged.
name: ride_class
description: ISO 8608 class A-E x speed 10-40 m/s, unilateral tyre, bump stops at 8 cm; passive vs hook vs AFC.
model: {road: iso8608, t_end: 36}
base:
  disturbance:
    constant: {on: 0}
    harmonic: {on: 0}
  tyre: {unilateral: 1}
  stops: {gap: 0.08, k: 200000}
controllers: [passive, hook, afc]
axes:
  disturbance.road.class: [A, B, C, D, E]
  disturbance.road.speed: {linspace: [10, 40, 7]}
  disturbance.road.seed: [0, 1, 2, 3]
metrics: [aw, ride_tyre_load_rms, liftoff_share, ride_travel_max]
plot:
  x: disturbance.road.class
  y: disturbance.road.speed
  reduce: mean
  ratio_to: passive   # heatmap_<metric>_vs_passive.png: each controller's cells / passive's
