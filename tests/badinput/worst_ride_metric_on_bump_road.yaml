name: bad
model: {t_end: 0.5}
controllers: [pd]
axes:
  vehicle.payload: {values: [0, 100]}
metrics: [e_rms]
trajectories:
  worst: {metric: vdv, n: 1}
