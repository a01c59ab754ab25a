name: bad
model: {t_end: 0.5}
controllers: [pd]
samples: {n: 100000000, ranges: {vehicle.payload: [0, 500]}}
