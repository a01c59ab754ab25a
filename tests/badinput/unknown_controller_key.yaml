name: bad
model: {t_end: 0.5}
controllers: [{controller: afc, gain: 2}]
axes: {vehicle.payload: [0, 100]}
