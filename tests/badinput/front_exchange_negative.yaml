name: bad_front
controller: pd
base:
  disturbance:
    road: {class: C, speed: 20}
batch:
  axes:
    vehicle.payload: [0, 150]
tune: {kp: {}, kd: {}}
front: {objectives: [spectral_aw, spectral_tyre_load_rms], exchange: -1}
