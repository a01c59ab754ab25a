# Tuned by `afcjax tune sweeps/tune_pd.yaml` (pd, smoothmax objective 81.5796 -> 4.98641).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 4.134908377486686
    kd: 0.06519286431195728
    ka: 91389.67773934669
