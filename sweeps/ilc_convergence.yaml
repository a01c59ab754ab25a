# Iteration-domain learning (mass: ilc-trial, docs/MODEL.md 8.6) on the paper's scenario: the per-trial
# gain A_T (B_T at the paper's 550 kg s/m) x the forgetting factor gamma, 20 trials, Q at 5 Hz.
# Two readings of the law: learning only after t_l = 2 s (the default window), and the law read
# literally (t_l = 0), which also learns from the step's transient. Expected: the literal law
# integrates the transient from trial to trial and diverges unless gamma is large enough; the
# window keeps M^ near 290 kg up to A_T of about 1e4, beyond which learning runs away.
name: ilc_convergence
description: A_T x gamma over 20 trials, with and without the 2 s learning window.
trials: 20
controllers:
  - {controller: afc, label: window_2s}
  - {controller: afc, label: literal, base: {trial.t_l: 0.0}}
axes:
  trial.A_T: {logspace: [100, 100000, 13]}     # kg/m
  trial.gamma: [0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5]
plot:
  x: trial.A_T
  y: trial.gamma
  threshold: {metric: e_max_after_2s, value: 0.0017}
