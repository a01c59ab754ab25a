name: x
model: {road: iso8608, t_end: 5}
controllers: [passive]
axes:
  disturbance.road.speed: [10, 20]
