# Tuned by `afcjax tune sweeps/tune_afc.yaml` (afc, smoothmax objective 1.37739 -> 1.07342).
# Paste this base: block into a sweep file.
base:
  gains:
    kp: 0.2141080607144933
    kd: 0.057674238962234045
    ka: 23649.50995638615
    A: 212.90443300837822
    B: 116.95396152714372
