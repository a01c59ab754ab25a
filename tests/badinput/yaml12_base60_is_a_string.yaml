name: bad
model: {t_end: 0.5}
base: {disturbance: {road: {onset: 1:40}}}
controllers: [pd]
