"""Outer control laws (docs/MODEL.md sections 4, 8.4 and 9.3), declared once in LAWS.

A law declares its force, its extra states, the gains it reads, its integral gain (for
anti-windup) and anything it computes once per lane before the loop. Everything else is derived
from this table: the controller names a file accepts, which gains each configuration reads
(the "does not read" warnings), the gains a tuner may move. model.py asks the table for a law's
states and force and never branches on its name. A law with gains of its own declares them
(`declares`, with their unit and range) and is added by `registry.register` (docs/CONTRIBUTING.md).
"""
from __future__ import annotations

from typing import Callable, NamedTuple

from .lqi import gain as lqi_gain


class Measured(NamedTuple):
    """What an outer law sees: errors from the measured z_s, z_s' (sensors.py), the wheel states,
    the integral of the measured error (laws with an `integ` state) and, for a law with a
    `road_int` state, the road: z_r under the wheel and its integral, which are the rational road's
    two shaping-filter states (docs/MODEL.md 9.2): a full-state law, as the LQ envelope's."""
    e: object  # r - z_s,m, m
    de: object  # e' = -z_s',m (the reference is a step at t = 0), m/s
    zu: object  # wheel position, m
    vu: object  # wheel velocity, m/s
    integ: object  # int e dt, m s (0 where the law has no integral state)
    zr: object = None  # road height under the wheel, m (None where the law has no road_int state)
    road_int: object = None  # int z_r dt, m s (None likewise)


class Law(NamedTuple):
    force: Callable  # (Params, Measured) -> F, N
    gains: tuple  # the gains.* it reads, by name
    states: tuple = ()  # extra state rows the law needs, by name (model.layout)
    integral_gain: Callable | None = None  # (Params) -> dF/d(int e), for anti-windup; None: no integrator
    prepare: Callable | None = None  # (Params, dtype) -> (data, ok) once per lane (p.law_k, p.law_ok); ok False: failed
    declares: dict = {}  # new gains: {name: declare.param(...)}, added to params.Gains
    scaled: tuple = ()  # gains that act only through their product with ka (tuning ka with them is redundant)


def pd(p, m: Measured):
    g = p.gains
    return g.ka * (g.kp * m.e + g.kd * m.de)


def pid(p, m: Measured):
    g = p.gains
    return g.ka * (g.kp * m.e + g.ki * m.integ + g.kd * m.de)


def lqi(p, m: Measured):
    """u = -K x, x = (zs - r, zs', zu, zu', int e); K from lqi.gain, computed once per lane."""
    k = p.law_k
    return k[0] * m.e + k[1] * m.de - k[2] * m.zu - k[3] * m.vu - k[4] * m.integ


def hook(p, m: Measured):
    """Skyhook/groundhook with PD's position term (docs/MODEL.md 9.3): -c_sky zs' + c_gnd zu'."""
    g = p.gains
    return g.ka * g.kp * m.e + g.c_sky * m.de + g.c_gnd * m.vu


LAWS = {
    "pd": Law(pd, ("kp", "kd", "ka"), scaled=("kp", "kd")),
    "pid": Law(pid, ("kp", "kd", "ka", "ki", "antiwindup"), ("integ",), lambda p: p.gains.ka * p.gains.ki,
               scaled=("kp", "kd", "ki")),
    "lqi": Law(lqi, ("q1", "q2", "q3", "q4", "q5", "ru", "antiwindup"), ("integ",), lambda p: -p.law_k[4], lqi_gain),
    "hook": Law(hook, ("kp", "ka", "c_sky", "c_gnd"), scaled=("kp",)),
}
STATES = ("integ", "road_int")  # the extra states model.py integrates for a law: int e dt, int z_r dt


def check_law(name: str, law: Law, known_gains) -> None:
    if not callable(law.force):
        raise ValueError(f"law {name!r}: force must be a function (Params, Measured) -> F")
    unknown = [g for g in law.gains if g not in known_gains and g not in law.declares]
    if unknown:
        raise ValueError(f"law {name!r} reads gains that no one declares: {', '.join(unknown)} "
                         "(declare them in Law.declares)")
    bad = [s for s in law.states if s not in STATES]
    if bad:
        raise ValueError(f"law {name!r}: unknown states {', '.join(bad)}; model.py integrates {', '.join(STATES)}")
    if "integ" in law.states and law.integral_gain is None:
        raise ValueError(f"law {name!r} has an integral state and needs integral_gain (for anti-windup)")
