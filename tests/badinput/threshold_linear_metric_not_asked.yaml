name: bad
model: {t_end: 0.5}
controllers: [pd]
axes:
  vehicle.payload: {values: [0, 100]}
metrics: [e_rms]
plot:
  threshold: {metric: max_real_pole, value: 0.0}
