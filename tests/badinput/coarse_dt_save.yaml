name: bad
model: {t_end: 0.5, dt_save: 0.01}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
