name: bad
controller: pd
tune: {kp: {init: 0.3, bounds: [3, 0.03]}}
