name: x
model: {road: iso8608}
controllers: [passive]
base: {disturbance: {road: {gd0: -1.0e-4}}}
