name: bad
model: {t_end: 0.5}
controllers: [pd]
samples: {n: 4, seed: -1, ranges: {vehicle.payload: [0, 500]}}
