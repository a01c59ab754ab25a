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

CONTROLLERS = ("passive", "pd", "afc")
LOOPS = ("filtered", "ideal", "sampled")
MASS_LAWS = ("fixed", "ilc")
ROADS = ("bump_hole", "step", "half_cosine", "flat", "iso8608")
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


@_pytree
class AFC:
    mass0: float = 290.0  # initial (or fixed) estimated mass M^_0, kg
    tau_f: float = 0.005  # `filtered` loop low-pass time constant, s
    Ts: float = 0.001  # `sampled` loop sample period, s
    mass_min: float = -math.inf  # ILC clamp, kg (off by default)
    mass_max: float = math.inf  # ILC clamp, kg (off by default)


@_pytree
class Actuator:
    tau: float = 0.0  # first-order lag, s; 0 means no lag
    f_max: float = math.inf  # saturation |F_a| <= f_max, N; inf means none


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
    "disturbance.road.speed", "disturbance.road.waviness", "stops.gap",
}
_NONNEGATIVE = {
    "vehicle.payload", "vehicle.c", "gains.ka", "actuator.tau", "disturbance.harmonic.freq",
    "solver.h_min", "disturbance.constant.onset", "disturbance.harmonic.onset",
    "disturbance.road.onset", "disturbance.road.gd0", "disturbance.road.fade", "stops.k", "ride.delay",
}
SEED_LIMIT = 2**24  # seeds are exact integers in float32 below this
_INTEGER = {"disturbance.road.seed": (0, SEED_LIMIT - 1)}
MAY_BE_INFINITE = {"afc.mass_min", "afc.mass_max", "actuator.f_max", "solver.h_max", "bounds.body_travel",
                   "bounds.suspension_travel", "bounds.tyre_deflection", "stops.gap"}
_SWITCH = {"vehicle.payload_weight", "disturbance.constant.on", "disturbance.harmonic.on", "tyre.unilateral"}


def allowed(path: str) -> str:
    if path in _POSITIVE:
        return "a number > 0"
    if path in _NONNEGATIVE:
        return "a number >= 0"
    if path in _SWITCH:
        return "0 or 1"
    if path in _INTEGER:
        return "an integer from {} to {:,}".format(*_INTEGER[path])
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
    for name, options in (("controller", CONTROLLERS), ("loop", LOOPS), ("mass", MASS_LAWS), ("road", ROADS)):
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
    field_of = lambda k: ride_on(static) if k == "ride" else getattr(static, k)  # ride: the automatic choice too
    return all(field_of(k) in v for k, v in where.items())


def ride_on(static: Static) -> bool:
    """Are the ride metrics (Wk states, windowed quadratures) computed? Default: on the iso8608 road."""
    return static.road == "iso8608" if static.ride is None else bool(static.ride)


_DRIVEN = {"controller": ("pd", "afc")}  # an actuator and a tracking law
_AFC = {"controller": ("afc",)}
_ILC = {"controller": ("afc",), "mass": ("ilc",)}
# Which configurations read each parameter: a path or a group, most specific entry first;
# a parameter under no entry is read by every configuration. A swept parameter that a
# controller does not read gets a warning (its rows would only repeat), not an error: several
# controllers share a sweep. New controllers, loops, mass laws and roads extend this table.
USES = {
    "gains.kp": _DRIVEN, "gains.kd": _DRIVEN, "gains.ka": _DRIVEN,
    "gains.A": _ILC, "gains.B": _ILC, "afc.mass_min": _ILC, "afc.mass_max": _ILC,
    "afc.mass0": _AFC,
    "afc.tau_f": {**_AFC, "loop": ("filtered",)},
    "afc.Ts": {**_AFC, "loop": ("sampled",)},
    "actuator": _DRIVEN,
    "disturbance.road.duration": {"road": ("bump_hole", "half_cosine")},
    "disturbance.road.height": {"road": ("bump_hole", "half_cosine", "step")},
    "disturbance.road.onset": ({"road": ("bump_hole", "half_cosine", "step", "iso8608")}, {"ride": (True,)}),
    # the fade also starts the ride window (t_w = onset + fade + ride.delay)
    "disturbance.road.fade": ({"road": ("iso8608",)}, {"ride": (True,)}),
    "disturbance.road": {"road": ("iso8608",)},  # gd0, waviness, speed, seed (and class)
    "ride": {"ride": (True,)},
    "stops.k": {"stops": (True, None)},
}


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
CONSTRAINTS = (
    Constraint(("actuator.tau",), lambda v, s: v["actuator.tau"] > 0,
               "afc loop 'ideal' solves the algebraic loop exactly and cannot honour an actuator lag; "
               "set actuator.tau = 0, or use loop 'filtered' or 'sampled'", _IDEAL_AFC),
    Constraint(("actuator.f_max",), lambda v, s: np.isfinite(v["actuator.f_max"]),
               "afc loop 'ideal' solves the algebraic loop exactly and cannot honour a saturation; "
               "set actuator.f_max = inf, or use loop 'filtered' or 'sampled'", _IDEAL_AFC),
    Constraint(("afc.mass_min", "afc.mass_max"), lambda v, s: v["afc.mass_min"] >= v["afc.mass_max"],
               "afc.mass_min must be below afc.mass_max", _ILC),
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
    "ride.delay": "s",
}

# name -> (target path, description, the other parameters it reads). Computed per scenario.
DERIVED = {"afc.mass0_ratio": ("afc.mass0", "M^_0 / m_s, with m_s = ms0 + payload", ("vehicle.ms0", "vehicle.payload")),
           "disturbance.road.class": ("disturbance.road.gd0", "ISO 8608 road class, G_d(n0) its geometric mean", ())}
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
    if "disturbance.road.class" in out:
        out["disturbance.road.gd0"] = class_gd0(out.pop("disturbance.road.class"))
    return out
