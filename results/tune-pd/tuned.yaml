# Tuned by `afcjax tune sweeps/tune_pd.yaml` (pd, smoothmax objective 81.5796 -> 4.98641).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 4.134908368638047
    kd: 0.06519287628025376
    ka: 91389.67763130864
