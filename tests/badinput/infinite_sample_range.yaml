name: bad
model: {t_end: 0.5}
controllers: [afc]
samples: {n: 4, ranges: {afc.mass_min: [-.inf, 100]}}
