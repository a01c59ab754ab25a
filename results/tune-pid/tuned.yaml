# Tuned by `afcjax tune sweeps/tune_pid.yaml` (pid, smoothmax objective 26.9446 -> 1.56105).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 3.0000000000000004
    ki: 3.2171558875432225
    kd: 0.3666642379558354
    ka: 100000.00000000001
