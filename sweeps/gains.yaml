# Gain map: Kp x Kd for PD and AFC on the paper's scenario.
name: gains
description: PD gains Kp 0.05-2 x Kd 0.005-0.5 (log-spaced), PD vs AFC (filtered loop, ILC).
controllers: [pd, afc]
axes:
  gains.kp: {logspace: [0.05, 2.0, 32]}    # command per metre of error (x Ka = 29500 N/m)
  gains.kd: {logspace: [0.005, 0.5, 32]}   # s
metrics: [e_max_after_2s, accel_rms, fa_peak]
plot:
  x: gains.kp
  y: gains.kd
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
  stability: true   # the linearised loop's edge (AFC with M^ fixed at m_s: unstable in 176 of the 1 024 cells)
# chunk_size: not set, so each machine picks its own (1 024 scenarios per CPU device, 32 768 per GPU)
