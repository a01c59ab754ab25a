name: x
trials: 5
metrics: [e_rms]
