"""ISO 2631-1 frequency weighting Wk as ODE states (docs/MODEL.md section 8.2).

Wk = band limit (high pass at f1, low pass at f2) x acceleration-velocity transition x upward
step. Each factor is a biquad, realised with both states in the input's units so that the error
norm sees them at the scale of an acceleration (a state of ~u/omega^2 would sit below atol):

    x1' = omega x2,   x2' = omega (u - x1) - (omega / Q) x2,
    y   = n0 x1 + n1 x2 + n2 (u - x1 - x2 / Q)

is H(s) = (n2 s^2 + n1 omega s + n0 omega^2) / (s^2 + (omega / Q) s + omega^2), since x1 is the
unity low pass of u, x2 = x1' / omega and (u - x1 - x2 / Q) = x1'' / omega^2.
"""
from __future__ import annotations

import math

import numpy as np

# ISO 2631-1:1997 Table A.2, Wk (FIELD_NOTES.md)
F1, F2, Q1, Q2 = 0.4, 100.0, 1 / math.sqrt(2), 1 / math.sqrt(2)
F3 = F4 = 12.5
Q4 = 0.63
F5, F6, Q5, Q6 = 2.37, 3.35, 0.91, 0.91
# The standard's tabulated Wk (Table 3) at a few one-third-octave centres: f (Hz) -> factor.
TABLE = {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 6.3: 1.054, 8.0: 1.036, 16.0: 0.769, 31.5: 0.405,
         63.0: 0.186}

_W = lambda f: 2 * math.pi * f
# (omega, Q, n0, n1, n2) per biquad, in cascade order
STAGES = (
    (_W(F1), Q1, 0.0, 0.0, 1.0),  # high pass s^2 / D
    (_W(F2), Q2, 1.0, 0.0, 0.0),  # low pass omega^2 / D
    (_W(F4), Q4, 1.0, _W(F4) / _W(F3), 0.0),  # transition (1 + s / w3) w4^2 / D
    # upward step (s^2 + w5 s / Q5 + w5^2) / D: gain (f5/f6)^2 ~ 1/2 below f5, 1 above f6
    (_W(F6), Q6, (_W(F5) / _W(F6)) ** 2, _W(F5) / (_W(F6) * Q5), 1.0),
)
N_STATES = 2 * len(STAGES)
SCALE = 1e-5  # the rows hold SCALE * x: the error norm weighs the filter 1e5 times less (NOTES.md)


def derivatives(x, u):
    """(list of the N_STATES state derivatives, weighted output a_w) for states x (rows) and input u."""
    out = []
    for k, (w, q, n0, n1, n2) in enumerate(STAGES):
        x1, x2 = x[2 * k], x[2 * k + 1]
        ddot = u - x1 - x2 / q  # x1'' / omega^2
        out += [w * x2, w * ddot]
        u = n0 * x1 + n1 * x2 + n2 * ddot
    return out, u


def response(f):
    """The exact complex Wk(2 pi i f) of this cascade (numpy), for checks and figures."""
    s = 2j * np.pi * np.asarray(f, float)
    h = np.ones_like(s)
    for w, q, n0, n1, n2 in STAGES:
        h = h * (n2 * s**2 + n1 * w * s + n0 * w**2) / (s**2 + (w / q) * s + w**2)
    return h
