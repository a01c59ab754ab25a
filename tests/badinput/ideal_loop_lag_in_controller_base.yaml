name: bad
model: {t_end: 0.5}
controllers: [{controller: afc, loop: ideal, base: {actuator: {tau: 0.02}}}]
axes: {vehicle.payload: [0, 100]}
