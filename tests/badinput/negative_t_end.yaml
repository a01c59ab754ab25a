name: bad
model: {t_end: -1}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
