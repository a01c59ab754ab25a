# Tuned by `afcjax tune sweeps/tune_hook.yaml` (hook, smoothmax objective 81.5796 -> 5.00445).
# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste
# its base: block.
base:
  gains:
    kp: 4.1134228885964195
    ka: 91077.07976322559
    c_sky: 6782.4459928209735
