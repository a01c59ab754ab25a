name: x
controllers: [passive]
axes:
  stops.gap: [-0.1, 0.1]
