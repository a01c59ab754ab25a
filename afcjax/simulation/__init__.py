"""Integrating the model in batches: afcjax's own Dormand-Prince solver, the compiled batched
`simulate`, the per-scenario metrics of a solution, and the split across local devices.
Builds on afcjax.physics only."""
