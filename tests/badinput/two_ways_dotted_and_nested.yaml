name: bad
model: {t_end: 0.5}
controllers: [afc]
base:
  afc.mass0: 300
  afc: {mass0: 250}
