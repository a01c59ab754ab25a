# The payload map again, with the tuned gains beside the paper's. The tuned gains are read from
# the files the tuner writes (base_file:), so this map always uses the committed ones:
#   afcjax tune sweeps/tune_pd.yaml && afcjax tune sweeps/tune_afc.yaml && afcjax sweep sweeps/tuned.yaml
name: tuned
description: Paper gains vs tuned gains, payload 0-500 kg x constant force 0-5000 N.
controllers:
  - pd
  - {controller: pd, label: pd_tuned, base_file: ../results/tune-pd/tuned.yaml}
  - afc
  - {controller: afc, label: afc_tuned, base_file: ../results/tune-afc/tuned.yaml}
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
