"""Per-scenario metrics from a batch of solutions (MODEL.md section 5). No Python loop over lanes."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import jax.numpy as jnp
import numpy as np

from . import dopri
from ..physics import integrals, model
from ..physics.model import ZS, extreme_names

class Window(NamedTuple):
    """What a simulated metric's formula reads, for a batch of lanes: its window's integrals
    (integrals.RUN over the run, integrals.RIDE over the ride window), the running extremes
    on the save grid (model.extreme_names), the state at t_end, the window's length T and the
    static wheel load F_st."""
    integral: Callable  # name -> the integral over the window
    peak: Callable  # name -> the running max on the save grid
    final: Callable  # state row name -> its value at t_end
    T: object  # s
    wheel_load: object  # F_st, N


@dataclass(frozen=True)
class Metric:
    """One metric, declared once: its unit, the words a figure gives it, how its values read,
    where they come from and, for a simulated one, its formula.

    kind: "magnitude" (>= 0: a log colour scale where a map spans decades), "signed" (either side
    of `centre`: a diverging scale about it, with that contour drawn), "fraction" (0 to 1, linear)
    or "state" (two values: categorical colours); a ratio map's values are of kind "ratio"
    (diverging about 1, symmetric in log). limit: a parameter whose value a map of the
    metric draws as a contour (the bump-stop gap on a travel map).

    source: "run" or "ride" (simulated, over the run or the ride window: `formula`), "linear",
    "spectral", "envelope" (no integration), "limit" (a spectral front's limit only), "learning"
    (per trial or scenario of afcjax.ilc) or "solver" (the integrator's own columns). A metric that
    needs an integral of its own declares it in `integrals` (integrals.Integral), and that
    integral gets its own quadrature row. `needs`: "mhat" for a metric of the estimated mass (NaN
    without AFC). source, formula, integrals and needs do not change a figure, so they are left
    out of the repr that the figure stamps hash (afcjax.reports.stamp)."""
    unit: str
    words: str
    kind: str = "magnitude"
    centre: float = 0.0
    limit: str | None = None
    bands: tuple = ()  # (name, low, high) reference bands a figure marks on the metric's axis
    worse: str = "higher"  # which way is worse: a summary's "worst" is the max, or ("lower") the min
    source: str = field(default="run", repr=False, compare=False)
    formula: Callable | None = field(default=None, repr=False, compare=False)  # (Window) -> array
    integrals: tuple = field(default=(), repr=False, compare=False)  # its own integrands (integrals.Integral)
    needs: tuple = field(default=(), repr=False, compare=False)

    def _replace(self, **changes) -> "Metric":
        return dataclasses.replace(self, **changes)


SOURCES = ("run", "ride", "linear", "spectral", "envelope", "limit", "learning", "solver")


# ISO 2631-1 Annex C comfort reactions to a_w, m/s^2 (overlapping, as the standard gives them; MODEL.md 9.4)
COMFORT = (("not uncomfortable", 0.0, 0.315), ("a little uncomfortable", 0.315, 0.63),
           ("fairly uncomfortable", 0.5, 1.0), ("uncomfortable", 0.8, 1.6), ("very uncomfortable", 1.25, 2.5),
           ("extremely uncomfortable", 2.0, np.inf))


def _rms(name):
    return lambda w: jnp.sqrt(w.integral(name) / w.T)


def _load_rms(w):
    return _rms_about_mean(w.integral("ft"), w.integral("ft2"), w.T, w.wheel_load)


DECLARED = {
    # over the run [0, t_end] (docs/MODEL.md section 5)
    "zs_min": Metric("m", "lowest body position z_s", "signed", worse="lower",  # z_s is upward: the deepest sag
                     formula=lambda w: -w.peak("zs_neg")),
    "zs_max": Metric("m", "highest body position z_s", "signed", formula=lambda w: w.peak("zs")),
    "zs_final": Metric("m", "body position z_s at t_end", "signed", formula=lambda w: w.final("zs")),
    "e_rms": Metric("m", "RMS track error", formula=_rms("e2")),
    "e_max_after_2s": Metric("m", "largest track error after 2 s",  # no window: no value
                             formula=lambda w: w.peak("e_abs_after_2s") if w.T > 2.0 else jnp.full_like(w.final("zs"), jnp.nan)),
    "e_ss": Metric("m", "steady track error, mean |e| over the last 2 s",
                   formula=lambda w: w.integral("abs_e_last_2s") / min(2.0, w.T)),
    "itae": Metric("m s^2", "ITAE of the track error", formula=lambda w: w.integral("t_abs_e")),
    "accel_rms": Metric("m/s^2", "RMS body acceleration", formula=_rms("accel2")),
    "accel_peak": Metric("m/s^2", "peak body acceleration", formula=lambda w: w.peak("accel_abs")),
    "travel_max": Metric("m", "largest suspension travel", limit="stops.gap", formula=lambda w: w.peak("travel_abs")),
    "tyre_load_rms": Metric("1", "dynamic tyre load RMS / static wheel load", formula=_load_rms),
    "fa_peak": Metric("N", "peak actuator force", formula=lambda w: w.peak("fa_abs")),
    "fa_rms": Metric("N", "RMS actuator force", formula=_rms("fa2")),
    "mhat_min": Metric("kg", "smallest mass estimate M^", worse="lower",  # M^ -> 0 ends a lane
                       formula=lambda w: -w.peak("mhat_neg"), needs=("mhat",)),
    "mhat_max": Metric("kg", "largest mass estimate M^", formula=lambda w: w.peak("mhat"), needs=("mhat",)),
    "mhat_final": Metric("kg", "mass estimate M^ at t_end", formula=lambda w: w.final("mhat"), needs=("mhat",)),
    # ride metrics over the window [t_w, t_end] (docs/MODEL.md section 8.2)
    "aw": Metric("m/s^2", "comfort: Wk-weighted RMS acceleration a_w", bands=COMFORT, source="ride", formula=_rms("aw2")),
    "vdv": Metric("m/s^1.75", "vibration dose value", source="ride", formula=lambda w: jnp.sqrt(jnp.sqrt(w.integral("aw4")))),
    "liftoff_share": Metric("1", "share of the window with the wheel off the road", "fraction", source="ride",
                            formula=lambda w: w.integral("lifted") / w.T),
    "ride_accel_rms": Metric("m/s^2", "RMS body acceleration in the ride window", source="ride", formula=_rms("accel2")),
    "ride_tyre_load_rms": Metric("1", "road holding: dynamic tyre load RMS / static wheel load", source="ride",
                                 formula=_load_rms),
    "ride_travel_max": Metric("m", "largest suspension travel in the ride window", limit="stops.gap", source="ride",
                              formula=lambda w: w.peak("ride_travel_abs")),
    "ride_travel_rms": Metric("m", "working space: suspension travel RMS", source="ride",  # about its mean
                              formula=lambda w: _rms_about_mean(w.integral("travel"), w.integral("travel2"), w.T, 1.0)),
    "power_mean": Metric("W", "mean actuator power |F_a v|", source="ride", formula=lambda w: w.integral("power") / w.T),
    # linear analysis (afcjax.linear, docs/MODEL.md 8.5): no time integration
    "max_real_pole": Metric("1/s", "largest real part of the loop's poles", "signed", source="linear"),
    "min_damping": Metric("1", "smallest damping ratio of the loop's poles", "signed", worse="lower", source="linear"),
    "wheel_hop_damping": Metric("1", "wheel-hop damping ratio", "signed", worse="lower", source="linear"),
    "spectral_radius": Metric("1", "spectral radius of the sampled loop", "signed", centre=1.0, source="linear"),
    "growth_rate": Metric("1/s", "growth rate of the loop", "signed", source="linear"),
    # spectral ride metrics and the LQ envelope (afcjax.analysis.spectral, afcjax.envelope, docs/MODEL.md 9.1-9.2)
    "spectral_accel_rms": Metric("m/s^2", "body acceleration RMS (spectral)", source="spectral"),
    "spectral_aw": Metric("m/s^2", "comfort: a_w RMS (spectral)", bands=COMFORT, source="spectral"),
    "spectral_tyre_load_rms": Metric("1", "road holding: dynamic tyre load RMS / F_st (spectral)", source="spectral"),
    "spectral_travel_rms": Metric("m", "working space: travel RMS (spectral)", source="spectral"),
    "spectral_force_rms": Metric("N", "actuator force RMS (spectral; a front's limit, docs/MODEL.md 9.4)", source="limit"),
    "liftoff_probability": Metric("1", "Gaussian lift-off probability Phi(-1 / sigma_t) (spectral; a front's limit)",
                                  "fraction", source="limit"),
    "envelope_efficiency": Metric("1", "LQ-envelope efficiency, acceleration", "fraction", worse="lower", source="envelope"),
    "envelope_efficiency_aw": Metric("1", "LQ-envelope efficiency, a_w", "fraction", worse="lower", source="envelope"),
    # iteration-domain learning (afcjax.ilc, docs/MODEL.md 8.6): per trial, and per scenario
    "mhat_mean": Metric("kg", "mean mass estimate M^", source="learning"),
    "converged": Metric("1", "learning converged", "state", source="learning"),
    "status": Metric("", "status", "state", source="solver"), "steps": Metric("", "accepted steps", source="solver"),
    "rejected": Metric("", "rejected steps", source="solver"),
    "rhs_evals": Metric("", "vector-field evaluations", source="solver"),
}


def declared(name: str) -> Metric:
    """A metric's declaration; an undeclared column reads as a magnitude named by itself."""
    return DECLARED.get(name, Metric("", name))


def _of(*sources) -> tuple:
    return tuple(k for k, m in DECLARED.items() if m.source in sources)


def rebuild() -> None:
    """Generate the metric tables from DECLARED (at import, and by registry.register_metric)."""
    global UNITS, METRICS, RIDE_METRICS, SPECTRAL_METRICS, ENVELOPE_METRICS, LINEAR_METRICS, FRONT_LIMITS
    global SWEEP_METRICS, HIGHER_IS_BETTER, WEIGHTABLE
    bad = {k: m.source for k, m in DECLARED.items() if m.source not in SOURCES}
    if bad:
        raise ValueError(f"metrics with an unknown source: {bad}; sources are {', '.join(SOURCES)}")
    unformulated = [k for k in _of("run", "ride") if DECLARED[k].formula is None]
    if unformulated:
        raise ValueError(f"simulated metrics need a formula (Window) -> value: {', '.join(unformulated)}")
    own = {}
    for k, m in DECLARED.items():
        if m.integrals and m.source not in ("run", "ride"):
            raise ValueError(f"metric {k!r} declares integrals, which only a run or ride metric has")
        own.setdefault(m.source, []).extend(m.integrals)
    integrals.rebuild(own)
    UNITS = {k: m.unit for k, m in DECLARED.items()}
    METRICS = _of("run", "ride")  # what a simulation computes (metrics.compute), in declaration order
    RIDE_METRICS = _of("ride")
    SPECTRAL_METRICS = _of("spectral")
    ENVELOPE_METRICS = _of("envelope")  # on the rational road, whatever spectral_road
    LINEAR_METRICS = _of("linear", "spectral", "envelope")  # no time integration
    FRONT_LIMITS = _of("limit")  # a spectral front's limits only, never sweep columns
    SWEEP_METRICS = METRICS + LINEAR_METRICS  # what a sweep may ask for
    HIGHER_IS_BETTER = tuple(k for k, m in DECLARED.items() if m.worse == "lower")  # their "worst" is the minimum
    # what a single-objective tune may weight: the run's magnitudes that every configuration has
    WEIGHTABLE = tuple(k for k in _of("run") if DECLARED[k].kind == "magnitude" and not DECLARED[k].needs)


rebuild()
# Per trial and scenario under `ilc-trial`; mhat_* describe the M^_j(t) the trial ran with, on the save grid.
TRIAL_METRICS = ("e_rms", "e_max_after_2s", "e_ss", "fa_peak", "mhat_min", "mhat_max", "mhat_mean")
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
    """Metric arrays (batch,) from a vmapped Solution, each by its declared formula (DECLARED);
    non-ok rows are NaN, and so are those of a metric that needs M^ where there is none."""
    T = static.t_end
    y = sol.y
    hi = {name: sol.obs_max[..., i] for i, name in enumerate(extreme_names(static))}
    lay = model.layout(static)
    no_mhat = not lay.has("mhat")
    if no_mhat:  # not recorded; NaN below
        hi["mhat"] = hi["mhat_neg"] = jnp.zeros_like(y[..., ZS])
    final = lambda name: y[..., lay.row(name)] if lay.has(name) else jnp.full_like(y[..., ZS], jnp.nan)  # no such state
    wheel_load = model.wheel_load(params)  # F_st
    windows = {"run": Window(lambda name: y[..., lay.quad + integrals.RUN_ROW[name]], hi.__getitem__, final, T,
                             wheel_load)}
    if lay.ride is not None:
        windows["ride"] = Window(lambda name: y[..., lay.ride + integrals.RIDE_ROW[name]], hi.__getitem__, final,
                                 T - model.ride_start(params), wheel_load)
    ok = sol.status == dopri.OK
    out = {}
    for k in METRICS:
        m = DECLARED[k]
        if m.source in windows:
            val = jnp.broadcast_to(m.formula(windows[m.source]), ok.shape)
            out[k] = jnp.where(~ok | (no_mhat and "mhat" in m.needs), jnp.nan, val)
    return out


# The integrator's statuses, then those a solve sets itself.
STATUS_NAMES = dopri.STATUS_NAMES + ("riccati_failed", "saturated", "no_equilibrium",
                                     "sampled_loop", "marginal", "unstable", "dual_failed",  # spectral, envelope
                                     "mhat_nonpositive")  # ilc-trial: a trial ran with M^ <= 0 somewhere
MHAT_NONPOSITIVE = STATUS_NAMES.index("mhat_nonpositive")
RICCATI_FAILED = STATUS_NAMES.index("riccati_failed")  # LQI: no stabilising gain for this lane's weights


def status_names(status) -> np.ndarray:
    return np.asarray(STATUS_NAMES, dtype=object)[np.asarray(status)]
