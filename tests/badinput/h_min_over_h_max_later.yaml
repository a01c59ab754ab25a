name: bad
model: {t_end: 0.5}
base: {solver: {h_max: 0.005}}
controllers: [pd]
axes: {solver.h_min: [0.0, 0.01]}
