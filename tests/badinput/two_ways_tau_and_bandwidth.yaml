name: bad
model: {t_end: 0.5}
controllers: [pd]
axes:
  actuator.tau: {values: [0.0, 0.01]}
  actuator.bandwidth: {values: [10, 20]}
