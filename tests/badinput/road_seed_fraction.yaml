name: x
model: {road: iso8608}
controllers: [passive]
axes:
  disturbance.road.seed: [0, 1.5]
