# Tuned by `afcjax tune sweeps/tune_afc.yaml` (afc, smoothmax objective 1.37739 -> 1.07341).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 0.2141190641248371
    kd: 0.05766710027261849
    ka: 23652.907002643802
    A: 212.44777229972013
    B: 115.78008329080133
