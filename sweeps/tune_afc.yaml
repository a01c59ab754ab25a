# Tune AFC + PD with ILC (Kp, Kd, Ka, A, B), robust over payload 0-500 kg and constant force
# 0-5000 N, on the paper's scenario (filtered AFC loop).
name: afc
controller: afc
loop: filtered
mass: ilc
tune:
  kp: {init: 0.3, bounds: [0.03, 3]}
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
