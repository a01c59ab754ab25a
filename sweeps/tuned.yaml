# The payload map again, with the tuned gains beside the paper's.
# Gains copied from results/tune-pd/tuned.yaml and results/tune-afc/tuned.yaml
# (regenerate with `afcjax tune sweeps/tune_pd.yaml` / `sweeps/tune_afc.yaml`, then update here).
name: tuned
description: Paper gains vs tuned gains, payload 0-500 kg x constant force 0-5000 N.
controllers:
  - pd
  - {controller: pd, label: pd_tuned, base: {gains: {kp: 4.134908, kd: 0.065193, ka: 91389.68}}}
  - afc
  - {controller: afc, label: afc_tuned, base: {gains: {kp: 0.214108, kd: 0.057674, ka: 23649.51, A: 212.9044, B: 116.954}}}
axes:
  vehicle.payload: {linspace: [0, 500, 25]}
  disturbance.constant.force: {linspace: [0, 5000, 25]}
metrics: [e_max_after_2s, itae]
plot:
  x: vehicle.payload
  y: disturbance.constant.force
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}
chunk_size: 626
