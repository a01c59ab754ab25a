"""Every scenario's parameters checked before anything runs, without building the grid.

A constraint (params.CONSTRAINTS, and the value check of every derived parameter) reads a few
parameters. On a grid it is evaluated on the product of only the axes that set those
parameters, which is usually one or two axes, not the whole grid. Those axes keep their order,
so the sub-grid's row-major order is the sweep's, and the first broken sub-grid point is the
first broken scenario once the other axes are at index 0. Draws (samples:) are checked chunk by
chunk. Memory stays bounded either way.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..physics import params as P
from .scenarios import Space

CHUNK = 1 << 20  # sub-grid points or draws evaluated at once


class Case(NamedTuple):
    """One configuration the scenarios run under: a controller of a sweep, or a tune file's."""
    label: str
    static: P.Static
    base: dict  # path -> value: the file's base, then the controller's
    key: str  # where its settings are in the file, for messages
    own: tuple = ()  # the paths the controller itself sets (not the file's base)


class Broken(NamedTuple):
    scenario: int
    key: str  # the file key to blame
    message: str


def _value_constraint(target):
    return P.Constraint((target,), lambda v, s: P.unphysical(target, v[target]), f"{target} must be {P.allowed(target)}")


def constraints(case: Case, names) -> list:
    """The constraints that apply to a case, plus the value checks of the derived parameters swept."""
    out = [c for c in P.CONSTRAINTS if P.applies(c.where, case.static)]
    return out + [_value_constraint(P.DERIVED[a][0]) for a in names if a in P.DERIVED]


def involved(names, paths) -> list:
    """The swept names that set, or feed a derived value of, any of `paths` (in sweep order)."""
    hit = {a for a in names if a in paths or (a in P.DERIVED and P.DERIVED[a][0] in paths)}
    hit |= {a for a in names if any(a in P.DERIVED[d][2] for d in hit if d in P.DERIVED)}
    return [a for a in names if a in hit]


def _values(case, cols, paths):
    over = P.resolve_derived({**case.base, **cols})
    return {p: over.get(p, P.get_path(P.Params(), p)) for p in paths}


def _describe(space, i, case, c):
    vals = ", ".join(f"{k}={v[0]:g}" for k, v in space.at([i]).items())
    return f"scenario {i}{' (' + vals + ')' if vals else ''}, controller {case.label!r}: {c.message}"


def first_broken(space: Space, case: Case, prefix="axes") -> Broken | None:
    """The first scenario whose parameters break a constraint under `case`, or None."""
    best = None
    for c in constraints(case, space.names):
        hit = (_first_in_draws if space.samples else _first_on_grid)(space, case, c, prefix)
        if hit and (best is None or hit[0] < best[0]):
            best = hit
    if best is None:
        return None
    i, key, c = best
    key = key or next((f"{case.key}.base.{p}" for p in c.paths if p in case.own), None) or next(
        (f"base.{p}" for p in c.paths if p in case.base), case.key)
    return Broken(i, key, _describe(space, i, case, c))


def _first_in_draws(space, case, c, prefix):
    names = involved(space.names, c.paths)
    for lo in range(0, space.n if names else 1, CHUNK):  # no draw changes it: scenario 0 decides
        cols = space.columns(lo, min(lo + CHUNK, space.n)) if names else {}
        i, _ = c.first_broken(_values(case, cols, c.paths), case.static)
        if i is not None:
            return lo + i, (f"{prefix}.{names[0]}" if names else None), c
    return None


def _first_on_grid(space, case, c, prefix):
    names = involved(space.names, c.paths)
    pos = [space.names.index(a) for a in names]
    shape = [space.shape[k] for k in pos]
    strides = [math.prod(space.shape[k + 1:]) for k in pos]  # of the whole grid
    total = math.prod(shape)
    for lo in range(0, total, CHUNK):
        sub = np.unravel_index(np.arange(lo, min(lo + CHUNK, total)), shape) if names else ()
        cols = {a: np.asarray(space.axes[a])[s] for a, s in zip(names, sub)}
        i, _ = c.first_broken(_values(case, cols, c.paths), case.static)
        if i is not None:
            return sum(int(s[i]) * st for s, st in zip(sub, strides)), (f"{prefix}.{names[0]}" if names else None), c
    return None


def unused(space: Space, cases, also_read=()) -> list[str]:
    """Warnings: a swept parameter, or a controller's own base value, that a case never reads
    (also_read: paths the requested metrics read whatever the configuration, as the spectral
    metrics read the ISO road's parameters on any model.road)."""
    out = []
    for case in cases:
        st = case.static
        config = st.describe()
        for a in space.names:
            if a not in also_read and not P.uses(st, a):
                out.append(f"{a} is swept but controller {case.label!r} ({config}, road {st.road}) does not "
                           f"read it: its rows repeat the same result along {a}")
        for p in case.own:
            if p not in also_read and not P.uses(st, p):
                out.append(f"{case.key}.base.{p} is set but controller {case.label!r} ({config}) does not read it")
    return out
