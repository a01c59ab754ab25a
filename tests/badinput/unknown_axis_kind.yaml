name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: {range: [0, 100]}}
