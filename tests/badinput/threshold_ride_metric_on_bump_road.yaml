name: bad
model: {t_end: 0.5}
controllers: [pd]
axes:
  vehicle.payload: {values: [0, 100]}
metrics: [e_rms]
plot:
  threshold: {metric: aw, value: 1.0}
