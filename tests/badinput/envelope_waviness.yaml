name: envelope_waviness
base:
  disturbance: {road: {waviness: 3.0}}
controllers: [passive]
axes:
  vehicle.payload: [0, 100]
metrics: [envelope_efficiency]
