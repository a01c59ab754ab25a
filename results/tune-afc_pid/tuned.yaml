# Tuned by `afcjax tune sweeps/tune_afc_pid.yaml` (afc, smoothmax objective 1.73497 -> 1.40697).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 0.29315044300567
    ki: 0.2450633986441412
    kd: 0.05316767559422356
    ka: 22214.231641666338
    A: 107.46426570388866
    B: 271.8357712592902
