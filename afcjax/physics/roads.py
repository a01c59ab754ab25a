"""Road height and external forces as deterministic functions of t (MODEL.md section 2).

Each returns its breakpoints too: the integrator never steps across one. Every road is one
Profile in ROADS. params imports this module (the road names and who reads each road field come
from ROADS), so nothing here imports params: `road` is a lane's params.Road and `dist` its
params.Disturbance, read by attribute.
"""
from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .trig import cos2pi, line_sum, sin2pi

# ISO 8608 realisation (docs/MODEL.md section 8.1). The band [N_MAX / 2**BANDS, N_MAX] cycles/m
# is cut into BANDS octaves. Octave b has M = Static.road_lines equally spaced lines
# n = (M + i + delta) * D_b, i = 0..M-1, spacing D_b = D_0 * 2**b, and one jitter delta in [0, 1)
# per seed: the same relative density in every octave, where the 3%-damped wheel hop needs it
# at any speed (NOTES.md: convergence), and equal spacing within an octave, which lets a call
# sum the octave by Clenshaw's recurrence (iso_height).
N0 = 0.1  # reference spatial frequency, cycles/m
N_MAX = 2.83  # cycles/m
BANDS = 8  # octaves: N_MAX / 2**8 = 0.01105 cycles/m, the standard's 0.011


def iso_spacing(m: int):
    """D_0, band 0's line spacing, cycles/m."""
    return N_MAX / 2**BANDS / m


def _draws(seed, m: int, dtype):
    """(phases (m, BANDS) in cycles, jitter delta) for one lane; a function of the seed alone.
    Drawn as 32-bit integers, so float32 and float64 runs of a seed build the same road."""
    key = jax.random.PRNGKey(seed.astype(jnp.uint32))
    bits = jax.random.bits(key, (m * BANDS + 1,), jnp.uint32)
    u = (bits.astype(jnp.float64 if dtype == jnp.float64 else jnp.float32) + 0.5) / 2.0**32
    u = u.astype(dtype)
    return u[:-1].reshape(m, BANDS), u[-1]


def bin_power(gd0, w, lo, hi):
    """The integral of G_d(n) = gd0 (n / N0)^-w over [lo, hi], cycles/m -> m^2."""
    one = jnp.abs(w - 1) < 1e-9
    e = jnp.where(one, 0.5, 1 - w)  # any exponent away from 0 where w = 1 (that branch is unused)
    power = (hi**e - lo**e) / e * N0**w
    return gd0 * jnp.where(one, N0 * jnp.log(hi / lo), power)


def iso_lines(road, m: int):
    """Every line of each lane's road: (n (m, BANDS, lanes) cycles/m, amplitude m, phase cycles).

    Line i of octave b sits at (m + i + delta) D_b in its bin [(m + i) D_b, (m + i + 1) D_b) and
    carries that bin's power, so the lines' total power is the PSD's integral over
    [N_MAX / 2**BANDS, N_MAX] for every seed. Works for scalar or (lanes,) parameters; the
    phases and jitter come from the seed alone, so a seed is the same spatial road at every
    speed, chunking and device count."""
    dtype = jnp.result_type(road.gd0)
    seed = jnp.atleast_1d(road.seed)
    phase, delta = jax.vmap(functools.partial(_draws, m=m, dtype=dtype), out_axes=-1)(seed)
    i = jnp.arange(m, dtype=dtype)[:, None, None]
    d_b = iso_spacing(m) * 2.0 ** jnp.arange(BANDS, dtype=dtype)[None, :, None]
    lo = (m + i) * d_b
    power = bin_power(jnp.atleast_1d(road.gd0), jnp.atleast_1d(road.waviness), lo, lo + d_b)
    return lo + delta * d_b, jnp.sqrt(2 * power), phase


def iso_coefficients(road, m: int):
    """Per-lane Clenshaw coefficients, computed once per solve: (A, B, f0) with A[k][b], B[k][b]
    = a cos(2 pi phase), a sin(2 pi phase) of line k of octave b, each its own lane array (in the
    solver loop, one array per line ran 3x faster than slices of one (m, BANDS, lanes) array),
    and f0 = (m + delta) D_0, octave 0's first line."""
    n, a, phase = iso_lines(road, m)
    shape = jnp.shape(road.seed)  # scalar parameters: one lane, no lane axis
    ca, sa = a * cos2pi(phase), a * sin2pi(phase)
    rows = lambda c: tuple(tuple(c[k, b].reshape(shape) for b in range(BANDS)) for k in range(m))
    return rows(ca), rows(sa), n[0, 0].reshape(shape)


def _octaves(s):
    """[(cos, sin) of 2 pi 2**b s] for b = 0..BANDS-1, by squaring exp(2 pi i s)."""
    out = [(cos2pi(s), sin2pi(s))]
    for _ in range(BANDS - 1):
        c, si = out[-1]
        out.append((c * c - si * si, 2 * c * si))
    return out


def iso_height(road, coeffs, m: int, t):
    """Sum over all lines of a sin(2 pi n x + phase), x = speed (t - onset), times the fade-in.

    Octave b's lines are k theta + psi + phase_k, theta = 2 pi D_b x, psi = 2 pi (m + delta) D_b x:
    its sum is Im(e^{i psi} sum_k c_k e^{i k theta}), c_k = A_k + i B_k, and the two real series
    sum_k A_k e^{i k theta}, sum_k B_k e^{i k theta} come from Clenshaw's recurrence
    b_k = A_k + 2 cos(theta) b_{k+1} - b_{k+2} (trig.line_sum): 4 flops a line, and two
    sine-cosine pairs per call (every octave's by squaring octave 0's). Of the forms measured in the solver loop this
    ran fastest (NOTES.md: direct sines, complex Horner, barriers)."""
    ca, sa, f0 = coeffs
    x = road.speed * jnp.maximum(t - road.onset, 0.0)
    step = _octaves(iso_spacing(m) * x)  # theta_b
    first = _octaves(f0 * x)  # psi_b
    z = 0.0
    for b in range(BANDS):
        z = z + line_sum([ca[k][b] for k in range(m)], [sa[k][b] for k in range(m)], step[b], first[b])
    return _faded(road, t, z)


def _faded(road, t, z):
    """z times the raised-cosine fade-in from the onset; 0 before it."""
    u = jnp.where(road.fade > 0, (t - road.onset) / jnp.where(road.fade > 0, road.fade, 1.0), 1.0)
    fade = jnp.where(u >= 1, 1.0, 0.5 * (1 - cos2pi(0.5 * jnp.clip(u, 0.0, 1.0))))
    return jnp.where(t >= road.onset, fade * z, 0.0)


# The tabulated road (NOTES.md: a table per seed). A ride sweep has few seeds over many lanes, so
# each distinct (seed, waviness) road is tabulated once per solve, at unit gd0 on x >= 0, as a
# piecewise quintic Hermite through the exact line sum's value, slope and curvature at the nodes.
# A lane then reads one cell (6 coefficients, one gather) per call in place of summing 128 lines.
# The interpolation error is at most h^6 / 46080 max|z^(6)| (table_error_bound): 1.7e-12 m on
# class C, where a cubic on the same nodes measured 4.8e-9 m and ran no faster (NOTES.md).
TABLE_CELLS_PER_WAVE = 32  # cells per shortest wavelength 1 / N_MAX
TABLE_BYTES = 256 * 2**20  # per device; above it the lanes sum their lines (one seed per lane)
TABLE_CELL_BLOCK = 4096  # lengths round up to this, so nearby road lengths share one program
_KEY_SEED = 2**24  # seeds are integers below 2**24; a key is seed + 2**24 * (waviness index)


def table_spacing() -> float:
    """h, the table's node spacing, m."""
    return 1.0 / (N_MAX * TABLE_CELLS_PER_WAVE)


def table_shape(n_keys: int, x_max: float) -> tuple:
    """(keys, cells) of a table of n_keys distinct roads over [0, x_max] m (keys rounded up to a
    power of 2), or () when it would exceed TABLE_BYTES."""
    keys = 1 << max(int(n_keys) - 1, 0).bit_length()
    cells = -(-(int(np.ceil(x_max / table_spacing())) + 1) // TABLE_CELL_BLOCK) * TABLE_CELL_BLOCK
    return (keys, cells) if keys * cells * 6 * 8 <= TABLE_BYTES else ()


class RoadTable(NamedTuple):
    """Tabulated roads: coeffs (keys, cells, 4), the cubic in u = x / h - j of cell j at unit gd0;
    key, the lane's road (an index into coeffs); scale, sqrt(gd0 / 1 m^3)."""
    coeffs: jax.Array
    key: jax.Array
    scale: jax.Array


def line_sum_derivatives(n, a, phase, x):
    """sum_i a_i sin(2 pi (n_i x + phase_i)) and its first two x-derivatives at x (P,), for K
    roads: n, a, phase (N, K) -> three (P, K) arrays. The exact line sum, one line at a time."""
    def add(acc, line):
        ni, ai, pi = line
        arg = ni * x[:, None] + pi
        s, c, w = sin2pi(arg), cos2pi(arg), (2 * np.pi) * ni
        return (acc[0] + ai * s, acc[1] + ai * w * c, acc[2] - ai * w * w * s), None
    zero = jnp.zeros((x.shape[0], n.shape[1]), x.dtype)
    return jax.lax.scan(add, (zero, zero, zero), (n, a, phase))[0]


def hermite(z, d, s):
    """Per-cell coefficients in u in [0, 1] (c[..., k] of u^k) of the quintic matching value z,
    slope d = h z' and curvature s = h^2 z'' at both nodes: arrays (P, ...) -> (P - 1, ..., 6)."""
    z0, z1, d0, d1, s0, s1 = z[:-1], z[1:], d[:-1], d[1:], s[:-1], s[1:]
    dz = z1 - z0
    return jnp.stack([z0, d0, s0 / 2, 10 * dz - 6 * d0 - 4 * d1 - (3 * s0 - s1) / 2,
                      -15 * dz + 8 * d0 + 7 * d1 + (3 * s0 - 2 * s1) / 2, 6 * dz - 3 * d0 - 3 * d1 - (s0 - s1) / 2], axis=-1)


class _Lines(NamedTuple):
    """The three fields of params.Road that iso_lines reads, for the tabulated roads."""
    seed: object
    gd0: object
    waviness: object


def iso_table(road, m: int, shape: tuple) -> RoadTable:
    """Tabulate the lanes' distinct (seed, waviness) roads: at most shape[0] of them (a static
    bound decided over the batch, core.resolve_auto) on shape[1] cells of table_spacing(). Built in
    float64 whatever the run's dtype: x reaches 10^3 m, where float32 phases would drift."""
    keys, cells = shape
    seed = jnp.atleast_1d(road.seed).astype(jnp.int32)
    w_keys, w_index = jnp.unique(jnp.atleast_1d(road.waviness), size=keys, return_inverse=True)
    combined = w_index.reshape(seed.shape) * _KEY_SEED + seed
    unique, key = jnp.unique(combined, size=keys, return_inverse=True)
    tabulated = _Lines(seed=(unique % _KEY_SEED).astype(jnp.float64), gd0=jnp.ones(keys, jnp.float64),
                     waviness=w_keys[unique // _KEY_SEED].astype(jnp.float64))  # iso_lines reads these three
    n, a, phase = (v.reshape(m * BANDS, keys) for v in iso_lines(tabulated, m))
    h = table_spacing()
    z, dz, d2z = line_sum_derivatives(n, a, phase, jnp.arange(cells + 1, dtype=jnp.float64) * h)
    c = hermite(z, h * dz, h * h * d2z)  # (cells, keys, 6)
    dtype = jnp.result_type(road.gd0)
    return RoadTable(jnp.swapaxes(c, 0, 1).astype(dtype), key.reshape(jnp.shape(road.seed)), jnp.sqrt(road.gd0))


def table_height(road, table: RoadTable, t):
    """z_r(t) from the lane's tabulated road: one cell's quintic, times sqrt(gd0) and the fade-in."""
    cells = table.coeffs.shape[1]
    q = road.speed * jnp.maximum(t - road.onset, 0.0) / table_spacing()
    j = jnp.clip(jnp.floor(q), 0, cells - 1)
    c = table.coeffs[table.key, j.astype(jnp.int32)]  # one gather of 6 per lane (NOTES.md: other forms no faster)
    u = q - j
    z = c[..., 5]
    for k in range(4, -1, -1):
        z = z * u + c[..., k]
    return _faded(road, t, table.scale * z)


def table_error_bound(road, m: int):
    """h^6 / 46080 sum_i a_i (2 pi n_i)^6: a bound on |table - line sum| per lane, m (quintic Hermite)."""
    n, a, _ = iso_lines(road, m)
    return table_spacing() ** 6 / 46080 * jnp.sum(a * (2 * np.pi * n) ** 6, axis=(0, 1))


def _iso8608(road, t, lines, m):
    if isinstance(lines, RoadTable):
        return table_height(road, lines, t)
    return iso_height(road, lines, m, t)


def _bump_hole(road, t, lines, m):
    s = (t - road.onset) / road.duration
    return jnp.where((s >= 0) & (s <= 1), road.height * sin2pi(s), 0.0)


def _half_cosine(road, t, lines, m):
    s = (t - road.onset) / road.duration
    return jnp.where((s >= 0) & (s <= 1), 0.5 * road.height * (1 - cos2pi(s)), 0.0)


def _step(road, t, lines, m):
    return jnp.where(t >= road.onset, road.height, 0.0)


def _sine(road, t, lines, m):  # for steady-state checks of the frequency responses (afcjax.linear)
    return jnp.where(t >= road.onset, road.height * sin2pi(road.freq * (t - road.onset)), 0.0)


def _flat(road, t, lines, m):
    return jnp.zeros_like(t)


def _over_the_bump(road):
    return [road.onset, road.onset + road.duration]


def _from_the_onset(road):
    return [road.onset, jnp.full_like(road.onset, jnp.inf)]


def _over_the_fade(road):
    return [road.onset, road.onset + road.fade]


def _never(road):
    inf = jnp.full_like(road.onset, jnp.inf)
    return [inf, inf]


class Profile(NamedTuple):
    """A road, declared once: `model.road` accepts its name, params generates its fields' "does not
    read" warnings from `reads`, and model.py calls `height` without branching on the name."""
    height: Callable  # (road, t, lines, m) -> z_r, m; road: a lane's params.Road; lines, m: the ISO realisation
    breakpoints: Callable  # (road) -> [t_a, t_b]: kinks the integrator never steps across (inf: none)
    reads: tuple  # the disturbance.road.* fields it reads
    ride: bool = False  # the ride metrics are on by default (model.ride: auto)
    words: str = ""


ROADS = {
    "bump_hole": Profile(_bump_hole, _over_the_bump, ("height", "onset", "duration"), words="the paper's bump and hole"),
    "step": Profile(_step, _from_the_onset, ("height", "onset"), words="a step of `height` at the onset"),
    "half_cosine": Profile(_half_cosine, _over_the_bump, ("height", "onset", "duration"), words="one raised-cosine bump"),
    "flat": Profile(_flat, _never, (), words="no road input"),
    "iso8608": Profile(_iso8608, _over_the_fade, ("onset", "gd0", "waviness", "speed", "seed", "fade"), ride=True,
                       words="an ISO 8608 random road (docs/MODEL.md 8.1)"),
    "sine": Profile(_sine, _from_the_onset, ("height", "onset", "freq"), words="a sine from the onset"),
}


def road_height(kind: str, road, t, lines=None, m: int = 0):
    """z_r(t), m. `lines`: for the iso8608 road, iso_table(...) or iso_coefficients(road, m)."""
    if kind not in ROADS:
        raise ValueError(f"unknown road {kind!r}; known: {', '.join(ROADS)}")
    return ROADS[kind].height(road, t, lines, m)


def road_breakpoints(kind: str, road):
    return ROADS[kind].breakpoints(road)


def external_force(dist, t):
    """F_d(t), N, positive downward on the body (payload weight excluded)."""
    c, h = dist.constant, dist.harmonic
    fc = c.on * c.force * (t >= c.onset)
    fh = h.on * h.amplitude * sin2pi(h.freq * (t - h.onset)) * (t >= h.onset)
    return fc + fh


def breakpoints(kind: str, dist, t_end: float, extra=()):
    """Per-lane breakpoints: force onsets, road kinks, the start of the e_ss window and `extra`
    (the ride window's start: a windowed integrand switches on there)."""
    bps = [dist.constant.onset, dist.harmonic.onset, *road_breakpoints(kind, dist.road), *extra]
    bps.append(jnp.full_like(dist.road.onset, max(t_end - 2.0, 0.0)))
    return jnp.stack([jnp.asarray(b, dtype=jnp.result_type(dist.road.onset)) for b in bps])
