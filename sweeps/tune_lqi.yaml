# Tune LQI's weights q1..q5 (r_u fixed: only Q/R matters) on the objective and batch of
# tune_afc.yaml. LQI measures the wheel's z_u and z_u' as well, which PD, PID and AFC do not.
name: lqi
controller: lqi
tune:
  q1: {init: 1.0e4, bounds: [10, 1.0e8]}
  q2: {init: 100, bounds: [0.1, 1.0e6]}
  q3: {init: 100, bounds: [0.01, 1.0e7]}
  q4: {init: 1, bounds: [0.001, 1.0e5]}
  q5: {init: 1.0e5, bounds: [10, 1.0e9]}
objective:
  weights: {itae: 10.0, accel_rms: 0.01}
  limits: {fa_peak: 15000}
  penalty: 100
  aggregate: smoothmax
  temperature: 0.05
batch:
  axes:
    vehicle.payload: {linspace: [0, 500, 3]}
    disturbance.constant.force: {linspace: [0, 5000, 3]}
optimizer: {name: adam, learning_rate: 0.2, steps: 30, tol: 1.0e-5}
