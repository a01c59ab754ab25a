name: spectral_rational_waviness
model: {spectral_road: rational}
controllers: [pd]
axes:
  disturbance.road.waviness: [2.0, 2.5]
metrics: [spectral_aw]
