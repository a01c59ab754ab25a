name: bad
model: {t_end: 0.5}
base: {vehicle: {ks: .nan}}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
