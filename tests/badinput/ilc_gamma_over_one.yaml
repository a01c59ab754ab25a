name: x
trials: 5
axes:
  trial.gamma: [0.0, 0.5, 1.5]
