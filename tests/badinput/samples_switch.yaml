name: bad
model: {t_end: 0.5}
controllers: [pd]
samples:
  n: 4
  ranges:
    tyre.unilateral: [0, 1]
