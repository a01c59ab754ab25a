# Tuned by `afcjax tune sweeps/tune_afc.yaml` (afc, smoothmax objective 1.37739 -> 1.0734).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 0.2141677012842531
    kd: 0.0576804620936104
    ka: 23651.052324910015
    A: 212.61368406719552
    B: 115.63785537690391
