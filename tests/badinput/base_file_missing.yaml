name: bad
model: {t_end: 0.5}
controllers: [{controller: pd, base_file: no_such_gains.yaml}]
