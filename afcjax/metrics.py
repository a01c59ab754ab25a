"""Per-scenario metrics from a batch of solutions (MODEL.md section 5). No Python loop over lanes."""
from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from . import dopri
from . import model as Mo
from .integrals import RIDE_ROW, RUN_ROW
from .model import ZS, extreme_names

class Metric(NamedTuple):
    """One metric, declared once: its unit, the words a figure gives it, and how its values read.

    kind: "magnitude" (>= 0: a log colour scale where a map spans decades), "signed" (either side
    of `centre`: a diverging scale about it, with that contour drawn), "fraction" (0 to 1, linear)
    or "state" (two values: categorical colours); a ratio map's values are of kind "ratio"
    (diverging about 1, symmetric in log). limit: a parameter whose value a map of the
    metric draws as a contour (the bump-stop gap on a travel map)."""
    unit: str
    words: str
    kind: str = "magnitude"
    centre: float = 0.0
    limit: str | None = None
    bands: tuple = ()  # (name, low, high) reference bands a figure marks on the metric's axis
    worse: str = "higher"  # which way is worse: a summary's "worst" is the max, or ("lower") the min


# ISO 2631-1 Annex C comfort reactions to a_w, m/s^2 (overlapping, as the standard gives them; MODEL.md 9.4)
COMFORT = (("not uncomfortable", 0.0, 0.315), ("a little uncomfortable", 0.315, 0.63),
           ("fairly uncomfortable", 0.5, 1.0), ("uncomfortable", 0.8, 1.6), ("very uncomfortable", 1.25, 2.5),
           ("extremely uncomfortable", 2.0, np.inf))


DECLARED = {
    "zs_min": Metric("m", "lowest body position z_s", "signed"),
    "zs_max": Metric("m", "highest body position z_s", "signed"),
    "zs_final": Metric("m", "body position z_s at t_end", "signed"),
    "e_rms": Metric("m", "RMS track error"),
    "e_max_after_2s": Metric("m", "largest track error after 2 s"),
    "e_ss": Metric("m", "steady track error, mean |e| over the last 2 s"),
    "itae": Metric("m s^2", "ITAE of the track error"),
    "accel_rms": Metric("m/s^2", "RMS body acceleration"),
    "accel_peak": Metric("m/s^2", "peak body acceleration"),
    "travel_max": Metric("m", "largest suspension travel", limit="stops.gap"),
    "tyre_load_rms": Metric("1", "dynamic tyre load RMS / static wheel load"),
    "fa_peak": Metric("N", "peak actuator force"),
    "fa_rms": Metric("N", "RMS actuator force"),
    "mhat_min": Metric("kg", "smallest mass estimate M^", worse="lower"),  # M^ -> 0 ends a lane
    "mhat_max": Metric("kg", "largest mass estimate M^"),
    "mhat_final": Metric("kg", "mass estimate M^ at t_end"),
    # ride metrics over the window [t_w, t_end] (docs/MODEL.md section 8.2)
    "aw": Metric("m/s^2", "comfort: Wk-weighted RMS acceleration a_w", bands=COMFORT),
    "vdv": Metric("m/s^1.75", "vibration dose value"),
    "liftoff_share": Metric("1", "share of the window with the wheel off the road", "fraction"),
    "ride_accel_rms": Metric("m/s^2", "RMS body acceleration in the ride window"),
    "ride_tyre_load_rms": Metric("1", "road holding: dynamic tyre load RMS / static wheel load"),
    "ride_travel_max": Metric("m", "largest suspension travel in the ride window", limit="stops.gap"),
    "ride_travel_rms": Metric("m", "working space: suspension travel RMS"),
    "power_mean": Metric("W", "mean actuator power |F_a v|"),
    # linear analysis (afcjax.linear, docs/MODEL.md 8.5): no time integration
    "max_real_pole": Metric("1/s", "largest real part of the loop's poles", "signed"),
    "min_damping": Metric("1", "smallest damping ratio of the loop's poles", "signed", worse="lower"),
    "wheel_hop_damping": Metric("1", "wheel-hop damping ratio", "signed", worse="lower"),
    "spectral_radius": Metric("1", "spectral radius of the sampled loop", "signed", centre=1.0),
    "growth_rate": Metric("1/s", "growth rate of the loop", "signed"),
    # spectral ride metrics and the LQ envelope (afcjax.spectral, afcjax.envelope, docs/MODEL.md 9.1-9.2)
    "spectral_accel_rms": Metric("m/s^2", "body acceleration RMS (spectral)"),
    "spectral_aw": Metric("m/s^2", "comfort: a_w RMS (spectral)", bands=COMFORT),
    "spectral_tyre_load_rms": Metric("1", "road holding: dynamic tyre load RMS / F_st (spectral)"),
    "spectral_travel_rms": Metric("m", "working space: travel RMS (spectral)"),
    "spectral_force_rms": Metric("N", "actuator force RMS (spectral; a front's limit, docs/MODEL.md 9.4)"),
    "liftoff_probability": Metric("1", "Gaussian lift-off probability Phi(-1 / sigma_t) (spectral; a front's limit)",
                                  "fraction"),
    "envelope_efficiency": Metric("1", "LQ-envelope efficiency, acceleration", "fraction", worse="lower"),
    "envelope_efficiency_aw": Metric("1", "LQ-envelope efficiency, a_w", "fraction", worse="lower"),
    # iteration-domain learning (afcjax.ilc, docs/MODEL.md 8.6): per trial, and per scenario
    "mhat_mean": Metric("kg", "mean mass estimate M^"),
    "converged": Metric("1", "learning converged", "state"),
    "status": Metric("", "status", "state"), "steps": Metric("", "accepted steps"),
    "rejected": Metric("", "rejected steps"), "rhs_evals": Metric("", "vector-field evaluations"),
}
UNITS = {k: m.unit for k, m in DECLARED.items()}


def declared(name: str) -> Metric:
    """A metric's declaration; an undeclared column reads as a magnitude named by itself."""
    return DECLARED.get(name, Metric("", name))


SPECTRAL_METRICS = ("spectral_accel_rms", "spectral_aw", "spectral_tyre_load_rms", "spectral_travel_rms")
ENVELOPE_METRICS = ("envelope_efficiency", "envelope_efficiency_aw")  # on the rational road, whatever spectral_road
HIGHER_IS_BETTER = tuple(k for k, m in DECLARED.items() if m.worse == "lower")  # their "worst" is the minimum
LINEAR_METRICS = ("max_real_pole", "min_damping", "wheel_hop_damping", "spectral_radius", "growth_rate",
                  *SPECTRAL_METRICS, *ENVELOPE_METRICS)
# Per trial and scenario under `ilc-trial`; mhat_* describe the M^_j(t) the trial ran with, on the save grid.
TRIAL_METRICS = ("e_rms", "e_max_after_2s", "e_ss", "fa_peak", "mhat_min", "mhat_max", "mhat_mean")
FRONT_LIMITS = ("spectral_force_rms", "liftoff_probability")  # a spectral front's limits only, never sweep columns
METRICS = tuple(k for k in UNITS if k not in ("status", "steps", "rejected", "rhs_evals", "mhat_mean", "converged")
                + LINEAR_METRICS + FRONT_LIMITS)
SWEEP_METRICS = METRICS + LINEAR_METRICS  # what a sweep may ask for
RIDE_METRICS = ("aw", "vdv", "liftoff_share", "ride_accel_rms", "ride_tyre_load_rms", "ride_travel_max",
                "ride_travel_rms", "power_mean")
# A spectral metric's (or limit's) simulated counterpart (docs/MODEL.md 8.2, 9.1): what validates a
# spectral front, and what a refinement by simulated steps tunes instead.
SIMULATED_OF = {"spectral_aw": "aw", "spectral_accel_rms": "ride_accel_rms", "spectral_tyre_load_rms": "ride_tyre_load_rms",
                "spectral_travel_rms": "ride_travel_rms", "spectral_force_rms": "fa_rms", "liftoff_probability": "liftoff_share"}


def _rms_about_mean(s1, s2, T, wheel_load):
    """RMS of a signal about its mean from its integrals int x and int x^2 over T, per `wheel_load`
    (the tyre force per static wheel load; 1 for the travel)."""
    mean = s1 / T
    return jnp.sqrt(jnp.maximum(s2 / T - mean**2, 0.0)) / wheel_load


def compute(sol: dopri.Solution, params, static) -> dict:
    """Metric arrays (batch,) from a vmapped Solution; non-ok rows are NaN."""
    T = static.t_end
    y = sol.y
    names = extreme_names(static)
    hi = {name: sol.obs_max[..., i] for i, name in enumerate(names)}
    lay = Mo.layout(static)
    no_mhat = not lay.has("mhat")
    if no_mhat:  # not recorded; NaN below
        hi["mhat"] = hi["mhat_neg"] = jnp.zeros_like(y[..., ZS])
    q = lambda name: y[..., lay.quad + RUN_ROW[name]]
    wheel_load = Mo.wheel_load(params)  # F_st
    out = {
        "zs_min": -hi["zs_neg"],
        "zs_max": hi["zs"],
        "zs_final": y[..., ZS],
        "e_rms": jnp.sqrt(q("e2") / T),
        "e_max_after_2s": hi["e_abs_after_2s"] if T > 2.0 else jnp.full_like(y[..., ZS], jnp.nan),  # no window: no value
        "e_ss": q("abs_e_last_2s") / min(2.0, T),
        "itae": q("t_abs_e"),
        "accel_rms": jnp.sqrt(q("accel2") / T),
        "accel_peak": hi["accel_abs"],
        "travel_max": hi["travel_abs"],
        "tyre_load_rms": _rms_about_mean(q("ft"), q("ft2"), T, wheel_load),
        "fa_peak": hi["fa_abs"],
        "fa_rms": jnp.sqrt(q("fa2") / T),
        "mhat_min": -hi["mhat_neg"],
        "mhat_max": hi["mhat"],
        "mhat_final": y[..., lay.row("mhat")] if not no_mhat else jnp.zeros_like(y[..., ZS]),
    }
    if lay.ride is not None:
        w = lambda name: y[..., lay.ride + RIDE_ROW[name]]
        Tw = T - Mo.ride_start(params)
        out.update({
            "aw": jnp.sqrt(w("aw2") / Tw), "vdv": jnp.sqrt(jnp.sqrt(w("aw4"))),
            "liftoff_share": w("lifted") / Tw, "ride_accel_rms": jnp.sqrt(w("accel2") / Tw),
            "ride_tyre_load_rms": _rms_about_mean(w("ft"), w("ft2"), Tw, wheel_load),
            "ride_travel_max": hi["ride_travel_abs"], "power_mean": w("power") / Tw,
            "ride_travel_rms": _rms_about_mean(w("travel"), w("travel2"), Tw, 1.0),  # RMS of z_s - z_u about its mean
        })
    ok = sol.status == dopri.OK
    for k, val in out.items():
        val = jnp.broadcast_to(val, ok.shape)
        nan = ~ok | no_mhat if k.startswith("mhat") else ~ok
        out[k] = jnp.where(nan, jnp.nan, val)
    return out


# The integrator's statuses, then those a solve sets itself.
STATUS_NAMES = dopri.STATUS_NAMES + ("riccati_failed", "saturated", "no_equilibrium",
                                     "sampled_loop", "marginal", "unstable", "dual_failed",  # spectral, envelope
                                     "mhat_nonpositive")  # ilc-trial: a trial ran with M^ <= 0 somewhere
MHAT_NONPOSITIVE = STATUS_NAMES.index("mhat_nonpositive")
RICCATI_FAILED = STATUS_NAMES.index("riccati_failed")  # LQI: no stabilising gain for this lane's weights


def status_names(status) -> np.ndarray:
    return np.asarray(STATUS_NAMES, dtype=object)[np.asarray(status)]
