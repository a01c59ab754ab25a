name: x
controllers: [{controller: afc, loop: sampled, mass: fixed}]
axes:
  afc.Ts: [0.001, 0.002]
metrics: [growth_rate]
trajectories: {scenarios: [0]}
