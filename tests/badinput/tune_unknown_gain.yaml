name: bad
controller: pd
tune: {A: {init: 600}}
