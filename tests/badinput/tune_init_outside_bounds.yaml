name: bad
controller: pd
tune: {kp: {init: 5, bounds: [0.03, 3]}}
