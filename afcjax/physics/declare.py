"""How a parameter is declared: one dataclass field carries its default, unit, allowed values,
who reads it and whether the linear analysis does (docs/CONTRIBUTING.md, "A new parameter").

params.py generates every table from these declarations (units, range checks, the use table,
the linear analysis's unread list, the tunable gains, the file reference in docs/PARAMETERS.md);
nothing else lists parameters by name.
"""
from __future__ import annotations

import math
from dataclasses import field
from typing import NamedTuple

import numpy as np


class Rule(NamedTuple):
    """The values a parameter may take: lo <= v <= hi (strict where `*_open`), finite unless
    the field allows infinity; `kind` integer or switch adds its own test."""

    text: str  # how an error message says it, e.g. "a number > 0"
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    kind: str = "real"  # real | integer | switch | letter (a label stored as its index, e.g. a road class)

    def bad(self, a: np.ndarray, infinite: bool) -> np.ndarray:
        bad = np.isnan(a) | ((a <= self.lo) if self.lo_open else (a < self.lo))
        bad |= (a >= self.hi) if self.hi_open else (a > self.hi)
        if self.kind == "switch":
            bad |= ~np.isin(a, (0.0, 1.0))
        elif self.kind in ("integer", "letter"):
            bad |= a != np.round(a)
        return bad if infinite else bad | np.isinf(a)


FINITE = Rule("a finite number")
POSITIVE = Rule("a number > 0", lo=0.0, lo_open=True)
NONNEGATIVE = Rule("a number >= 0", lo=0.0)
SWITCH = Rule("0 or 1", kind="switch")
UNIT_INTERVAL = Rule("a number from 0 to 1", lo=0.0, hi=1.0)


def above(lo: float, hi: float = math.inf) -> Rule:
    """lo < v <= hi."""
    return Rule(f"a number > {lo:g}" + (f" and <= {hi:g}" if np.isfinite(hi) else ""), lo=lo, hi=hi, lo_open=True)


def integer(lo: int, hi: int) -> Rule:
    return Rule(f"an integer from {lo} to {hi:,}", lo=lo, hi=hi, kind="integer")


class Spec(NamedTuple):
    """Everything declared about one parameter (a dataclass field's metadata)."""

    unit: str
    rule: Rule
    doc: str
    infinite: bool  # inf is allowed (it means "none": no limit, no stop)
    reads: object  # the configurations that read it ({Static field: values}, as params.applies); None: all
    linear: bool  # the linear and spectral analysis reads it
    tunable: bool  # a gain the tuner may move


def param(default: float, unit: str, rule: Rule = FINITE, doc: str = "", *, infinite: bool = False,
          reads=None, linear: bool = True, tunable: bool = False):
    """A numeric parameter: a pytree leaf that may differ across a batch."""
    return field(default=default, metadata={"spec": Spec(unit, rule, doc, infinite, reads, linear, tunable)})


def group(cls, *, reads=None, linear: bool = True, doc: str = ""):
    """A nested group of parameters; `reads` and `linear` hold for every member without its own."""
    return field(default_factory=cls, metadata={"group": Spec("", FINITE, doc, False, reads, linear, False)})
