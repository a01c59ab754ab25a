name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {gains.kp: {logspace: [0, 1, 3]}}
