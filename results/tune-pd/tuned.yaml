# Tuned by `afcjax tune sweeps/tune_pd.yaml` (pd, smoothmax objective 81.5796 -> 4.98641).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 4.134908377793108
    kd: 0.06519286382670349
    ka: 91389.67774275666
