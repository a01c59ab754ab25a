name: spectral_road_envelope_only
model: {spectral_road: band}
controllers: [pd]
axes:
  vehicle.payload: [0, 100]
metrics: [envelope_efficiency]
