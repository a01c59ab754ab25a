name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {gains.kp: [0.3, .inf]}
