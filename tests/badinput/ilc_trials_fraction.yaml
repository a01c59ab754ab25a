name: x
trials: 2.5
