name: bad
model: {t_end: 0.5}
controllers: [{controller: afc, loop: digital}]
axes: {vehicle.payload: [0, 100]}
