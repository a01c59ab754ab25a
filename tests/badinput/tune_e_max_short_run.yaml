name: bad
controller: pd
model: {t_end: 1.5}
tune:
  kp: {init: 0.3, bounds: [0.1, 1.0]}
objective: {weights: {e_max_after_2s: 1.0}}
