# Tune AFC around PID (Kp, Ki, Kd, Ka, A, B) on the objective and batch of tune_afc.yaml.
name: afc_pid
controller: afc
loop: filtered
mass: ilc
outer: pid
tune:
  kp: {init: 0.3, bounds: [0.03, 3]}
  ki: {init: 0.5, bounds: [0.01, 20]}
  kd: {init: 0.05, bounds: [0.005, 0.5]}
  ka: {init: 29500, bounds: [3000, 100000]}
  A: {init: 600, bounds: [10, 20000]}
  B: {init: 550, bounds: [10, 20000]}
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
