name: bad
model: {t_end: 0.5, dt_save: 1.0e-12}
controllers: [pd]
