name: x
controllers: [afc]
axes:
  sensors.bandwidth: [50, 500]
