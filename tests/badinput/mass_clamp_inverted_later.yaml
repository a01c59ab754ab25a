name: bad
model: {t_end: 0.5}
base: {afc: {mass_min: 200}}
controllers: [afc]
axes:
  vehicle.payload: [0, 100]
  afc.mass_max: [1000, 100]
