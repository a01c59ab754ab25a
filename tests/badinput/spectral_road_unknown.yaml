name: spectral_road_unknown
model: {spectral_road: lorentzian}
controllers: [pd]
axes:
  vehicle.payload: [0, 100]
metrics: [spectral_aw]
