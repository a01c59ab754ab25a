# Stability band of the digital (sampled, zero-order-hold) AFC loop with a fixed mass estimate.
# M^_0 / m_s from 0.1 to 3 (29-870 kg at zero payload) x sample period 0.5-5 ms.
# Expect failure as M^_0 approaches ~2 m_s (faster at long T_s) and poorer tracking at very small M^_0.
name: afc_mass
description: Sampled AFC loop, mass fixed; estimated-mass ratio x sample period.
controllers:
  - {controller: afc, loop: sampled, mass: fixed, label: afc_sampled_fixed}
axes:
  afc.mass0_ratio: {linspace: [0.1, 3.0, 30]}   # M^_0 / (ms0 + payload)
  afc.Ts: {linspace: [0.0005, 0.005, 19]}       # s
metrics: [e_max_after_2s, e_rms]
plot:
  x: afc.mass0_ratio
  y: afc.Ts
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
  stability: true   # the exact one-period analysis's edge (growth rate 0) over the simulated map
chunk_size: 570
trajectories: {worst: {metric: e_max_after_2s, n: 3}, scenarios: [285]}   # 285: M^_0/m_s = 1.6, T_s = 0.5 ms
