"""A sweep's scenarios by index, never all at once: grid points and random or LHS draws.

A grid scenario's index maps to its axis values arithmetically (row-major over the axes, the
first axis slowest), and a drawn scenario's values depend only on (seed, index). So any chunk
can be built on its own, in any order, in memory proportional to the chunk: a resumed sweep,
a Dask worker and a trajectory rerun all see the same values.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics import params as P

BLOCK = 4096  # draws are made in blocks of this many scenarios, one generator each


class Space:
    """Scenario index -> parameter values, for a grid (axes) or for draws (samples)."""

    def __init__(self, axes: dict, samples: dict | None):
        self.axes, self.samples = axes, samples
        self.names = list(samples["ranges"]) if samples else list(axes)
        self.shape = tuple(len(v) for v in axes.values())
        self.n = samples["n"] if samples else math.prod(self.shape)  # a Python int: never overflows

    def columns(self, lo: int, hi: int) -> dict:
        """{parameter: values} of scenarios [lo, hi)."""
        return self.at(np.arange(lo, hi, dtype=np.int64))

    def at(self, idx) -> dict:
        """{parameter: values} of the scenarios at these indices."""
        idx = np.asarray(idx, dtype=np.int64)
        if self.samples:
            return _draws(self.samples, idx)
        if not self.axes:
            return {}
        sub = np.unravel_index(idx, self.shape)
        return {k: np.asarray(v)[i] for (k, v), i in zip(self.axes.items(), sub)}

    def all(self) -> dict:
        return self.columns(0, self.n)


def _draws(s: dict, idx: np.ndarray) -> dict:
    """Random or Latin-hypercube draws of the scenarios at idx, each a function of (seed, index).

    Uniforms come from one generator per block of BLOCK scenarios. LHS puts scenario i of
    axis a in stratum perm_a(i), with perm_a a keyed pseudo-random permutation of [0, n)
    computed arithmetically (permute_index), so no n-long permutation is ever stored.
    """
    n, names = s["n"], list(s["ranges"])
    u = np.empty((idx.size, len(names)))
    blocks = idx // BLOCK
    for b in np.unique(blocks):
        rows = blocks == b
        u[rows] = np.random.default_rng([s["seed"], int(b)]).random((BLOCK, len(names)))[idx[rows] % BLOCK]
    if s["method"] == "lhs":
        for a in range(len(names)):
            u[:, a] = (permute_index(idx, n, (s["seed"], a)) + u[:, a]) / n
    return {k: _scale(k, lo, hi, u[:, i]) for i, (k, (lo, hi)) in enumerate(s["ranges"].items())}


def _scale(path: str, lo: float, hi: float, u: np.ndarray) -> np.ndarray:
    """A uniform in [0, 1) onto [lo, hi]; an integer parameter (a seed) draws the integers lo..hi evenly."""
    if path in P.SPECS and P.SPECS[path].rule.kind == "integer":
        return np.minimum(np.floor(lo + (hi - lo + 1) * u), hi)
    return lo + (hi - lo) * u


_M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def _mix(x: np.ndarray, key: int) -> np.ndarray:
    """splitmix64's finaliser of x + key: a fast, well-spread 64-bit hash."""
    with np.errstate(over="ignore"):
        z = x + np.uint64(key & 0xFFFFFFFFFFFFFFFF)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def permute_index(i, n: int, key) -> np.ndarray:
    """A keyed permutation of [0, n) evaluated at i: a 4-round Feistel network on the smallest
    even number of bits that covers n, with cycle walking back into [0, n). A bijection by
    construction; the domain is < 4n, so a value walks fewer than 4 rounds on average."""
    i = np.asarray(i, dtype=np.uint64)
    bits = max(2, (int(n - 1).bit_length() + 1) // 2 * 2)
    half = np.uint64(bits // 2)
    mask = np.uint64((1 << (bits // 2)) - 1)
    seed, axis = key
    base = _mix(np.array([seed], np.uint64), axis)
    keys = [int(_mix(base, r + 1)[0]) for r in range(4)]  # one round key each, from (seed, axis)

    def feistel(x):
        left, right = x >> half, x & mask
        for k in keys:
            left, right = right, left ^ (_mix(right, k) & mask)
        return (left << half) | right

    y = feistel(i)
    out = y >= np.uint64(n)
    while out.any():  # cycle walking: re-encrypt until the value lands inside [0, n)
        y[out] = feistel(y[out])
        out = y >= np.uint64(n)
    return y.astype(np.int64)
