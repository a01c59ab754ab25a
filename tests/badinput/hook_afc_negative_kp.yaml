name: hook_afc_negative_kp
controllers:
  - {controller: afc, outer: hook, base: {gains.kp: -0.3}}
axes:
  vehicle.payload: [0, 100]
metrics: [e_rms]
