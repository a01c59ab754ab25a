name: bad
model: {t_end: 0.5}
base: {vehicle: {mass: 300}}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
