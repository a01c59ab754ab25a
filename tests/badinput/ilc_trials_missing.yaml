name: x
axes:
  trial.gamma: [0.0, 0.1]
