name: x
trials: 3
model: {t_end: 2.0}
controllers: [{controller: afc, mass: ilc-trial}]
axes:
  trial.gamma: {values: [0, 0.1]}
  vehicle.payload: {values: [0, 100]}
plot:
  threshold: {metric: fa_peak, value: 100}
