name: bad
controller: pd
tune: {kp: {init: 0.3}}
optimizer: {learning_rate: .inf}
