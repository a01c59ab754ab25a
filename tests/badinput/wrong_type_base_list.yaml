name: bad
model: {t_end: 0.5}
base: [1, 2]
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
