# Tuned by `afcjax tune sweeps/tune_pd_common.yaml` (pd, smoothmax objective 825.767 -> 61.6155).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 3.5217669322429233
    kd: 0.18710406352972966
    ka: 100000.00000000001
