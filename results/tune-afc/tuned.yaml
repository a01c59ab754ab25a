# Tuned by `afcjax tune sweeps/tune_afc.yaml` (afc, smoothmax objective 1.37739 -> 1.07342).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 0.2141080607847319
    kd: 0.057674238945037704
    ka: 23649.50995772106
    A: 212.90443289437857
    B: 116.95396151956555
