name: bad_front
controller: afc
model: {road: iso8608, t_end: 8}
base:
  disturbance:
    road: {class: C, speed: 20}
batch:
  axes:
    vehicle.payload: [0, 150]
tune: {kp: {}, A: {}, ka: {}}
front: {objectives: [aw, ride_tyre_load_rms]}
