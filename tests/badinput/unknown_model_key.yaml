name: bad
model: {t_stop: 0.5}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
