# Harmonic disturbance map: amplitude x frequency of the downward sinusoidal force on the body.
name: harmonic
description: Harmonic force 0-2000 N x 0.5-20 Hz on top of the paper's scenario, PD vs AFC.
controllers: [pd, afc]
axes:
  disturbance.harmonic.amplitude: {linspace: [0, 2000, 30]}   # N
  disturbance.harmonic.freq: {logspace: [0.5, 20, 30]}        # Hz
metrics: [e_max_after_2s, accel_rms]
plot:
  x: disturbance.harmonic.freq
  y: disturbance.harmonic.amplitude
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
chunk_size: 900
