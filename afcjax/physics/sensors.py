"""Sensor noise, deterministic from a per-lane seed (docs/MODEL.md section 8.3).

Continuous loops: each channel is a sum of LINES sinusoids of equal power over (0, bandwidth],
line i at (i + delta) * bandwidth / LINES with one jitter delta and LINES phases per channel
and seed, amplitude RMS * sqrt(2 / LINES): Gaussian to a good approximation, flat in its band,
smooth (the integrator can step over it), and periodic in 1 / spacing (0.64 s at 50 Hz), which
the loops' estimates cannot exploit. Summed by Clenshaw's recurrence (trig.line_sum).

The `sampled` loop instead draws one independent Gaussian per channel and sample instant from
a counter-based generator keyed by the seed and the sample index k: white up to 1 / (2 T_s), and
the same draw for a lane whatever the batch, chunking or device count.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from .trig import cos2pi, line_sum, sin2pi

CHANNELS = ("accel", "force", "position", "velocity")
OUTER_CHANNELS = ("position", "velocity")  # what the outer law reads; AFC's estimate reads all CHANNELS

LINES = 32
_CONTINUOUS = 2**32 - 1  # fold_in tag of the continuous phases; sample indices stay far below it


def read_channels(afc: bool) -> tuple:
    """The sensor channels a configuration reads."""
    return CHANNELS if afc else OUTER_CHANNELS


def _key(seed):
    return jax.random.PRNGKey(seed.astype(jnp.uint32))


def _rms(s):
    return (s.accel_noise, s.force_noise, s.position_noise, s.velocity_noise)


RMS_PATHS = tuple(f"sensors.{c}_noise" for c in CHANNELS)


def _draws(seed, dtype):
    """(phases (channels, LINES) in cycles, jitter (channels,)) of one lane."""
    bits = jax.random.bits(jax.random.fold_in(_key(seed), _CONTINUOUS), (len(CHANNELS), LINES + 1), jnp.uint32)
    u = ((bits.astype(jnp.float64) + 0.5) / 2.0**32).astype(dtype)
    return u[:, :-1], u[:, -1]


def coefficients(s, dtype, channels=CHANNELS):
    """Per-lane Clenshaw coefficients, computed once per solve: {channel: (ca, sa, spacing, f0)} for
    `channels` only (each costs its own compile and per-stage time; model.noise_channels picks them)."""
    seed = jnp.atleast_1d(s.seed)
    phase, delta = jax.vmap(lambda x: _draws(x, dtype), out_axes=-1)(seed)  # (ch, LINES, lanes), (ch, lanes)
    shape = jnp.shape(s.seed)
    spacing = s.bandwidth / LINES
    out = {}
    for c, rms in enumerate(_rms(s)):
        if CHANNELS[c] not in channels:
            continue
        a = rms * jnp.sqrt(2.0 / LINES)
        ca = tuple((a * cos2pi(phase[c, k])).reshape(shape) for k in range(LINES))
        sa = tuple((a * sin2pi(phase[c, k])).reshape(shape) for k in range(LINES))
        out[CHANNELS[c]] = (ca, sa, spacing, delta[c].reshape(shape) * spacing)
    return out


def continuous(coeffs, t) -> dict:
    """The noise of every channel in `coeffs` at t (the continuous loops)."""
    out = {}
    for name, (ca, sa, spacing, f0) in coeffs.items():
        out[name] = line_sum(ca, sa, (cos2pi(spacing * t), sin2pi(spacing * t)), (cos2pi(f0 * t), sin2pi(f0 * t)))
    return out


def sampled(s, k, channels=CHANNELS) -> dict:
    """The noise of `channels` at sample instant k (lanes-shaped k): one N(0, RMS^2) draw each
    (all four are drawn, so a channel's draw does not depend on which others are compiled)."""
    seed = jnp.broadcast_to(s.seed, jnp.shape(k))
    z = jax.vmap(lambda x, i: jax.random.normal(jax.random.fold_in(_key(x), i.astype(jnp.uint32)), (len(CHANNELS),)))(
        jnp.atleast_1d(seed), jnp.atleast_1d(k))
    z = z.astype(jnp.result_type(s.accel_noise))
    return {name: (rms * z[:, c]).reshape(jnp.shape(k)) for c, (name, rms) in enumerate(zip(CHANNELS, _rms(s)))
            if name in channels}
