"""Scenario parameters as frozen pytrees of arrays (MODEL.md sections 1-4).

Every numeric field is a pytree leaf, so any of them can differ across a batch.
Names that pick code paths (controller, loop, mass law, road shape) live in
`Static`, which is hashable and fixed per compiled program.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import jax
import numpy as np

CONTROLLERS = ("passive", "pd", "pid", "lqi", "hook", "afc")
OUTERS = ("pd", "pid", "lqi", "hook")  # the law AFC adds its estimate to (Static.outer); pd, pid, lqi alone are these laws
LOOPS = ("filtered", "ideal", "sampled")
MASS_LAWS = ("fixed", "ilc", "ilc-trial")  # ilc-trial: afcjax.ilc only (docs/MODEL.md 8.6)
ROADS = ("bump_hole", "step", "half_cosine", "flat", "iso8608", "sine")
SPECTRAL_ROADS = ("band", "rational")  # the road models of the spectral metrics (docs/MODEL.md 9.1)
ROAD_CLASSES = "ABCDEFGH"  # ISO 8608 classes; G_d(n0) geometric means 16e-6 * 4**k m^3 (FIELD_NOTES.md)


def _pytree(cls):
    cls = dataclass(frozen=True)(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    return jax.tree_util.register_dataclass(cls, data_fields=names, meta_fields=[])


@_pytree
class Vehicle:
    ms0: float = 290.0  # nominal sprung mass, kg
    payload: float = 0.0  # payload on the body, kg
    mu: float = 59.0  # unsprung mass, kg
    ks: float = 18812.0  # suspension stiffness, N/m
    c: float = 3000.0  # suspension damping, N s/m
    kt: float = 250000.0  # tyre stiffness, N/m
    g: float = 9.81  # gravity, m/s^2
    payload_weight: float = 1.0  # 1: payload adds weight as well as inertia; 0: inertia only


@_pytree
class Constant:
    on: float = 1.0  # switch, 0 or 1
    force: float = 3500.0  # downward on the body, N
    onset: float = 0.0  # s


@_pytree
class Harmonic:
    on: float = 1.0  # switch, 0 or 1
    amplitude: float = 100.0  # downward on the body, N
    freq: float = 1.0  # Hz (the paper shows it only in a figure)
    onset: float = 0.0  # s


@_pytree
class Road:
    height: float = 0.08  # bump peak (bump_hole, half_cosine) or step height, m
    onset: float = 5.0  # s
    duration: float = 4.0  # one period of the bump, s
    # iso8608 (docs/MODEL.md section 8.1): G_d(n) = gd0 (n / 0.1)^-waviness, n in cycles/m
    gd0: float = 256e-6  # m^3; class C's geometric mean
    waviness: float = 2.0  # w, 1
    speed: float = 20.0  # m/s
    seed: float = 0.0  # integer 0 .. 2**24 - 1 (exact in float32); one seed is one spatial road
    fade: float = 1.0  # raised-cosine fade-in after the onset, s; also starts the ride window
    freq: float = 1.0  # sine road: z_r = height sin(2 pi freq (t - onset)) from the onset, Hz


@_pytree
class Disturbance:
    constant: Constant = field(default_factory=Constant)
    harmonic: Harmonic = field(default_factory=Harmonic)
    road: Road = field(default_factory=Road)


@_pytree
class Gains:
    kp: float = 0.3  # proportional gain, 1/m * m (dimensionless command per metre of error)
    kd: float = 0.05  # derivative gain, s
    ka: float = 29500.0  # actuator gain, N/m
    A: float = 600.0  # ILC proportional constant, kg/(m s)
    B: float = 550.0  # ILC derivative constant, kg/m
    ki: float = 0.5  # PID integral gain, 1/s (F = ka (kp e + ki int e + kd e'))
    # LQI weights Q = diag(q1..q5) on x = (zs - r, zs', zu, zu', int e) and R = ru (docs/MODEL.md 8.4);
    # K is invariant when Q and R scale together, so ru stays fixed and the q's are tuned.
    q1: float = 1.0e4  # 1/m^2
    q2: float = 100.0  # s^2/m^2
    q3: float = 100.0  # 1/m^2
    q4: float = 1.0  # s^2/m^2
    q5: float = 1.0e5  # 1/(m s)^2
    ru: float = 1.0e-6  # 1/N^2
    antiwindup: float = 1.0  # PID, LQI: 1 stops the integrator while the clipped command would drive it further
    # skyhook/groundhook (docs/MODEL.md 9.3): F = ka kp e - c_sky zs' + c_gnd zu', absolute velocities
    c_sky: float = 2500.0  # N s/m
    c_gnd: float = 0.0  # N s/m, any sign


@_pytree
class AFC:
    mass0: float = 290.0  # initial (or fixed) estimated mass M^_0, kg
    tau_f: float = 0.005  # `filtered` loop low-pass time constant, s
    Ts: float = 0.001  # `sampled` loop sample period, s
    mass_min: float = -math.inf  # ILC clamp, kg (off by default)
    mass_max: float = math.inf  # ILC clamp, kg (off by default)
    delay: float = 0.0  # `sampled` loop: 1 = F_a[k] acts from t_{k+1} (a one-sample computation delay)


@_pytree
class Trial:
    """Iteration-domain learning (`mass: ilc-trial`, docs/MODEL.md 8.6): after trial j,
    M^_{j+1}(t) = clamp((1 - gamma) Q[M^_j + A_T e_j + B_T e_j'] + gamma M^_0) for t >= t_l."""
    A_T: float = 600.0  # per-trial gain on e, kg/m
    B_T: float = 550.0  # per-trial gain on e', kg s/m
    f_Q: float = 5.0  # -3 dB point of the zero-phase Butterworth Q (combined response), Hz (at most 50)
    t_l: float = 2.0  # start of the learning window, s (M^ keeps its previous value before it)
    gamma: float = 0.0  # forgetting factor, 0 to 1 (1: every trial is trial 0)


@_pytree
class Actuator:
    tau: float = 0.0  # first-order lag, s; 0 means no lag
    f_max: float = math.inf  # saturation |F_a| <= f_max, N; inf means none
    slew: float = math.inf  # slew-rate limit |dF_a/dt| of the lag state, N/s; inf means none (needs tau > 0)


@_pytree
class Sensors:
    """Measurement errors (docs/MODEL.md 8.3): a_m = (1 + accel_scale) zs'' + accel_bias + n_a(t) and
    F_m = (1 + force_scale) F_a + force_bias + n_f(t) in AFC's estimate; position and velocity
    errors on the outer controller's z_s and z_s'. Noise: Gaussian with the given RMS, from `seed`;
    band-limited to `bandwidth` in continuous loops, one draw per sample in the `sampled` loop."""
    accel_scale: float = 0.0  # 1
    accel_bias: float = 0.0  # m/s^2
    accel_noise: float = 0.0  # RMS, m/s^2
    force_scale: float = 0.0  # 1
    force_bias: float = 0.0  # N
    force_noise: float = 0.0  # RMS, N
    position_bias: float = 0.0  # m
    position_noise: float = 0.0  # RMS, m
    velocity_bias: float = 0.0  # m/s
    velocity_noise: float = 0.0  # RMS, m/s
    bandwidth: float = 50.0  # continuous-loop noise bandwidth, Hz (at most 200)
    seed: float = 0.0  # integer 0 .. 2**24 - 1


@_pytree
class Reference:
    height: float = 0.04  # step reference at t = 0, m


@_pytree
class Solver:
    rtol: float = 1e-6
    atol: float = 1e-9
    h_min: float = 0.0  # s; a step this small is accepted whatever its error
    h_max: float = math.inf  # s; also capped by the save grid (see Static)


@_pytree
class Bounds:
    """A lane whose state passes any of these stops with status `diverged` (docs/MODEL.md section 5).

    Runaway bounds, not the car's working space: the model is linear and has no bump stops,
    so a heavy load may compress the spring 0.5 m and still be a valid (if poor) answer. A wheel
    that runs away from the body is caught by the travel bound even while the body stays put.
    """
    body_travel: float = 1.0  # |z_s|, m
    suspension_travel: float = 1.0  # |z_s - z_u|, m
    tyre_deflection: float = 0.5  # |z_u - z_r|, m (0.5 m is 125 kN on the paper's tyre, 36x its static load)


@_pytree
class Tyre:
    unilateral: float = 0.0  # 1: the contact force F_t is floored at 0 (the wheel can leave the road)


@_pytree
class Stops:
    gap: float = math.inf  # suspension travel |z_s - z_u| at which the bump stop engages, m; inf: none
    k: float = 200000.0  # bump-stop stiffness beyond the gap, N/m


@_pytree
class Ride:
    delay: float = 0.0  # the ride window starts at t_w = road.onset + road.fade + delay, s


@_pytree
class Params:
    vehicle: Vehicle = field(default_factory=Vehicle)
    disturbance: Disturbance = field(default_factory=Disturbance)
    gains: Gains = field(default_factory=Gains)
    afc: AFC = field(default_factory=AFC)
    actuator: Actuator = field(default_factory=Actuator)
    reference: Reference = field(default_factory=Reference)
    solver: Solver = field(default_factory=Solver)
    bounds: Bounds = field(default_factory=Bounds)
    tyre: Tyre = field(default_factory=Tyre)
    stops: Stops = field(default_factory=Stops)
    ride: Ride = field(default_factory=Ride)
    sensors: Sensors = field(default_factory=Sensors)
    trial: Trial = field(default_factory=Trial)


@dataclass(frozen=True)
class Static:
    """What is fixed per compiled program (MODEL.md section 6)."""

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
    # Compile the actuator lag / saturation branches; None: decided from the batch (core.resolve_auto).
    lag: bool | None = None
    saturation: bool | None = None
    unilateral: bool | None = None  # the unilateral-tyre floor (tyre.unilateral = 1 somewhere)
    stops: bool | None = None  # bump stops (a finite stops.gap somewhere)
    # Ride metrics (Wk filter states and windowed quadratures); None: on for the iso8608 road.
    ride: bool | None = None
    road_lines: int = 16  # iso8608: sinusoids per octave band, 8 bands: N = 128 (NOTES.md: convergence)
    outer: str = "pd"  # afc: the outer law its estimate is added to (OUTERS)
    spectral_road: str = "band"  # the spectral metrics' road model (SPECTRAL_ROADS; afcjax.spectral)
    # Compiled in only if some scenario uses them (None: decided from the batch, as lag):
    sensors: bool | None = None  # any nonzero sensor error
    noise: tuple | None = None  # the sensor channels with noise somewhere (sensors.CHANNELS); None: all
    delay: bool | None = None  # afc.delay = 1 somewhere (sampled loop)
    slew: bool | None = None  # a finite actuator.slew somewhere

    @property
    def law(self) -> str | None:
        """The outer control law: the controller's own, AFC's `outer`, or None (passive)."""
        return self.outer if self.controller == "afc" else None if self.controller == "passive" else self.controller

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
        if dataclasses.is_dataclass(v):
            out += [f"{f.name}.{p}" for p in leaf_paths(v)]
        else:
            out.append(f.name)
    return out


PATHS = tuple(leaf_paths())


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

_POSITIVE = {
    "vehicle.ms0", "vehicle.mu", "vehicle.ks", "vehicle.kt", "vehicle.g",
    "afc.tau_f", "afc.Ts", "solver.rtol", "solver.atol", "disturbance.road.duration",
    "afc.mass0", "actuator.f_max", "solver.h_max",
    "bounds.body_travel", "bounds.suspension_travel", "bounds.tyre_deflection",
    "disturbance.road.speed", "disturbance.road.waviness", "stops.gap", "disturbance.road.freq",
    "gains.q5", "gains.ru", "actuator.slew",
    "actuator.bandwidth", "afc.mass0_ratio",  # derived axes with their own rule
}
_NONNEGATIVE = {
    "vehicle.payload", "vehicle.c", "gains.ka", "actuator.tau", "disturbance.harmonic.freq",
    "solver.h_min", "disturbance.constant.onset", "disturbance.harmonic.onset",
    "disturbance.road.onset", "disturbance.road.gd0", "disturbance.road.fade", "stops.k", "ride.delay",
    "gains.ki", "gains.c_sky", "gains.q1", "gains.q2", "gains.q3", "gains.q4",
    "sensors.accel_noise", "sensors.force_noise", "sensors.position_noise", "sensors.velocity_noise",
    "trial.t_l",
}
SEED_LIMIT = 2**24  # seeds are exact integers in float32 below this
_INTEGER = {"disturbance.road.seed": (0, SEED_LIMIT - 1), "sensors.seed": (0, SEED_LIMIT - 1)}
MAY_BE_INFINITE = {"afc.mass_min", "afc.mass_max", "actuator.f_max", "solver.h_max", "bounds.body_travel",
                   "bounds.suspension_travel", "bounds.tyre_deflection", "stops.gap", "actuator.slew"}
_SWITCH = {"vehicle.payload_weight", "disturbance.constant.on", "disturbance.harmonic.on", "tyre.unilateral",
           "afc.delay", "gains.antiwindup"}
# (low, high): low < value <= high. Noise above 200 Hz would set the step size alone; a scale
# error of -1 or below would make the sensor read zero or flip its sign.
_RANGE = {"sensors.bandwidth": (0.0, 200.0), "sensors.accel_scale": (-1.0, math.inf),
          "sensors.force_scale": (-1.0, math.inf), "trial.f_Q": (0.0, 50.0)}
_UNIT = {"trial.gamma"}  # closed [0, 1]


def allowed(path: str) -> str:
    if path in _POSITIVE:
        return "a number > 0"
    if path in _NONNEGATIVE:
        return "a number >= 0"
    if path in _SWITCH:
        return "0 or 1"
    if path in _INTEGER:
        return "an integer from {} to {:,}".format(*_INTEGER[path])
    if path in _UNIT:
        return "a number from 0 to 1"
    if path in _RANGE:
        lo, hi = _RANGE[path]
        return f"a number > {lo:g}" + (f" and <= {hi:g}" if np.isfinite(hi) else "")
    return "a finite number"


def unphysical(path: str, value) -> np.ndarray:
    """Bool mask, True where an entry of `value` is not allowed for parameter `path`."""
    a = np.asarray(value, dtype=float)
    bad = np.isnan(a)
    if path in _POSITIVE:
        bad |= a <= 0
    elif path in _NONNEGATIVE:
        bad |= a < 0
    elif path in _SWITCH:
        bad |= ~np.isin(a, (0.0, 1.0))
    elif path in _INTEGER:
        lo, hi = _INTEGER[path]
        bad |= (a != np.round(a)) | (a < lo) | (a > hi)
    elif path in _UNIT:
        bad |= (a < 0) | (a > 1)
    elif path in _RANGE:
        lo, hi = _RANGE[path]
        bad |= (a <= lo) | (a > hi)
    if path not in MAY_BE_INFINITE:
        bad |= np.isinf(a)
    return bad


def check_value(path: str, value) -> None:
    """Raise ValueError naming `path` if any entry of `value` is not physical."""
    a = np.asarray(value, dtype=float)
    if a.size == 0:
        raise ValueError(f"parameter {path!r} must be {allowed(path)}; it is empty")
    bad = unphysical(path, a)
    if bad.any():
        x = a[bad].flat[0]
        what = "it is NaN" if np.isnan(x) else "it is infinite" if np.isinf(x) else (
            "got values other than 0 and 1" if path in _SWITCH else f"got {x:g}")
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
    """True if `static` matches every {field: allowed values} of `where` (empty: always);
    a tuple of such dicts applies if any of them does."""
    if isinstance(where, tuple):
        return any(applies(w, static) for w in where)
    special = {"ride": lambda: ride_on(static), "law": lambda: static.law}  # ride: the automatic choice too
    field_of = lambda k: special[k]() if k in special else getattr(static, k)
    return all(field_of(k) in v for k, v in where.items())


def ride_on(static: Static) -> bool:
    """Are the ride metrics (Wk states, windowed quadratures) computed? Default: on the iso8608 road."""
    return static.road == "iso8608" if static.ride is None else bool(static.ride)


_DRIVEN = {"controller": ("pd", "pid", "lqi", "hook", "afc")}  # an actuator and a tracking law
_AFC = {"controller": ("afc",)}
_ILC = {"controller": ("afc",), "mass": ("ilc",)}
_TRIAL = {"controller": ("afc",), "mass": ("ilc-trial",)}
_LEARNING = {"controller": ("afc",), "mass": ("ilc", "ilc-trial")}  # the clamp
_SAMPLED = {"controller": ("afc",), "loop": ("sampled",)}
_CONTINUOUS = ({"controller": ("pd", "pid", "lqi", "hook")}, {"controller": ("afc",), "loop": ("filtered",)})
_LQI = {"law": ("lqi",)}
# Which configurations read each parameter: a path or a group, most specific entry first;
# a parameter under no entry is read by every configuration. A swept parameter that a
# controller does not read gets a warning (its rows would only repeat), not an error: several
# controllers share a sweep. New controllers, loops, mass laws and roads extend this table.
# "law" is the outer control law (Static.law): a controller's own, or AFC's `outer`.
USES = {
    "gains.kp": {"law": ("pd", "pid", "hook")}, "gains.kd": {"law": ("pd", "pid")},
    "gains.ka": {"law": ("pd", "pid", "hook")}, "gains.c_sky": {"law": ("hook",)}, "gains.c_gnd": {"law": ("hook",)},
    "gains.ki": {"law": ("pid",)}, "gains.antiwindup": {"law": ("pid", "lqi")},
    **{f"gains.{q}": _LQI for q in ("q1", "q2", "q3", "q4", "q5", "ru")},
    "gains.A": _ILC, "gains.B": _ILC, "afc.mass_min": _LEARNING, "afc.mass_max": _LEARNING, "trial": _TRIAL,
    "afc.mass0": _AFC,
    "afc.tau_f": {**_AFC, "loop": ("filtered",)},
    "afc.Ts": _SAMPLED, "afc.delay": _SAMPLED,
    "actuator": _DRIVEN,
    "sensors": _DRIVEN,  # position and velocity errors, seed
    "sensors.accel_scale": _AFC, "sensors.accel_bias": _AFC, "sensors.accel_noise": _AFC,
    "sensors.force_scale": _AFC, "sensors.force_bias": _AFC, "sensors.force_noise": _AFC,
    "sensors.bandwidth": _CONTINUOUS,  # the sampled loop draws white noise per sample instead
    "disturbance.road.duration": {"road": ("bump_hole", "half_cosine")},
    "disturbance.road.height": {"road": ("bump_hole", "half_cosine", "step", "sine")},
    "disturbance.road.freq": {"road": ("sine",)},
    "disturbance.road.onset": ({"road": ("bump_hole", "half_cosine", "step", "iso8608", "sine")}, {"ride": (True,)}),
    # the fade also starts the ride window (t_w = onset + fade + ride.delay)
    "disturbance.road.fade": ({"road": ("iso8608",)}, {"ride": (True,)}),
    "disturbance.road": {"road": ("iso8608",)},  # gd0, waviness, speed, seed (and class)
    "ride": {"ride": (True,)},
    "stops.k": {"stops": (True, None)},
}


# What the linear analysis (afcjax.linear, docs/MODEL.md 8.5) does not read: it linearises with M^
# fixed, at z_r = 0 and F_d = F_c, without the harmonic force, sensor errors, stops, unilateral tyre
# or integrator settings. A sweep of linear metrics only warns for these, as for USES.
# The spectral and envelope metrics (docs/MODEL.md 9.1-9.2) also read the ISO road's parameters.
SPECTRAL_READS = ("disturbance.road.gd0", "disturbance.road.waviness", "disturbance.road.speed", "disturbance.road.class")
LINEAR_UNREAD = ("gains.A", "gains.B", "afc.mass_min", "afc.mass_max", "disturbance.harmonic", "disturbance.road",
                 "sensors", "stops", "tyre", "ride", "solver", "bounds", "actuator.slew", "trial")


def uses(static: Static, path: str) -> bool:
    """Does this configuration read parameter `path` (a derived path: the one it sets)?"""
    path = DERIVED[path][0] if path in DERIVED else path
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

UNITS = {
    "vehicle.ms0": "kg", "vehicle.payload": "kg", "vehicle.mu": "kg", "vehicle.ks": "N/m", "vehicle.c": "N s/m",
    "vehicle.kt": "N/m", "vehicle.g": "m/s^2", "vehicle.payload_weight": "1",
    "disturbance.constant.on": "1", "disturbance.constant.force": "N", "disturbance.constant.onset": "s",
    "disturbance.harmonic.on": "1", "disturbance.harmonic.amplitude": "N", "disturbance.harmonic.freq": "Hz",
    "disturbance.harmonic.onset": "s", "disturbance.road.height": "m", "disturbance.road.onset": "s",
    "disturbance.road.duration": "s", "gains.kp": "1", "gains.kd": "s", "gains.ka": "N/m", "gains.A": "kg/(m s)",
    "gains.B": "kg/m", "afc.mass0": "kg", "afc.tau_f": "s", "afc.Ts": "s", "afc.mass_min": "kg",
    "afc.mass_max": "kg", "actuator.tau": "s", "actuator.f_max": "N", "reference.height": "m",
    "solver.rtol": "1", "solver.atol": "1", "solver.h_min": "s", "solver.h_max": "s",
    "bounds.body_travel": "m", "bounds.suspension_travel": "m", "bounds.tyre_deflection": "m",
    "afc.mass0_ratio": "1", "disturbance.road.gd0": "m^3", "disturbance.road.waviness": "1",
    "disturbance.road.speed": "m/s", "disturbance.road.seed": "1", "disturbance.road.fade": "s",
    "disturbance.road.class": "", "tyre.unilateral": "1", "stops.gap": "m", "stops.k": "N/m",
    "ride.delay": "s", "gains.ki": "1/s", "gains.q1": "1/m^2", "gains.q2": "s^2/m^2", "gains.q3": "1/m^2",
    "gains.q4": "s^2/m^2", "gains.q5": "1/(m s)^2", "gains.ru": "1/N^2", "gains.antiwindup": "1", "gains.c_sky": "N s/m", "gains.c_gnd": "N s/m", "afc.delay": "1", "actuator.slew": "N/s",
    "actuator.bandwidth": "Hz", "disturbance.road.freq": "Hz", "sensors.accel_scale": "1", "sensors.accel_bias": "m/s^2",
    "sensors.accel_noise": "m/s^2", "sensors.force_scale": "1", "sensors.force_bias": "N", "sensors.force_noise": "N",
    "sensors.position_bias": "m", "sensors.position_noise": "m", "sensors.velocity_bias": "m/s",
    "sensors.velocity_noise": "m/s", "sensors.bandwidth": "Hz", "sensors.seed": "1",
    "trial.A_T": "kg/m", "trial.B_T": "kg s/m", "trial.f_Q": "Hz", "trial.t_l": "s", "trial.gamma": "1",
}

# name -> (target path, description, the other parameters it reads). Computed per scenario.
DERIVED = {"afc.mass0_ratio": ("afc.mass0", "M^_0 / m_s, with m_s = ms0 + payload", ("vehicle.ms0", "vehicle.payload")),
           "disturbance.road.class": ("disturbance.road.gd0", "ISO 8608 road class, G_d(n0) its geometric mean", ()),
           "actuator.bandwidth": ("actuator.tau", "actuator bandwidth 1 / (2 pi tau_a)", ())}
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
