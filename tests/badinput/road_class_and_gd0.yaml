name: x
model: {road: iso8608}
base: {disturbance: {road: {gd0: 1.0e-4}}}
controllers: [passive]
axes:
  disturbance.road.class: [A, B]
