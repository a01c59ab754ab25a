name: bad
model: {t_end: 0.5}
controllers: [pd, {controller: afc, loop: ideal}]
axes: {actuator.tau: [0.0, 0.01]}
