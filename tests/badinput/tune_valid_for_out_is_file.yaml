name: bad
controller: pd
model: {t_end: 0.5}
tune: {kp: {init: 0.3}}
