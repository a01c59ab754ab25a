# Headline robustness map: where do PD and AFC still track the 0.04 m reference?
# Base is the paper's scenario (bump-and-hole road, 3500 N constant + 100 N harmonic force).
name: payload
description: Payload 0-500 kg x constant force 0-5000 N, PD vs AFC (filtered loop, ILC).
base:
  solver: {rtol: 1.0e-6, atol: 1.0e-9}   # the sweep/API default tolerances
controllers: [pd, afc]
axes:
  vehicle.payload: {linspace: [0, 500, 50]}               # kg on top of the 290 kg body
  disturbance.constant.force: {linspace: [0, 5000, 50]}   # N, downward
metrics: [e_max_after_2s, e_rms]
plot:
  x: vehicle.payload
  y: disturbance.constant.force
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}      # 5 mm tracking band
# chunk_size: not set, so each machine picks its own (1 024 scenarios per CPU device, 32 768 per GPU)
