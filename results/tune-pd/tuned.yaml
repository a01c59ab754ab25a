# Tuned by `afcjax tune sweeps/tune_pd.yaml` (pd, smoothmax objective 81.5796 -> 4.98641).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 4.134908360871377
    kd: 0.0651928625971944
    ka: 91389.67757793963
