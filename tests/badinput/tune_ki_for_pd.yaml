name: bad
controller: pd
tune: {ki: {init: 0.5}}
