name: x
trials: 0
