name: x
trials: 5
base:
  trial: {f_Q: 80}
