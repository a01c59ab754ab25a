name: bad
model: {t_end: 0.5, road: cobbles}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
