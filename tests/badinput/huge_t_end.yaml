name: bad
model: {t_end: 1.0e9}
controllers: [pd]
