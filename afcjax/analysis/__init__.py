"""What is computed from the simulated or linearised loops, pure JAX: spectral ride metrics and
stationary covariances, the tuning objective, trade-off fronts and the trial loop of iterative
learning. Builds on afcjax.physics, afcjax.simulation and afcjax.linear."""
