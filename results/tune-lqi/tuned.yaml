# Tuned by `afcjax tune sweeps/tune_lqi.yaml` (lqi, smoothmax objective 8.952 -> 1.54138).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    q1: 37492.93641300598
    q2: 5.448071450432927
    q3: 5.38688081831309
    q4: 0.05248583829917847
    q5: 8585472.59239581
