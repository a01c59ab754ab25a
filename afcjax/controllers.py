"""Outer control laws as small pure functions in one table (docs/MODEL.md sections 4 and 8.4).

A law maps the measured state to a force. Adding one touches this table (and params.USES for
its gains): model.py asks the table for the law's extra states and its force, and never branches
on the law's name.
"""
from __future__ import annotations

from typing import Callable, NamedTuple


class Measured(NamedTuple):
    """What an outer law sees: errors from the measured z_s, z_s' (sensors.py), the wheel states
    (LQI only) and the integral of the measured error (laws with an `integ` state)."""
    e: object  # r - z_s,m, m
    de: object  # e' = -z_s',m (the reference is a step at t = 0), m/s
    zu: object  # wheel position (LQI), m
    vu: object  # wheel velocity (LQI, hook's groundhook term), m/s
    integ: object  # int e dt, m s (0 where the law has no integral state)


class Law(NamedTuple):
    states: tuple  # extra state rows the law needs, by name (model.layout)
    force: Callable  # (Params, Measured) -> F, N
    integral_gain: Callable | None  # (Params) -> dF/d(int e), for anti-windup; None: no integrator


def pd(p, m: Measured):
    g = p.gains
    return g.ka * (g.kp * m.e + g.kd * m.de)


def pid(p, m: Measured):
    g = p.gains
    return g.ka * (g.kp * m.e + g.ki * m.integ + g.kd * m.de)


def lqi(p, m: Measured):
    """u = -K x, x = (zs - r, zs', zu, zu', int e); K from lqi.gain, computed once per solve."""
    k = p.lqi_k
    return k[0] * m.e + k[1] * m.de - k[2] * m.zu - k[3] * m.vu - k[4] * m.integ


def hook(p, m: Measured):
    """Skyhook/groundhook with PD's position term (docs/MODEL.md 9.3): -c_sky zs' + c_gnd zu'."""
    g = p.gains
    return g.ka * g.kp * m.e + g.c_sky * m.de + g.c_gnd * m.vu


LAWS = {
    "pd": Law((), pd, None),
    "pid": Law(("integ",), pid, lambda p: p.gains.ka * p.gains.ki),
    "lqi": Law(("integ",), lqi, lambda p: -p.lqi_k[4]),
    "hook": Law((), hook, None),
}
