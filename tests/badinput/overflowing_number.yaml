name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: [0, 1.0e400]}
