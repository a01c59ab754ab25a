name: tune_spectral_road
controller: pd
model: {spectral_road: rational}
tune:
  kp: {init: 0.3, bounds: [0.03, 3]}
objective:
  weights: {itae: 1.0}
batch:
  axes:
    vehicle.payload: [0, 250]
