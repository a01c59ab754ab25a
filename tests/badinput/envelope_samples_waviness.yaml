name: envelope_samples_waviness
controllers: [pd]
samples: {n: 8, ranges: {disturbance.road.waviness: [1.5, 3.0]}}
metrics: [envelope_efficiency_aw]
