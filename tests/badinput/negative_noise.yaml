name: x
controllers: [pid]
axes:
  sensors.position_noise: [0, -0.001]
