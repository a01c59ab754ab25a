name: bad
controller: pd
tune:
  kd: {init: 0.05}
  kd: {init: 0.1}
