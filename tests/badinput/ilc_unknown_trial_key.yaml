name: x
trials: 5
base:
  trial: {alpha: 0.3}
