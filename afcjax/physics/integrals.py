"""The integral metrics' integrands, declared once (docs/MODEL.md sections 5 and 8.2).

Each integral is a quadrature row of the state, integrated with the physics by the same
Dormand-Prince steps and left out of the error norm. model.layout gives each its own row (in
blocks of 8), model.vector_field_inputs evaluates the integrands, metrics.compute reads the
rows by name. These are the shared integrands; a metric that needs one of its own declares it
with the metric (metrics.Metric.integrals), and metrics.rebuild adds it here after these.
"""
from __future__ import annotations

from typing import Callable, NamedTuple

import jax.numpy as jnp


class Signals(NamedTuple):
    """What an integrand may read, at one time t of one lane."""
    t: object  # s
    e: object  # tracking error r - z_s, m
    a_s: object  # body acceleration z_s'', m/s^2
    fa: object  # actuator force, N
    ft: object  # tyre force k_t (z_u - z_r) as the wheel feels it (floored under a unilateral tyre), N
    lifted: object  # 1 where the free tyre force exceeds the nominal static load (the wheel is off the road)
    travel: object  # suspension travel z_s - z_u, m
    rel_speed: object  # z_s' - z_u', m/s
    t_end: float  # s
    aw2: object = None  # Wk-weighted acceleration squared (ride states only), (m/s^2)^2


class Integral(NamedTuple):
    name: str
    integrand: Callable  # (Signals) -> array


# Over the whole run [0, t_end].
BUILT_IN_RUN = (
    Integral("e2", lambda s: s.e**2),
    Integral("t_abs_e", lambda s: s.t * jnp.abs(s.e)),  # ITAE
    Integral("accel2", lambda s: s.a_s**2),
    Integral("fa2", lambda s: s.fa**2),
    Integral("ft", lambda s: s.ft),
    Integral("ft2", lambda s: s.ft**2),
    Integral("abs_e_last_2s", lambda s: jnp.where(s.t >= s.t_end - 2.0, jnp.abs(s.e), 0.0)),  # e_ss
)

# Over the ride window [t_w, t_end] (model.ride_start); only with the ride states.
BUILT_IN_RIDE = (
    Integral("aw2", lambda s: s.aw2),
    Integral("aw4", lambda s: s.aw2 * s.aw2),  # VDV
    Integral("accel2", lambda s: s.a_s**2),
    Integral("ft", lambda s: s.ft),
    Integral("ft2", lambda s: s.ft**2),
    Integral("lifted", lambda s: s.lifted),
    Integral("power", lambda s: jnp.abs(s.fa * s.rel_speed)),
    Integral("travel", lambda s: s.travel),
    Integral("travel2", lambda s: s.travel**2),
)



def rebuild(own: dict) -> None:
    """RUN and RIDE, the quadrature rows in order, and their row indices: the built-in integrands,
    then `own` ({"run" | "ride": integrals declared by metrics}) after them."""
    global RUN, RIDE, RUN_ROW, RIDE_ROW
    for window, built_in in (("run", BUILT_IN_RUN), ("ride", BUILT_IN_RIDE)):
        names = [i.name for i in built_in + tuple(own.get(window, ()))]
        if len(set(names)) < len(names):
            raise ValueError(f"two {window} integrals share a name: {sorted(n for n in set(names) if names.count(n) > 1)}")
    RUN = BUILT_IN_RUN + tuple(own.get("run", ()))
    RIDE = BUILT_IN_RIDE + tuple(own.get("ride", ()))
    RUN_ROW = {i.name: k for k, i in enumerate(RUN)}
    RIDE_ROW = {i.name: k for k, i in enumerate(RIDE)}


rebuild({})
