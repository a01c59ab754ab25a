name: hook_afc_without_kp
controllers:
  - {controller: afc, outer: hook}
axes:
  gains.kp: [0.3, 0.0]
metrics: [e_rms]
