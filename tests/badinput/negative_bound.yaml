name: bad
model: {t_end: 0.5}
controllers: [pd]
axes: {bounds.suspension_travel: [1.0, -0.1]}
