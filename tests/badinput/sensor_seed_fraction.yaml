name: x
controllers: [afc]
axes:
  sensors.seed: [1, 2.5]
