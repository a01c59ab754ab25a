name: x
model: {t_end: 1}
controllers: [pid]
axes:
  actuator.bandwidth: [0, 10]
