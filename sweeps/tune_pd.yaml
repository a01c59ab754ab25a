# Tune PD (Kp, Kd, Ka) to track the 0.04 m step robustly over payload 0-500 kg and constant
# force 0-5000 N, on the paper's bump-and-hole road. Note: for PD only Ka*Kp and Ka*Kd
# matter, so Ka and Kp trade off; bounds keep the search finite.
name: pd
controller: pd
tune:
  kp: {init: 0.3, bounds: [0.01, 30]}
  kd: {init: 0.05, bounds: [0.001, 5]}
  ka: {init: 29500, bounds: [5000, 100000]}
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
