name: x
model: {road: iso8608}
controllers: [passive]
axes:
  disturbance.road.speed: [0, 10]
