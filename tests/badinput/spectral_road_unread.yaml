name: spectral_road_unread
model: {spectral_road: rational}
controllers: [pd]
axes:
  vehicle.payload: [0, 100]
metrics: [e_rms]
