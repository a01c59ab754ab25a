# Tune PID (Kp, Ki, Kd, Ka) on the objective and batch of tune_afc.yaml: robust over payload
# 0-500 kg and constant force 0-5000 N on the paper's scenario, ideal actuator.
name: pid
controller: pid
tune:
  kp: {init: 0.3, bounds: [0.03, 3]}
  ki: {init: 0.5, bounds: [0.01, 20]}
  kd: {init: 0.05, bounds: [0.005, 0.5]}
  ka: {init: 29500, bounds: [3000, 100000]}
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
optimizer: {name: adam, learning_rate: 0.1, steps: 30, tol: 1.0e-5}
