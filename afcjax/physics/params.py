"""Scenario parameters as frozen pytrees of arrays (MODEL.md sections 1-4).

Every numeric field is a pytree leaf, so any of them can differ across a batch.
Names that pick code paths (controller, loop, mass law, road shape) live in
`Static`, which is hashable and fixed per compiled program.

Each field is declared once (declare.param: default, unit, allowed values, who reads it, whether
the linear analysis does, whether a tuner may move it); `rebuild` generates every table the rest
of the code reads from those declarations and controllers.LAWS (docs/CONTRIBUTING.md).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import jax
import numpy as np

from typing import NamedTuple

from .controllers import LAWS
from .roads import ROADS as PROFILES
from .sensors import read_channels
from .declare import FINITE, NONNEGATIVE, POSITIVE, SWITCH, UNIT_INTERVAL, Rule, Spec, above, group, integer, param

LOOPS = ("filtered", "ideal", "sampled")
MASS_LAWS = ("fixed", "ilc", "ilc-trial")  # ilc-trial: afcjax.ilc only (docs/MODEL.md 8.6)
SPECTRAL_ROADS = ("band", "rational")  # the road models of the spectral metrics (docs/MODEL.md 9.1)
ROAD_CLASSES = "ABCDEFGH"  # ISO 8608 classes; G_d(n0) geometric means 16e-6 * 4**k m^3 (FIELD_NOTES.md)
SEED_LIMIT = 2**24  # seeds are exact integers in float32 below this
SEED = integer(0, SEED_LIMIT - 1)

# Who reads what ({Static field: values}; see `applies`). "law" is the outer control law
# (Static.law: a controller's own, or AFC's `outer`); "driven" is any controller with an actuator.
_DRIVEN = {"driven": (True,)}
_AFC = {"controller": ("afc",)}
_ILC = {"controller": ("afc",), "mass": ("ilc",)}
_TRIAL = {"controller": ("afc",), "mass": ("ilc-trial",)}
_LEARNING = {"controller": ("afc",), "mass": ("ilc", "ilc-trial")}  # the clamp
_SAMPLED = {"controller": ("afc",), "loop": ("sampled",)}
_CONTINUOUS = ({"driven": (True,), "controller_is_afc": (False,)}, {"controller": ("afc",), "loop": ("filtered",)})
_RIDE = {"ride": (True,)}


def _pytree(cls):
    cls = dataclass(frozen=True)(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    return jax.tree_util.register_dataclass(cls, data_fields=names, meta_fields=[])


@_pytree
class Vehicle:
    ms0: float = param(290.0, "kg", POSITIVE, "nominal sprung mass")
    payload: float = param(0.0, "kg", NONNEGATIVE, "payload on the body")
    mu: float = param(59.0, "kg", POSITIVE, "unsprung mass")
    ks: float = param(18812.0, "N/m", POSITIVE, "suspension stiffness")
    c: float = param(3000.0, "N s/m", NONNEGATIVE, "suspension damping")
    kt: float = param(250000.0, "N/m", POSITIVE, "tyre stiffness")
    g: float = param(9.81, "m/s^2", POSITIVE, "gravity")
    payload_weight: float = param(1.0, "1", SWITCH, "1: the payload adds weight as well as inertia; 0: inertia only")


@_pytree
class Constant:
    on: float = param(1.0, "1", SWITCH, "1: the constant force acts; 0: off (the paper's 3 500 N stays on by default)")
    force: float = param(3500.0, "N", FINITE, "downward on the body")
    onset: float = param(0.0, "s", NONNEGATIVE, "when it starts", linear=False)  # linearised with F_c on


@_pytree
class Harmonic:
    on: float = param(1.0, "1", SWITCH, "1: the harmonic force acts; 0: off (the paper's 100 N stays on by default)")
    amplitude: float = param(100.0, "N", FINITE, "downward on the body")
    freq: float = param(1.0, "Hz", NONNEGATIVE, "the paper shows it only in a figure")
    onset: float = param(0.0, "s", NONNEGATIVE, "when it starts")


@_pytree
class Road:
    """Which road reads which field is declared by the road (roads.ROADS); `reads` here adds
    the other readers (the ride window starts at onset + fade)."""
    height: float = param(0.08, "m", FINITE, "bump peak (bump_hole, half_cosine), step height, or sine amplitude")
    onset: float = param(5.0, "s", NONNEGATIVE, "when the road starts", reads=_RIDE)
    duration: float = param(4.0, "s", POSITIVE, "one period of the bump")
    # iso8608 (docs/MODEL.md section 8.1): G_d(n) = gd0 (n / 0.1)^-waviness, n in cycles/m
    gd0: float = param(256e-6, "m^3", NONNEGATIVE, "G_d(n0) of the ISO 8608 road; class C's geometric mean")
    waviness: float = param(2.0, "1", POSITIVE, "the PSD's slope w")
    speed: float = param(20.0, "m/s", POSITIVE, "driving speed")
    seed: float = param(0.0, "1", SEED, "one seed is one spatial road (exact in float32)")
    fade: float = param(1.0, "s", NONNEGATIVE, "raised-cosine fade-in after the onset; also starts the ride window",
                        reads=_RIDE)
    freq: float = param(1.0, "Hz", POSITIVE, "sine road: z_r = height sin(2 pi freq (t - onset)) from the onset")


@_pytree
class Disturbance:
    constant: Constant = group(Constant)
    harmonic: Harmonic = group(Harmonic, linear=False)
    road: Road = group(Road, linear=False)  # who reads each field: the roads that declare it (roads.ROADS)


@_pytree
class Gains:
    """Controller gains. Which law reads which gain is declared by the law (controllers.LAWS)."""
    kp: float = param(0.3, "1", FINITE, "proportional gain (command per metre of error)", tunable=True)
    kd: float = param(0.05, "s", FINITE, "derivative gain", tunable=True)
    ka: float = param(29500.0, "N/m", NONNEGATIVE, "actuator gain", tunable=True)
    A: float = param(600.0, "kg/(m s)", FINITE, "ILC proportional constant", reads=_ILC, linear=False, tunable=True)
    B: float = param(550.0, "kg/m", FINITE, "ILC derivative constant", reads=_ILC, linear=False, tunable=True)
    ki: float = param(0.5, "1/s", NONNEGATIVE, "PID integral gain: F = ka (kp e + ki int e + kd e')", tunable=True)
    # LQI weights Q = diag(q1..q5) on x = (zs - r, zs', zu, zu', int e) and R = ru (docs/MODEL.md 8.4);
    # K is invariant when Q and R scale together, so ru stays fixed and the q's are tuned.
    q1: float = param(1.0e4, "1/m^2", NONNEGATIVE, "LQI weight on z_s - r", tunable=True)
    q2: float = param(100.0, "s^2/m^2", NONNEGATIVE, "LQI weight on z_s'", tunable=True)
    q3: float = param(100.0, "1/m^2", NONNEGATIVE, "LQI weight on z_u", tunable=True)
    q4: float = param(1.0, "s^2/m^2", NONNEGATIVE, "LQI weight on z_u'", tunable=True)
    q5: float = param(1.0e5, "1/(m s)^2", POSITIVE, "LQI weight on int e", tunable=True)
    ru: float = param(1.0e-6, "1/N^2", POSITIVE, "LQI weight on the force")
    antiwindup: float = param(1.0, "1", SWITCH, "1 stops the integrator while the clipped command would drive it further")
    # skyhook/groundhook (docs/MODEL.md 9.3): F = ka kp e - c_sky zs' + c_gnd zu', absolute velocities
    c_sky: float = param(2500.0, "N s/m", NONNEGATIVE, "skyhook damping", tunable=True)
    c_gnd: float = param(0.0, "N s/m", FINITE, "groundhook damping, any sign", tunable=True)


@_pytree
class AFC:
    mass0: float = param(290.0, "kg", POSITIVE, "initial (or fixed) estimated mass M^_0", reads=_AFC)
    tau_f: float = param(0.005, "s", POSITIVE, "`filtered` loop low-pass time constant", reads={**_AFC, "loop": ("filtered",)})
    Ts: float = param(0.001, "s", POSITIVE, "`sampled` loop sample period", reads=_SAMPLED)
    mass_min: float = param(-math.inf, "kg", FINITE, "ILC clamp (off by default)", infinite=True, reads=_LEARNING,
                            linear=False)
    mass_max: float = param(math.inf, "kg", FINITE, "ILC clamp (off by default)", infinite=True, reads=_LEARNING,
                            linear=False)
    delay: float = param(0.0, "1", SWITCH, "`sampled` loop: 1 = F_a[k] acts from t_{k+1} (one sample of computation delay)",
                         reads=_SAMPLED)


@_pytree
class Trial:
    """Iteration-domain learning (`mass: ilc-trial`, docs/MODEL.md 8.6): after trial j,
    M^_{j+1}(t) = clamp((1 - gamma) Q[M^_j + A_T e_j + B_T e_j'] + gamma M^_0) for t >= t_l."""
    A_T: float = param(600.0, "kg/m", FINITE, "per-trial gain on e")
    B_T: float = param(550.0, "kg s/m", FINITE, "per-trial gain on e'")
    f_Q: float = param(5.0, "Hz", above(0.0, 50.0), "-3 dB point of the zero-phase Butterworth Q (combined response)")
    t_l: float = param(2.0, "s", NONNEGATIVE, "start of the learning window (M^ keeps its previous value before it)")
    gamma: float = param(0.0, "1", UNIT_INTERVAL, "forgetting factor (1: every trial is trial 0)")


@_pytree
class Actuator:
    tau: float = param(0.0, "s", NONNEGATIVE, "first-order lag; 0 means no lag")
    f_max: float = param(math.inf, "N", POSITIVE, "saturation |F_a| <= f_max; inf means none", infinite=True)
    slew: float = param(math.inf, "N/s", POSITIVE, "slew-rate limit |dF_a/dt| of the lag state; inf means none "
                        "(needs tau > 0)", infinite=True, linear=False)


@_pytree
class Sensors:
    """Measurement errors (docs/MODEL.md 8.3): a_m = (1 + accel_scale) zs'' + accel_bias + n_a(t) and
    F_m = (1 + force_scale) F_a + force_bias + n_f(t) in AFC's estimate; position and velocity
    errors on the outer controller's z_s and z_s'. Noise: Gaussian with the given RMS, from `seed`;
    band-limited to `bandwidth` in continuous loops, one draw per sample in the `sampled` loop."""
    accel_scale: float = param(0.0, "1", above(-1.0), "accelerometer scale error", reads=_AFC)
    accel_bias: float = param(0.0, "m/s^2", FINITE, "accelerometer bias", reads=_AFC)
    accel_noise: float = param(0.0, "m/s^2", NONNEGATIVE, "accelerometer noise RMS", reads=_AFC)
    force_scale: float = param(0.0, "1", above(-1.0), "force-sensor scale error", reads=_AFC)
    force_bias: float = param(0.0, "N", FINITE, "force-sensor bias", reads=_AFC)
    force_noise: float = param(0.0, "N", NONNEGATIVE, "force-sensor noise RMS", reads=_AFC)
    position_bias: float = param(0.0, "m", FINITE, "bias of the measured z_s")
    position_noise: float = param(0.0, "m", NONNEGATIVE, "noise RMS of the measured z_s")
    velocity_bias: float = param(0.0, "m/s", FINITE, "bias of the measured z_s'")
    velocity_noise: float = param(0.0, "m/s", NONNEGATIVE, "noise RMS of the measured z_s'")
    # the sampled loop draws white noise per sample instead; above 200 Hz noise would set the step size alone
    bandwidth: float = param(50.0, "Hz", above(0.0, 200.0), "continuous-loop noise bandwidth", reads=_CONTINUOUS)
    seed: float = param(0.0, "1", SEED, "the noise's seed", reads={**_DRIVEN, "noisy": (True,)})


@_pytree
class Reference:
    height: float = param(0.04, "m", FINITE, "step reference at t = 0")


@_pytree
class Solver:
    rtol: float = param(1e-6, "1", POSITIVE, "relative tolerance")
    atol: float = param(1e-9, "1", POSITIVE, "absolute tolerance")
    h_min: float = param(0.0, "s", NONNEGATIVE, "a step this small is accepted whatever its error")
    h_max: float = param(math.inf, "s", POSITIVE, "largest step; also capped by the save grid", infinite=True)


@_pytree
class Bounds:
    """A lane whose state passes any of these stops with status `diverged` (docs/MODEL.md section 5).

    Runaway bounds, not the car's working space: the model is linear and has no bump stops,
    so a heavy load may compress the spring 0.5 m and still be a valid (if poor) answer. A wheel
    that runs away from the body is caught by the travel bound even while the body stays put.
    """
    body_travel: float = param(1.0, "m", POSITIVE, "|z_s|", infinite=True)
    suspension_travel: float = param(1.0, "m", POSITIVE, "|z_s - z_u|", infinite=True)
    tyre_deflection: float = param(0.5, "m", POSITIVE, "|z_u - z_r| (0.5 m is 125 kN on the paper's tyre, 36x its "
                                   "static load)", infinite=True)


@_pytree
class Tyre:
    unilateral: float = param(0.0, "1", SWITCH, "1: the contact force F_t is floored at 0 (the wheel can leave the road)")


@_pytree
class Stops:
    gap: float = param(math.inf, "m", POSITIVE, "suspension travel |z_s - z_u| at which the bump stop engages; inf: none",
                       infinite=True)
    k: float = param(200000.0, "N/m", NONNEGATIVE, "bump-stop stiffness beyond the gap", reads={"stops": (True, None)})


@_pytree
class Ride:
    delay: float = param(0.0, "s", NONNEGATIVE, "the ride window starts at t_w = road.onset + road.fade + delay")


@_pytree
class Params:
    vehicle: Vehicle = group(Vehicle)
    disturbance: Disturbance = group(Disturbance)
    gains: Gains = group(lambda: Gains())  # looked up when called: a registered law may add gains (rebuild)
    afc: AFC = group(AFC)
    actuator: Actuator = group(Actuator, reads=_DRIVEN)
    reference: Reference = group(Reference)
    solver: Solver = group(Solver, linear=False)
    bounds: Bounds = group(Bounds, linear=False)
    tyre: Tyre = group(Tyre, linear=False)
    stops: Stops = group(Stops, linear=False)
    ride: Ride = group(Ride, reads=_RIDE, linear=False)
    sensors: Sensors = group(Sensors, reads=_DRIVEN, linear=False)  # position and velocity errors, seed
    trial: Trial = group(Trial, reads=_TRIAL, linear=False)


@dataclass(frozen=True)
class Branches:
    """Which optional physics a compiled program holds: decided from the batch (core.resolve_auto),
    never chosen by the user. A branch left out is exact for that batch (no scenario uses it);
    None: not decided yet (a direct call), so compiled in."""

    lag: bool | None = None  # actuator.tau > 0 somewhere
    saturation: bool | None = None  # a finite actuator.f_max somewhere
    unilateral: bool | None = None  # the unilateral-tyre floor (tyre.unilateral = 1 somewhere)
    stops: bool | None = None  # bump stops (a finite stops.gap somewhere)
    sensors: bool | None = None  # any nonzero sensor error
    noise: tuple | None = None  # the sensor channels with noise somewhere (sensors.CHANNELS); None: all
    delay: bool | None = None  # afc.delay = 1 somewhere (sampled loop)
    slew: bool | None = None  # a finite actuator.slew somewhere
    # iso8608: (keys, cells) of the tabulated road (roads.iso_table), () the line sum at every call;
    # None: the line sum (a table when the batch's distinct roads fit roads.TABLE_BYTES)
    road_table: tuple | None = None

    def has(self, name: str) -> bool:
        """Is the on/off branch `name` (a bool field, not noise or road_table) compiled in: True, or
        not decided yet?"""
        return getattr(self, name) is not False


class Configuration:
    """A controller's words (`controller`, `loop`, `mass`, `outer`) decoded in one place: the outer
    law, whether AFC wraps it, whether its loop is sampled. `Static`, a sweep file's controller and
    a tune file's spec read them here; `controller` stays the label files and CSVs use."""

    @property
    def law(self) -> str | None:
        """The outer control law: the controller's own, AFC's `outer`, or None (passive)."""
        return self.outer if self.controller == "afc" else None if self.controller == "passive" else self.controller

    @property
    def afc(self) -> bool:
        """AFC wraps the outer law."""
        return self.controller == "afc"

    @property
    def sampled(self) -> bool:
        """AFC's sampled-data loop (zero-order hold at afc.Ts)."""
        return self.afc and self.loop == "sampled"

    def describe(self) -> str:
        """'pd', or 'afc, loop filtered, mass ilc' with ', outer hook' where the outer law is not PD."""
        if not self.afc:
            return self.controller
        return f"afc, loop {self.loop}, mass {self.mass}" + (f", outer {self.outer}" if self.outer != "pd" else "")


@dataclass(frozen=True)
class Static(Configuration):
    """What is fixed per compiled program (MODEL.md section 6): the user's choices, and in
    `branches` what the batch decided."""

    controller: str = "afc"
    loop: str = "filtered"
    mass: str = "ilc"
    road: str = "bump_hole"
    t_end: float = 20.0  # s
    dt_save: float = 1e-3  # metric grid spacing, s
    save_stride: int = 0  # keep a trajectory every `save_stride` grid points; 0: none
    points_per_step: int = 0  # grid points one step may cover, caps h; 0: auto (11 passive/pd, 5 afc; NOTES.md)
    max_steps: int = 0  # 0: chosen from t_end (and Ts in sampled mode)
    dtype: str = "float64"
    # Ride metrics (Wk filter states and windowed quadratures); None: on for the iso8608 road.
    ride: bool | None = None
    road_lines: int = 16  # iso8608: sinusoids per octave band, 8 bands: N = 128 (NOTES.md: convergence)
    outer: str = "pd"  # afc: the outer law its estimate is added to (OUTERS)
    spectral_road: str = "band"  # the spectral metrics' road model (SPECTRAL_ROADS; afcjax.analysis.spectral)
    branches: Branches = Branches()

    def with_branches(self, **flags) -> "Static":
        """This configuration with some branches decided."""
        return dataclasses.replace(self, branches=dataclasses.replace(self.branches, **flags))

    @property
    def n_grid(self) -> int:
        return int(round(self.t_end / self.dt_save))


# ---------------------------------------------------------------- paths


def leaf_paths(tree=None) -> list[str]:
    """Dotted names of every numeric parameter, e.g. 'vehicle.payload'."""
    tree = Params() if tree is None else tree
    out = []
    for f in dataclasses.fields(tree):
        v = getattr(tree, f.name)
        out += [f"{f.name}.{p}" for p in leaf_paths(v)] if dataclasses.is_dataclass(v) else [f.name]
    return out


def declarations(tree=None, prefix: str = "") -> dict:
    """{dotted path: Spec} of every group and parameter, groups before their members."""
    tree = Params() if tree is None else tree
    out = {}
    for f in dataclasses.fields(tree):
        path, v = prefix + f.name, getattr(tree, f.name)
        if dataclasses.is_dataclass(v):
            out[path] = f.metadata["group"]
            out.update(declarations(v, path + "."))
        else:
            out[path] = f.metadata["spec"]
    return out


def get_path(tree, path: str):
    for part in path.split("."):
        tree = getattr(tree, part)
    return tree


def set_path(tree, path: str, value):
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(tree, **{head: value})
    return dataclasses.replace(tree, **{head: set_path(getattr(tree, head), rest, value)})


def closest(name: str, options) -> str | None:
    import difflib

    hit = difflib.get_close_matches(name, list(options), n=1, cutoff=0.5)
    return hit[0] if hit else None


def unknown_path_message(path: str) -> str:
    hint = closest(path, PATHS)
    msg = f"unknown parameter {path!r}"
    return msg + (f"; did you mean {hint!r}?" if hint else f"; known: {', '.join(PATHS)}")


def with_overrides(params: Params, overrides: dict) -> Params:
    for path, value in overrides.items():
        if path not in PATHS:
            raise ValueError(unknown_path_message(path))
        params = set_path(params, path, value)
    return params


# ---------------------------------------------------------------- checks

def rule(path: str) -> tuple[Rule, bool]:
    """(allowed values, whether inf is allowed) of a parameter or derived axis."""
    spec = DERIVED[path].spec if path in DERIVED else SPECS[path]
    return spec.rule, spec.infinite


def allowed(path: str) -> str:
    return rule(path)[0].text


def unphysical(path: str, value) -> np.ndarray:
    """Bool mask, True where an entry of `value` is not allowed for parameter `path`."""
    r, infinite = rule(path)
    return r.bad(np.asarray(value, dtype=float), infinite)


def check_value(path: str, value) -> None:
    """Raise ValueError naming `path` if any entry of `value` is not physical."""
    a = np.asarray(value, dtype=float)
    if a.size == 0:
        raise ValueError(f"parameter {path!r} must be {allowed(path)}; it is empty")
    bad = unphysical(path, a)
    if bad.any():
        x = a[bad].flat[0]
        what = "it is NaN" if np.isnan(x) else "it is infinite" if np.isinf(x) else (
            "got values other than 0 and 1" if rule(path)[0].kind == "switch" else f"got {x:g}")
        raise ValueError(f"parameter {path!r} must be {allowed(path)}; {what}")


def check_static(static: Static) -> None:
    for name, options in (("controller", CONTROLLERS), ("loop", LOOPS), ("mass", MASS_LAWS), ("road", ROADS),
                          ("outer", OUTERS), ("spectral_road", SPECTRAL_ROADS)):
        value = getattr(static, name)
        if value not in options:
            raise ValueError(f"unknown {name} {value!r}; choose one of {', '.join(options)}")
    if not static.t_end > 0:
        raise ValueError(f"t_end must be > 0 s; got {static.t_end}")
    if not 0 < static.dt_save <= static.t_end:
        raise ValueError(f"dt_save must be in (0, t_end]; got {static.dt_save}")
    if static.dtype not in ("float64", "float32"):
        raise ValueError(f"dtype must be 'float64' or 'float32'; got {static.dtype!r}")
    if static.points_per_step == 1 or static.points_per_step < 0:
        raise ValueError("points_per_step must be >= 2 (or 0 for automatic)")
    if static.max_steps < 0 or static.save_stride < 0:
        raise ValueError("max_steps and save_stride must be >= 0")
    if not 1 <= static.road_lines <= 256:
        raise ValueError(f"road_lines (sinusoids per octave band) must be 1 to 256; got {static.road_lines}")
    if static.mass == "ilc-trial" and static.loop == "ideal":
        raise ValueError("mass 'ilc-trial' runs the filtered or sampled AFC loop; the 'ideal' loop is refused "
                         "(its algebraic loop divides by M^, which learning may drive through 0)")


def check_params(params: Params, static: Static) -> None:
    """Every value physical, and no constraint of CONSTRAINTS broken; ValueError names the first
    offending scenario (batch index) otherwise."""
    for path in PATHS:
        check_value(path, get_path(params, path))
    for c in CONSTRAINTS:
        if applies(c.where, static):
            i, text = c.first_broken({p: get_path(params, p) for p in c.paths}, static)
            if i is not None:
                raise ValueError(f"scenario {i} ({text}): {c.message}")


# ---------------------------------------------------------------- which configuration reads what

def applies(where, static: Static) -> bool:
    """True if `static` matches every {field: allowed values} of `where` (a Static or Branches
    field; empty: always); a tuple of such dicts applies if any of them does."""
    if isinstance(where, tuple):
        return any(applies(w, static) for w in where)
    special = {"ride": lambda: ride_on(static), "law": lambda: static.law,  # ride: the automatic choice too
               "driven": lambda: static.law is not None, "controller_is_afc": lambda: static.afc,
               "noisy": lambda: _noisy(static)}
    branch = {f.name for f in dataclasses.fields(Branches)}
    field_of = lambda k: special[k]() if k in special else getattr(static.branches if k in branch else static, k)
    return all(field_of(k) in v for k, v in where.items())


def _noisy(static: Static) -> bool:
    """Some noise the configuration reads is on (Branches.noise, resolved by core.resolve_auto; None: maybe)."""
    noise = static.branches.noise
    return noise is None or any(c in noise for c in read_channels(static.afc))


def ride_on(static: Static) -> bool:
    """Are the ride metrics (Wk states, windowed quadratures) computed? Default: on the iso8608 road."""
    return PROFILES[static.road].ride if static.ride is None else bool(static.ride)


# The spectral and envelope metrics (docs/MODEL.md 9.1-9.2) also read the ISO road's parameters.
SPECTRAL_READS = ("disturbance.road.gd0", "disturbance.road.waviness", "disturbance.road.speed", "disturbance.road.class")


_ROAD_FIELDS = "disturbance.road."


def _road_reads(name: str, also):
    """A road field is read by the roads that declare it (roads.ROADS) and by `also` (its own reads)."""
    by_road = {"road": tuple(r for r, profile in PROFILES.items() if name in profile.reads)}
    return (by_road, *(also if isinstance(also, tuple) else (also,))) if also is not None else by_road


def _law_reads(name: str):
    """A gain without its own `reads` is read by the laws that declare it (controllers.LAWS)."""
    return {"law": tuple(law for law, d in LAWS.items() if name in d.gains)}


def uses(static: Static, path: str) -> bool:
    """Does this configuration read parameter `path` (a derived path: the one it sets)?"""
    path = DERIVED[path].target if path in DERIVED else path
    while path:
        if path in USES:
            return applies(USES[path], static)
        path = path.rpartition(".")[0]
    return True


@dataclass(frozen=True)
class Constraint:
    """A contradiction between parameters, or between a parameter and the configuration."""

    paths: tuple  # the parameters it reads
    bad: object  # ({path: array}, Static) -> bool array, True where broken
    message: str
    where: dict = field(default_factory=dict)  # the configurations it applies to (as in USES)

    def first_broken(self, values: dict, static: Static):
        """(index, 'path=value, ...') of the first entry that breaks it, or (None, '')."""
        v = dict(zip(values, np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, float)) for x in values.values()))))
        bad = np.broadcast_to(self.bad(v, static), next(iter(v.values())).shape)
        if not bad.any():
            return None, ""
        i = int(np.argmax(bad))
        return i, ", ".join(f"{p}={v[p][i]:g}" for p in self.paths)


_IDEAL_AFC = {"controller": ("afc",), "loop": ("ideal",)}
SENSOR_PATHS = tuple(f"sensors.{f.name}" for f in dataclasses.fields(Sensors)
                     if f.name not in ("bandwidth", "seed"))  # the errors: all 0 means perfect sensors
SENSOR_ERRORS = tuple(f"sensors.{q}_{e}" for q in ("accel", "force") for e in ("scale", "bias", "noise"))
CONSTRAINTS = (
    Constraint(("actuator.tau",), lambda v, s: v["actuator.tau"] > 0,
               "afc loop 'ideal' solves the algebraic loop exactly and cannot honour an actuator lag; "
               "set actuator.tau = 0, or use loop 'filtered' or 'sampled'", _IDEAL_AFC),
    Constraint(("actuator.f_max",), lambda v, s: np.isfinite(v["actuator.f_max"]),
               "afc loop 'ideal' solves the algebraic loop exactly and cannot honour a saturation; "
               "set actuator.f_max = inf, or use loop 'filtered' or 'sampled'", _IDEAL_AFC),
    Constraint(("afc.mass_min", "afc.mass_max"), lambda v, s: v["afc.mass_min"] >= v["afc.mass_max"],
               "afc.mass_min must be below afc.mass_max", _LEARNING),
    Constraint(("trial.t_l",), lambda v, s: v["trial.t_l"] >= s.t_end,
               "the learning window starts at trial.t_l and must start before t_end", _TRIAL),
    Constraint(SENSOR_ERRORS, lambda v, s: np.any([v[p] != 0 for p in SENSOR_ERRORS], axis=0),
               "afc loop 'ideal' solves the algebraic loop with perfect sensors and cannot honour an "
               "accelerometer or force-sensor error; set them to 0, or use loop 'filtered' or 'sampled'", _IDEAL_AFC),
    Constraint(("actuator.slew", "actuator.tau"), lambda v, s: np.isfinite(v["actuator.slew"]) & (v["actuator.tau"] <= 0),
               "actuator.slew limits the rate of the actuator's lag state and needs actuator.tau > 0", _DRIVEN),
    Constraint(("gains.kp", "gains.ka"), lambda v, s: (v["gains.kp"] <= 0) | (v["gains.ka"] <= 0),
               "AFC around hook needs gains.kp > 0 and gains.ka > 0: without a position term the filtered loop has an "
               "exact zero pole (docs/MODEL.md 9.3); use controller hook alone for pure skyhook/groundhook",
               {"controller": ("afc",), "law": ("hook",)}),
    Constraint(("solver.h_min", "solver.h_max"), lambda v, s: v["solver.h_min"] > v["solver.h_max"],
               "solver.h_min must not exceed solver.h_max"),
    Constraint(("disturbance.road.onset", "disturbance.road.fade", "ride.delay"),
               lambda v, s: v["disturbance.road.onset"] + v["disturbance.road.fade"] + v["ride.delay"] >= s.t_end,
               "the ride window starts at road.onset + road.fade + ride.delay and must start before t_end; "
               "lengthen t_end or move the onset", {"ride": (True,)}),
)


# ---------------------------------------------------------------- units and derived axes

class Derived(NamedTuple):
    """An axis computed per scenario into the parameter `target` (resolve_derived)."""
    target: str
    description: str
    reads: tuple  # the other parameters it reads
    spec: Spec


DERIVED = {
    "afc.mass0_ratio": Derived("afc.mass0", "M^_0 / m_s, with m_s = ms0 + payload", ("vehicle.ms0", "vehicle.payload"),
                               Spec("1", POSITIVE, "M^_0 / m_s", False, None, True, False)),
    "disturbance.road.class": Derived("disturbance.road.gd0", "ISO 8608 road class, G_d(n0) its geometric mean", (),
                                      Spec("", Rule("a class letter A to H", lo=0, hi=len(ROAD_CLASSES) - 1, kind="letter"),
                                           "ISO 8608 class", False, None, True, False)),
    "actuator.bandwidth": Derived("actuator.tau", "actuator bandwidth 1 / (2 pi tau_a)", (),
                                  Spec("Hz", POSITIVE, "1 / (2 pi actuator.tau)", False, None, True, False)),
}
# Derived axes whose values are labels: stored as their index, shown as the label.
LABELS = {"disturbance.road.class": tuple(ROAD_CLASSES)}


def class_gd0(index):
    """G_d(n0) of ISO 8608 class index k (A = 0): the class's geometric mean 16e-6 * 4**k m^3."""
    return 16e-6 * 4.0 ** np.asarray(index, float)


def resolve_derived(overrides: dict) -> dict:
    """Replace derived paths by the parameters they set, e.g. mass0 = ratio * (ms0 + payload)."""
    out = dict(overrides)
    if "afc.mass0_ratio" in out:
        ratio = np.asarray(out.pop("afc.mass0_ratio"), dtype=float)
        ms = np.asarray(out.get("vehicle.ms0", Vehicle.ms0), float) + np.asarray(out.get("vehicle.payload", 0.0), float)
        out["afc.mass0"] = ratio * ms
    if "actuator.bandwidth" in out:
        with np.errstate(divide="ignore"):
            out["actuator.tau"] = 1.0 / (2 * np.pi * np.asarray(out.pop("actuator.bandwidth"), float))
    if "disturbance.road.class" in out:
        out["disturbance.road.gd0"] = class_gd0(out.pop("disturbance.road.class"))
    return out


# ---------------------------------------------------------------- tables generated from the declarations

_DECLARED_GAINS = Gains


def _gains_class(extra: dict):
    """Gains with the fields a registered law declares (registry.register) after the built-in ones."""
    if not extra:
        return _DECLARED_GAINS
    fields_ = [(f.name, f.default, f.metadata) for f in dataclasses.fields(_DECLARED_GAINS)]
    fields_ += [(name, f.default, f.metadata) for name, f in extra.items()]
    ns = {"__annotations__": {n: "float" for n, _, _ in fields_}, "__module__": __name__, "__qualname__": "Gains",
          "__doc__": _DECLARED_GAINS.__doc__, **{n: field(default=d, metadata=m) for n, d, m in fields_}}
    return _pytree(type("Gains", (), ns))


def tunable_gains() -> tuple:
    """The gains a tuner may move (declared `tunable`); a configuration tunes those it reads."""
    return tuple(f.name for f in dataclasses.fields(Gains) if f.metadata["spec"].tunable)


def rebuild() -> None:
    """Generate the tables (paths, units, rules, the use table, controller names) from the
    declarations above and controllers.LAWS; run at import and by registry.register."""
    global Gains, PATHS, SPECS, UNITS, USES, LINEAR_UNREAD, CONTROLLERS, OUTERS, ROADS
    extra = {}
    for law in LAWS.values():
        for name, f in law.declares.items():
            if name in extra and extra[name].metadata != f.metadata:
                raise ValueError(f"two registered laws declare gain {name!r} differently; declare it once")
            if "spec" not in f.metadata:
                raise ValueError(f"gain {name!r} must be declared with declare.param(...)")
            extra[name] = f
    clash = set(extra) & {f.name for f in dataclasses.fields(_DECLARED_GAINS)}
    if clash:
        raise ValueError(f"a registered law declares gains that exist already: {', '.join(sorted(clash))}")
    Gains = _gains_class(extra)
    decl = declarations()
    PATHS = tuple(leaf_paths())
    SPECS = {p: decl[p] for p in PATHS}
    UNITS = {**{p: s.unit for p, s in SPECS.items()}, **{p: d.spec.unit for p, d in DERIVED.items()}}
    USES = {}
    for path, spec in decl.items():
        reads = spec.reads
        if reads is None and path.startswith("gains.") and path in SPECS:
            reads = _law_reads(path.partition(".")[2])
            if not reads["law"]:
                raise ValueError(f"{path} has no `reads` and no law lists it among its gains: nothing would read it")
        if path.startswith(_ROAD_FIELDS):
            reads = _road_reads(path.removeprefix(_ROAD_FIELDS), reads)
        if reads is not None:
            USES[path] = reads
    LINEAR_UNREAD = tuple(p for p, s in decl.items() if not s.linear)
    OUTERS = tuple(LAWS)  # the laws AFC may wrap (Static.outer); each is also a controller of its own
    CONTROLLERS = ("passive", *LAWS, "afc")
    ROADS = tuple(PROFILES)


rebuild()
