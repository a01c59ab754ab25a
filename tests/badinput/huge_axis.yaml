name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: {linspace: [0, 500, 100000000000]}}
