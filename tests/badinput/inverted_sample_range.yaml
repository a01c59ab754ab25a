name: bad
model: {t_end: 0.5}
controllers: [pd]
samples: {n: 4, ranges: {vehicle.payload: [500, 0]}}
