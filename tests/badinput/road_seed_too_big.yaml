name: x
model: {road: iso8608}
controllers: [passive]
base: {disturbance: {road: {seed: 20000000}}}
