name: bad
model: {t_end: 0.5}
controllers: [afc]
axes: {afc.mass0_ratio: [1.0, 0.0]}
