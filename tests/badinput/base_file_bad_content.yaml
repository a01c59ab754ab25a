name: bad
model: {t_end: 0.5}
controllers: [{controller: pd, base_file: included_gains_bad.yaml.txt}]
