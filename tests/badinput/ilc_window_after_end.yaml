name: x
trials: 5
model: {t_end: 10}
axes:
  trial.t_l: [0.0, 12.0]
