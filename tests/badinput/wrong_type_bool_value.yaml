name: bad
model: {t_end: 0.5}
base: {vehicle: {payload: true}}
controllers: [pd]
