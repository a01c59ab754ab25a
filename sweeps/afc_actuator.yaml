# How much actuator AFC needs: bandwidth 1-100 Hz x saturation 2-12 kN on the paper's scenario
# (3500 N constant load: the steady force F* is 4515 N), for AFC (filtered loop, ILC) and PID.
# The lag alone cannot destabilise the filtered loop (docs/MODEL.md 8.3); any boundary here comes
# from saturation, or from the lag slowing the response.
name: afc_actuator
description: Actuator bandwidth x saturation; AFC (filtered, ILC) and PID.
controllers: [afc, pid]
axes:
  actuator.bandwidth: {logspace: [1, 100, 13]}           # Hz: tau_a = 1 / (2 pi f), 159 ms .. 1.6 ms
  actuator.f_max: {linspace: [2000, 12000, 11]}          # N
metrics: [e_max_after_2s, e_rms, fa_peak, mhat_final]
plot:
  x: actuator.bandwidth
  y: actuator.f_max
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
chunk_size: 143
