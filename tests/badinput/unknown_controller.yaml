name: bad
model: {t_end: 0.5}
controllers: [pd, lqr]
axes: {vehicle.payload: [0, 100]}
