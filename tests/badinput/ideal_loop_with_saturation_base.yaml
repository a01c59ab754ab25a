name: bad
model: {t_end: 0.5}
base: {actuator: {f_max: 3000}}
controllers: [{controller: afc, loop: ideal}]
axes: {vehicle.payload: [0, 100]}
