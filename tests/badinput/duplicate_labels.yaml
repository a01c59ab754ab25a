name: bad
model: {t_end: 0.5}
controllers: [pd, pd]
axes: {vehicle.payload: [0, 100]}
