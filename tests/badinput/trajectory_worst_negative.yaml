name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
trajectories: {worst: {metric: e_rms, n: -1}}
