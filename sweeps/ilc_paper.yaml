# The paper's per-trial gains (A_T = 600 kg/m, B_T = 550 kg s/m, Q at 5 Hz) on the paper's scenario,
# 20 trials, read four ways: literally (no window, no forgetting), with the 2 s learning window,
# with forgetting gamma = 0.2, and with both (docs/MODEL.md 8.6).
name: ilc_paper
description: The paper's A_T and B_T over 20 trials, with and without the window and forgetting.
trials: 20
controllers:
  - {controller: afc, label: literal, base: {trial.t_l: 0.0}}
  - {controller: afc, label: window_2s}
  - {controller: afc, label: forgetting_0.2, base: {trial.t_l: 0.0, trial.gamma: 0.2}}
  - {controller: afc, label: window_and_forgetting, base: {trial.gamma: 0.2}}
