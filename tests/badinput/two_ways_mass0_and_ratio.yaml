name: bad
model: {t_end: 0.5}
controllers: [afc]
axes:
  afc.mass0: {values: [250, 300]}
  afc.mass0_ratio: {values: [0.8, 1.2]}
