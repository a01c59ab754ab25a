name: bad_front
controller: pd
batch:
  axes:
    vehicle.payload: [0, 150]
tune: {kp: {}, kd: {}}
front: {objectives: [aw, ride_tyre_load_rms]}
