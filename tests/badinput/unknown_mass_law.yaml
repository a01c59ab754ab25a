name: bad
model: {t_end: 0.5}
controllers: [{controller: afc, mass: adaptive}]
axes: {vehicle.payload: [0, 100]}
