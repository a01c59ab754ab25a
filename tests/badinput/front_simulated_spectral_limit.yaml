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
front: {objectives: [aw, ride_tyre_load_rms], limits: {spectral_force_rms: 3300}}
