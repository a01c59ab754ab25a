name: bad
model: {t_end: 0.5}
controllers: [pd]
axes:
  vehicle.payload: {values: [0, 100]}
  disturbance.constant.force: {values: [0, 1000]}
plot: {stability: "yes"}
