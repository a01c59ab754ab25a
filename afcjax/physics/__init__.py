"""The quarter car (docs/MODEL.md sections 1-4, 8): declared parameters, control laws, roads,
sensors and the vector field. Imports nothing else of afcjax: every other layer builds on it."""
