name: bad
model: {t_end: 0.5}
controllers:
  - {controller: pd, loop: sampled}
