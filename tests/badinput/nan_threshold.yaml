name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
plot: {threshold: {metric: e_rms, value: .nan}}
