name: x
model: {road: iso8608}
controllers: [passive]
axes:
  disturbance.road.class: {linspace: [0, 3, 4]}
