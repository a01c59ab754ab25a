# The headline map with a realistic actuator: payload 0-500 kg x constant force 0-5000 N on the
# paper's scenario (bump-and-hole road, 100 N harmonic force), for PD, PID, LQI and AFC (filtered
# loop, ILC), all at their default gains (docs/MODEL.md 4, 8.4).
#
# Assumptions, stated once:
#  - Actuator: saturation |F_a| <= 10 kN (the command is clipped, then lagged) and a first-order
#    lag of 10 ms (16 Hz bandwidth): a mid-size electro-hydraulic or linear-motor unit for a
#    quarter car. Both are the same for every controller.
#  - Sensors are perfect here (sweeps/afc_sensors.yaml varies them).
#  - LQI measures z_u and z_u' as well as z_s, z_s'; PD, PID and AFC do not.
#  - The capacity line F* = F_max (orange) is where the steady force that holding 0.04 m needs,
#    F* = (F_c + m_p g)(1 + k_s/k_t) + k_s r, reaches 10 kN: beyond it no controller can hold the
#    reference, so integral controllers fail there by construction, and the map shows how each
#    behaves inside it.
name: payload_hw
description: Payload x constant force with a 10 kN, 10 ms actuator; PD, PID, LQI, hook and AFC.
base:
  actuator: {f_max: 10000.0, tau: 0.01}
controllers: [pd, pid, lqi, hook, afc]
axes:
  vehicle.payload: {linspace: [0, 500, 26]}               # kg on top of the 290 kg body
  disturbance.constant.force: {linspace: [0, 5000, 26]}   # N, downward
metrics: [e_max_after_2s, e_rms, e_ss, fa_peak, travel_max]
plot:
  x: vehicle.payload
  y: disturbance.constant.force
  reduce: max
  threshold: {metric: e_max_after_2s, value: 0.005}      # 5 mm tracking band
  capacity: true
chunk_size: 1024
