# The sampled AFC loop's exact stability (docs/MODEL.md 8.5), with no time integration: the
# growth rate sigma = ln(rho) / T_s of the one-period closed-loop map, over M^_0 / m_s x T_s on a
# 200 x 200 grid, the axes of sweeps/afc_mass.yaml. sigma > 0: the loop diverges; a run of 20 s
# shows it only where sigma is large enough (about 0.25 1/s for a factor e^5).
name: afc_mass_linear
description: Sampled AFC loop, mass fixed; exact growth rate over M^_0/m_s x T_s (linear analysis).
controllers:
  - {controller: afc, loop: sampled, mass: fixed, label: afc_sampled_fixed}
axes:
  afc.mass0_ratio: {linspace: [0.1, 3.0, 200]}   # M^_0 / (ms0 + payload)
  afc.Ts: {linspace: [0.0005, 0.005, 200]}       # s
metrics: [growth_rate, wheel_hop_damping]   # max_real_pole and spectral_radius (= exp(growth_rate Ts)): the same map as growth_rate
plot:
  x: afc.mass0_ratio
  y: afc.Ts
  reduce: max
  scale: panel
chunk_size: 8000
