name: x
model: {road: sine}
controllers: [pd]
axes:
  disturbance.road.freq: [1, -2]
