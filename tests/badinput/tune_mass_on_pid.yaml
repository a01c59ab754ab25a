name: bad
controller: pid
mass: fixed
model: {t_end: 1.0}
tune:
  kp: {init: 0.3, bounds: [0.1, 1.0]}
objective: {weights: {itae: 1.0}}
