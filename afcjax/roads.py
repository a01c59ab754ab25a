"""Road height and external forces as deterministic functions of t (MODEL.md section 2).

Each returns its breakpoints too: the integrator never steps across one.
"""
from __future__ import annotations

import jax.numpy as jnp

from .params import Disturbance
from .trig import cos2pi, sin2pi


def road_height(kind: str, road, t):
    """z_r(t), m."""
    s = (t - road.onset) / road.duration
    inside = (s >= 0) & (s <= 1)
    if kind == "bump_hole":
        return jnp.where(inside, road.height * sin2pi(s), 0.0)
    if kind == "half_cosine":
        return jnp.where(inside, 0.5 * road.height * (1 - cos2pi(s)), 0.0)
    if kind == "step":
        return jnp.where(t >= road.onset, road.height, 0.0)
    if kind == "flat":
        return jnp.zeros_like(t)
    raise ValueError(f"unknown road {kind!r}")


def road_breakpoints(kind: str, road):
    inf = jnp.full_like(road.onset, jnp.inf)
    if kind in ("bump_hole", "half_cosine"):
        return [road.onset, road.onset + road.duration]
    if kind == "step":
        return [road.onset, inf]
    return [inf, inf]


def external_force(dist: Disturbance, t):
    """F_d(t), N, positive downward on the body (payload weight excluded)."""
    c, h = dist.constant, dist.harmonic
    fc = c.on * c.force * (t >= c.onset)
    fh = h.on * h.amplitude * sin2pi(h.freq * (t - h.onset)) * (t >= h.onset)
    return fc + fh


def breakpoints(kind: str, dist: Disturbance, t_end: float):
    """Per-lane breakpoints: force onsets, road kinks and the start of the e_ss window."""
    bps = [dist.constant.onset, dist.harmonic.onset, *road_breakpoints(kind, dist.road)]
    bps.append(jnp.full_like(dist.road.onset, max(t_end - 2.0, 0.0)))
    return jnp.stack([jnp.asarray(b, dtype=jnp.result_type(dist.road.onset)) for b in bps])
