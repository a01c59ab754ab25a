"""Road height and external forces as deterministic functions of t (MODEL.md section 2).

Each returns its breakpoints too: the integrator never steps across one.
"""
from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from .params import Disturbance
from .trig import cos2pi, sin2pi

# ISO 8608 realisation (docs/MODEL.md section 8.1). The band [N_MAX / 2**BANDS, N_MAX] cycles/m
# is cut into BANDS octaves. Octave b has M = Static.road_lines equally spaced lines
# n = (M + i + delta) * D_b, i = 0..M-1, spacing D_b = D_0 * 2**b, and one jitter delta in [0, 1)
# per seed. Equal spacing within an octave lets a stage evaluate the M sinusoids of all bands as
# one complex Horner polynomial in exp(2 pi i D_b x), and the octave structure gives every band's
# exp(2 pi i D_b x) by squaring band 0's: two sine evaluations per stage instead of 2 N
# (NOTES.md).
N0 = 0.1  # reference spatial frequency, cycles/m
N_MAX = 2.83  # cycles/m
BANDS = 8  # octaves: N_MAX / 2**8 = 0.01105 cycles/m, the standard's 0.011


def iso_spacing(m: int):
    """D_0, band 0's line spacing, cycles/m."""
    return N_MAX / 2**BANDS / m


def _draws(seed, m: int, dtype):
    """(phases (m, BANDS) in cycles, jitter delta) for one lane; a function of the seed alone."""
    key = jax.random.PRNGKey(seed.astype(jnp.uint32))
    k1, k2 = jax.random.split(key)
    return jax.random.uniform(k1, (m, BANDS), dtype), jax.random.uniform(k2, (), dtype)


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
    """Per-lane Horner coefficients: (re, im) of a e^{2 pi i phase}, each (m, BANDS, lanes), and
    f0 = (m + delta) D_0 (lanes,), band 0's first line."""
    n, a, phase = iso_lines(road, m)
    shape = (m, BANDS) + jnp.shape(road.seed)  # scalar parameters: one lane, no lane axis
    return (a * cos2pi(phase)).reshape(shape), (a * sin2pi(phase)).reshape(shape), n[0, 0].reshape(shape[2:])


def _cmul(ar, ai, br, bi):
    return ar * br - ai * bi, ar * bi + ai * br


def _octaves(s):
    """exp(2 pi i 2**b s) for b = 0..BANDS-1, by squaring exp(2 pi i s): (BANDS, lanes) each."""
    re, im = cos2pi(s), sin2pi(s)
    rs, ims = [re], [im]
    for _ in range(BANDS - 1):
        re, im = _cmul(re, im, re, im)
        rs.append(re)
        ims.append(im)
    return jnp.stack(rs), jnp.stack(ims)


def iso_height(road, coeffs, m: int, t):
    """Sum over all lines of a sin(2 pi n x + phase), x = speed (t - onset), times the fade-in."""
    cr, ci, f0 = coeffs
    t = jnp.asarray(t)
    lane_dims = cr.ndim - 2
    grid = (1,) * (t.ndim - lane_dims)  # t may carry grid axes before the lanes (K, lanes)
    cr = cr.reshape(cr.shape[:2] + grid + cr.shape[2:])
    ci = ci.reshape(cr.shape)
    x = road.speed * jnp.maximum(t - road.onset, 0.0)
    wr, wi = _octaves(iso_spacing(m) * x)  # exp(2 pi i D_b x), the step between lines
    br, bi = _octaves(f0 * x)  # exp(2 pi i (m + delta) D_b x), each band's first line
    pr, pi = cr[m - 1], ci[m - 1]
    for k in range(m - 2, -1, -1):  # Horner: sum_i c_i w^i
        pr, pi = _cmul(pr, pi, wr, wi)
        pr, pi = pr + cr[k], pi + ci[k]
    _, zi = _cmul(pr, pi, br, bi)
    z = functools.reduce(jnp.add, list(zi))  # over bands, as adds (see dopri.error_norm)
    s = jnp.where(road.fade > 0, (t - road.onset) / jnp.where(road.fade > 0, road.fade, 1.0), 1.0)
    fade = jnp.where(s >= 1, 1.0, 0.5 * (1 - cos2pi(0.5 * jnp.clip(s, 0.0, 1.0))))
    return jnp.where(t >= road.onset, fade * z, 0.0)


def road_height(kind: str, road, t, lines=None, m: int = 0):
    """z_r(t), m. `lines`: iso_coefficients(road, m) for the iso8608 road."""
    if kind == "iso8608":
        return iso_height(road, lines, m, t)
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
    if kind == "iso8608":
        return [road.onset, road.onset + road.fade]
    return [inf, inf]


def external_force(dist: Disturbance, t):
    """F_d(t), N, positive downward on the body (payload weight excluded)."""
    c, h = dist.constant, dist.harmonic
    fc = c.on * c.force * (t >= c.onset)
    fh = h.on * h.amplitude * sin2pi(h.freq * (t - h.onset)) * (t >= h.onset)
    return fc + fh


def breakpoints(kind: str, dist: Disturbance, t_end: float, extra=()):
    """Per-lane breakpoints: force onsets, road kinks, the start of the e_ss window and `extra`
    (the ride window's start: a windowed integrand switches on there)."""
    bps = [dist.constant.onset, dist.harmonic.onset, *road_breakpoints(kind, dist.road), *extra]
    bps.append(jnp.full_like(dist.road.onset, max(t_end - 2.0, 0.0)))
    return jnp.stack([jnp.asarray(b, dtype=jnp.result_type(dist.road.onset)) for b in bps])
