name: bad_front
controller: pd
model: {road: iso8608, t_end: 8}
base:
  disturbance:
    road: {class: C, speed: 20}
batch:
  axes:
    vehicle.payload: [0, 150]
tune: {kp: {}, kd: {}}
front: {objectives: [spectral_aw, spectral_tyre_load_rms], refine: {steps: 0}}
