name: x
model: {t_end: 1}
controllers: [{controller: afc, loop: ideal}]
base:
  sensors: {accel_bias: 0.5}
