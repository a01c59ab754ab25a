"""sin(2 pi s) with s in cycles, as fused vector arithmetic.

XLA's CPU sine runs ~13 ns per float64 element (it appears not to vectorise), and the model
evaluates two sines per stage: in a lean batched loop that was ~60% of the step's cost
(benchmarks/NOTES.md). This version reduces in cycles (exact: s - round(s) loses no bits)
and evaluates a degree-21 odd Taylor polynomial on [-pi/2, pi/2]; it runs ~2 ns per element
and stays within a few ulp of numpy's sin (tests/test_model.py checks 1e-15).
"""
from __future__ import annotations

import math

import jax.numpy as jnp

# Taylor coefficients of sin x / x in x^2, highest first; the x^23 term is below 4e-18 at pi/2.
_COEFFS = [(-1) ** i / math.factorial(2 * i + 1) for i in range(11)][::-1]


def sin2pi(s):
    """sin(2 pi s). Works in any float dtype; the coefficients take the input's dtype."""
    r = s - jnp.round(s)  # [-1/2, 1/2] cycles
    r = jnp.where(r > 0.25, 0.5 - r, jnp.where(r < -0.25, -0.5 - r, r))  # sin(pi - x) = sin x
    x = (2 * math.pi) * r
    x2 = x * x
    p = _COEFFS[0]
    for c in _COEFFS[1:]:
        p = p * x2 + c
    return x * p


def cos2pi(s):
    """cos(2 pi s) = sin(2 pi (r + 1/4)), r = s - round(s) (reduced first, so that adding
    1/4 rounds at the size of r, not of s)."""
    return sin2pi((s - jnp.round(s)) + 0.25)


def line_sum(ca, sa, step, first):
    """sum_k a_k sin(k theta + psi + phase_k) for equally spaced lines, by Clenshaw's recurrence.

    ca[k], sa[k] = a_k cos(2 pi phase_k), a_k sin(2 pi phase_k); step = (cos, sin) of theta,
    first = (cos, sin) of psi. The two real series sum_k A_k e^{i k theta}, sum_k B_k e^{i k theta}
    come from b_k = A_k + 2 cos(theta) b_{k+1} - b_{k+2}: 4 flops a line and no sine per line."""
    c, s = step
    c2 = 2 * c
    a1 = a2 = b1 = b2 = 0.0  # b_{k+1}, b_{k+2} of the A and B series
    for k in range(len(ca) - 1, -1, -1):
        a1, a2 = ca[k] + c2 * a1 - a2, a1
        b1, b2 = sa[k] + c2 * b1 - b2, b1
    re = (a1 - a2 * c) - b2 * s  # sum A cos - B sin
    im = a2 * s + (b1 - b2 * c)  # sum A sin + B cos
    pc, ps = first
    return ps * re + pc * im
