name: bad
model: {t_end: 0.5, max_steps: 1000000000000000}
controllers: [pd]
