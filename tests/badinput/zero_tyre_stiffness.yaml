name: bad
model: {t_end: 0.5}
base: {vehicle: {kt: 0}}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
