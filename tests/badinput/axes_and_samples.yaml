name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
samples: {n: 4, ranges: {vehicle.payload: [0, 500]}}
