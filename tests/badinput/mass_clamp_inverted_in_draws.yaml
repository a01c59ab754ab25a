name: bad
model: {t_end: 0.5}
controllers: [afc]
samples:
  n: 64
  ranges: {afc.mass_min: [0, 500], afc.mass_max: [400, 900]}
