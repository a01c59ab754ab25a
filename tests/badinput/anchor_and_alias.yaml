name: bad
model: {t_end: 0.5}
base: &b {vehicle: {payload: 10}}
controllers: [{controller: pd, base: *b}]
axes: {vehicle.payload: [0, 100]}
