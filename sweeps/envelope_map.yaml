# How close each controller comes to the LQ envelope (docs/MODEL.md 9.2), with no time
# integration: spectral ride metrics on the rational class C road (9.1) and the envelope
# efficiency eta = sigma_a* / sigma_a at each controller's own tyre load and travel, over
# speed x payload. eta = 1 is the best any causal controller can do on this road; afcjax's laws
# use less information, so eta <= 1 everywhere. AFC uses a fixed M^ = M^_0 (the linear loop of 8.5).
name: envelope_map
description: Envelope efficiency of passive, PD, PID, LQI, hook and AFC over speed 10-30 m/s x payload 0-300 kg (class C).
model: {spectral_road: rational}
base:
  disturbance:
    road: {class: C}
controllers:
  - passive
  - pd
  - pid
  - lqi
  - hook
  - {controller: afc, mass: fixed, label: afc}
axes:
  disturbance.road.speed: {linspace: [10, 30, 9]}   # m/s
  vehicle.payload: {linspace: [0, 300, 7]}          # kg
metrics: [envelope_efficiency, envelope_efficiency_aw, spectral_aw, spectral_tyre_load_rms, spectral_travel_rms]
plot:
  x: disturbance.road.speed
  y: vehicle.payload
  scale: shared   # one colour scale for every controller: AFC near 0.3 against 0.7-0.9 is the point
