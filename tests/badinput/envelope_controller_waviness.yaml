name: envelope_controller_waviness
controllers:
  - pd
  - {controller: passive, base: {disturbance.road.waviness: 2.5}}
axes:
  vehicle.payload: [0, 100]
metrics: [envelope_efficiency]
