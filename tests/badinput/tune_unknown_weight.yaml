name: bad
controller: pd
tune: {kp: {init: 0.3}}
objective: {weights: {comfort: 1}}
