# Tune hook (Kp, Ka and the skyhook damping c_sky; docs/MODEL.md 9.3) on the objective and batch of
# tune_pd.yaml. c_gnd stays 0: gains are tuned in log space, which a possibly-zero or signed gain
# does not fit. As for PD, only Ka*Kp matters for the position term, so Ka and Kp trade off.
name: hook
controller: hook
tune:
  kp: {init: 0.3, bounds: [0.01, 30]}
  ka: {init: 29500, bounds: [5000, 100000]}
  c_sky: {init: 1475, bounds: [30, 150000]}   # K_a K_d at the paper's gains: the start is PD's point
objective:
  weights: {itae: 1.0, accel_rms: 0.1}      # m s^2 and m/s^2
  limits: {fa_peak: 15000}                   # N: soft limit on the actuator's peak force
  penalty: 100
  aggregate: smoothmax
  temperature: 0.5
batch:
  axes:
    vehicle.payload: {linspace: [0, 500, 3]}
    disturbance.constant.force: {linspace: [0, 5000, 3]}
optimizer: {name: adam, learning_rate: 0.15, steps: 40, tol: 1.0e-5}
