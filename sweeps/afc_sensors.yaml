# A real accelerometer in AFC's loop: bias x noise RMS on the paper's scenario, for AFC with a
# fixed mass estimate, AFC with ILC (the paper's), and PID (which reads no accelerometer: its
# rows repeat, and the warning for that is intended; it is the baseline an engineer would try).
# Continuous-loop noise is band-limited to 50 Hz (docs/MODEL.md 8.3), one realisation (seed 0).
# Expected: with mass fixed the error is M^ b_a / (K_a K_p), linear in the bias and symmetric in
# its sign; under ILC a positive bias makes M^ grow and a negative one makes it decay, so the
# map is asymmetric; trajectories.png shows M^(t) at bias -1, 0 and +1 m/s^2 without noise.
name: afc_sensors
description: Accelerometer bias x noise RMS; AFC (fixed mass, ILC) and PID.
controllers:
  - {controller: afc, mass: fixed, label: afc_fixed}
  - {controller: afc, mass: ilc, label: afc_ilc}
  - pid
axes:
  sensors.accel_bias: {linspace: [-1.0, 1.0, 21]}    # m/s^2
  sensors.accel_noise: {linspace: [0.0, 2.0, 11]}    # m/s^2 RMS
metrics: [e_max_after_2s, e_rms, mhat_final, mhat_max, mhat_min, fa_rms]
plot:
  x: sensors.accel_bias
  y: sensors.accel_noise
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
chunk_size: 231
trajectories: {scenarios: [0, 110, 220]}   # no noise, bias -1, 0 and +1 m/s^2: M^(t) under each
