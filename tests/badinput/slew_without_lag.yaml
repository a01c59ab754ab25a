name: x
model: {t_end: 1}
controllers: [pid]
axes:
  actuator.slew: [1.0e4, 1.0e5]
