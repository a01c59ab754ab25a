name: x
model: {road: iso8608}
controllers: [passive]
samples: {n: 4, ranges: {disturbance.road.class: [0, 3]}}
