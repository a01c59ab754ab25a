name: x
controllers: [pd]
axes:
  vehicle.payload: [0, 100]
metrics: [aw]
