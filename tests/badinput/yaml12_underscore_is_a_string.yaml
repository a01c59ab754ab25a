name: bad
model: {t_end: 0.5}
base: {vehicle: {payload: 1_000}}
controllers: [pd]
