name: bad
model: {t_end: 0.5}
base: {disturbance: {harmonic: {on: yes}}}
controllers: [pd]
