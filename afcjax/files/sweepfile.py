"""Sweep file (YAML) -> validated SweepSpec. Nothing runs or is written here."""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import checks
from ..simulation import core, metrics as M
from ..physics import params as P
from .io import Doc, check_keys, flatten, label_index, number, refuse_two_ways, type_name
from .scenarios import Space

TOP = ("name", "description", "base", "model", "controllers", "axes", "samples", "metrics", "plot",
       "chunk_size", "trajectories")
MODEL_KEYS = ("road", "t_end", "dt_save", "dtype", "max_steps", "ride", "road_lines", "spectral_road")
# An iteration-domain learning file (python -m afcjax.ilc): a sweep file plus trials:, with its metrics fixed.
ILC_TOP = ("name", "description", "base", "model", "controllers", "axes", "samples", "plot", "chunk_size", "trials")
MAX_TRIALS = 1000
CTRL_KEYS = ("label", "controller", "loop", "mass", "outer", "base_file", "base")
AXIS_KEYS = ("values", "linspace", "logspace")
SAMPLE_KEYS = ("n", "method", "seed", "ranges")
SAMPLE_METHODS = ("lhs", "random")
PLOT_KEYS = ("x", "y", "reduce", "threshold", "scale", "clip", "capacity", "ratio_to", "stability")
PLOT_SCALES = ("shared", "panel")
THRESHOLD_KEYS = ("metric", "value")
TRAJECTORY_KEYS = ("worst", "scenarios")
WORST_KEYS = ("metric", "n")
DTYPES = ("float64", "float32")
REDUCE = ("max", "mean", "min")
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9._+-]*"  # a results folder's name
# Rows (scenarios x controllers) a sweep may have without --force: about 2 h at the measured
# 1 500-1 900 rows/s on 2 cores, and a results table of a few GB that is read back whole.
MAX_ROWS = 10_000_000
MAX_T_END = 3600.0  # s: the step counters and save-grid indices are int32
MAX_STEPS = 100_000_000


@dataclass(frozen=True)
class Controller(P.Configuration):
    label: str
    controller: str
    loop: str = "filtered"
    mass: str = "ilc"
    base: dict = field(default_factory=dict)  # path -> value
    outer: str = "pd"  # afc: the outer law (P.OUTERS)


@dataclass
class SweepSpec:
    name: str
    file: str
    hash: str
    parsed: dict
    base: dict
    model: dict
    controllers: list
    axes: dict  # path -> values (grid)
    samples: dict | None
    metrics: list
    plot: dict
    chunk_size: int
    trajectories: dict
    space: Space = None
    trials: int = 0  # an ILC file's J (afcjax.ilc); 0 in a sweep file
    warnings: list = field(default_factory=list)  # parameters a controller does not read

    def scenarios(self):
        """{column: values} of every scenario (builds them all: for small sweeps and tests)."""
        return self.space.all()

    def columns(self, lo, hi):
        return self.space.columns(lo, hi)

    def n_scenarios(self):
        return self.space.n


def _axis_paths() -> tuple:
    """What an axis or a drawn range may name: every parameter and every derived axis."""
    return P.PATHS + tuple(P.DERIVED)


def _choice(doc, key, value, options):
    if value not in options:
        hint = P.closest(str(value), options)
        raise doc.error(key, f"must be one of {', '.join(options)}; got {value!r}"
                        + (f" (did you mean {hint!r}?)" if hint else ""))
    return value


def _check_values(doc, key, path, values):
    """A derived axis is checked by its own rule where it has one (bandwidth > 0), else by its target's."""
    own = P.allowed(path) != "a finite number"
    target = P.DERIVED[path][0] if path in P.DERIVED and not own else path
    try:
        P.check_value(target, values)
    except ValueError as e:
        raise doc.error(key, str(e)) from None


def _axis(doc, key, path, spec):
    if path not in _axis_paths():
        hint = P.closest(path, _axis_paths())
        raise doc.error(key, f"unknown parameter {path!r}" + (f"; did you mean {hint!r}?" if hint else ""))
    if isinstance(spec, list):
        spec = {"values": spec}
    check_keys(doc, spec, AXIS_KEYS, key)
    if len(spec) != 1:
        raise doc.error(key, "give exactly one of values:, linspace: [start, stop, num] or logspace: [start, stop, num]")
    (kind, v), = spec.items()
    if not isinstance(v, list):
        raise doc.error(f"{key}.{kind}", f"must be a list; got {type_name(v)}")
    if path in P.LABELS and kind != "values":
        raise doc.error(f"{key}.{kind}", f"{path} takes labels ({', '.join(P.LABELS[path])}); list them under values:")
    if path in P.LABELS:
        vals = np.array([label_index(doc, f"{key}.values[{i}]", path, x) for i, x in enumerate(v)], float)
    elif kind == "values":
        vals = np.array([number(doc, f"{key}.values", x, finite=False) for x in v], float)
    else:
        if len(v) != 3:
            raise doc.error(f"{key}.{kind}", "must be [start, stop, num]")
        a, b = (number(doc, f"{key}.{kind}", x) for x in v[:2])
        num = number(doc, f"{key}.{kind}", v[2], integer=True)
        if not 1 <= num <= MAX_ROWS:
            raise doc.error(f"{key}.{kind}", f"num must be 1 to {MAX_ROWS:,}; got {num}")
        if kind == "logspace" and (a <= 0 or b <= 0):
            raise doc.error(f"{key}.{kind}", "logspace start and stop are values (not exponents) and must be > 0")
        vals = np.linspace(a, b, num) if kind == "linspace" else np.geomspace(a, b, num)
    if vals.size == 0:
        raise doc.error(key, "the axis is empty")
    _check_values(doc, key, path, vals)
    return vals


def _base_file(doc, key, value):
    """A controller's `base_file:`: a YAML file with a `base:` block (the tuned.yaml that
    `afcjax tune` writes), relative to the sweep file -> ({path: (value, key)}, its text)."""
    if not isinstance(value, str) or not value:
        raise doc.error(key, f"must be a path to a YAML file with a base: block; got {type_name(value)}")
    inc = Doc(Path(doc.path).parent / value)
    check_keys(inc, inc.data, ("base",), "")
    base = flatten(inc, inc.data.get("base"), "", "base")
    for path, (v, k) in base.items():
        _check_values(inc, k, path, v)
    return base, inc.text


def _controllers(doc, raw, file_kind="sweep"):
    """-> (controllers, texts of the files they include). file_kind 'ilc': AFC under mass ilc-trial only."""
    ilc = file_kind == "ilc"
    if raw is None:
        raw = [{"controller": "afc"}] if ilc else ["pd", "afc"]
    if not isinstance(raw, list) or not raw:
        raise doc.error("controllers", "must be a non-empty list, e.g. [pd, afc]")
    out, included = [], []
    for i, c in enumerate(raw):
        key = f"controllers[{i}]"
        if isinstance(c, str):
            c = {"controller": c}
        check_keys(doc, c, CTRL_KEYS, key)
        kind = _choice(doc, f"{key}.controller", c.get("controller"), P.CONTROLLERS)
        afc_only(doc, key, c, kind)
        loop = _choice(doc, f"{key}.loop", c.get("loop", "filtered"), P.LOOPS)
        mass = _choice(doc, f"{key}.mass", c.get("mass", "ilc-trial" if ilc else "ilc"), P.MASS_LAWS)
        _trial_checks(doc, key, ilc, kind, mass, loop)
        outer = _choice(doc, f"{key}.outer", c.get("outer", "pd"), P.OUTERS)
        if outer != "pd" and kind != "afc":
            raise doc.error(f"{key}.outer", f"is the outer law under AFC; controller {kind!r} is its own law "
                            f"(use controller: {outer} for {outer} alone, or controller: afc with outer: {outer})")
        base = {}
        if "base_file" in c:
            base, text = _base_file(doc, f"{key}.base_file", c["base_file"])
            included.append(text)
        own = flatten(doc, c.get("base"), "", f"{key}.base")
        for path, (v, k) in own.items():
            _check_values(doc, k, path, v)
        base.update(own)
        default = kind if kind != "afc" else "afc" + ("" if loop == "filtered" else f"_{loop}") + (
            "" if outer == "pd" else f"_{outer}")
        label = str(c.get("label", default))
        out.append(Controller(label, kind, loop, mass, {p: v for p, (v, _) in base.items()}, outer))
    labels = [c.label for c in out]
    if len(set(labels)) != len(labels):
        raise doc.error("controllers", f"labels must be unique; got {labels} (add label: to tell them apart)")
    return out, included


def afc_only(doc, prefix, c: dict, kind: str) -> None:
    """`loop:` and `mass:` choose AFC's inner loop and mass law; on another controller they would be ignored."""
    for k in ("loop", "mass"):
        if k in c and kind != "afc":
            raise doc.error(f"{prefix}.{k}" if prefix else k, f"is AFC's {'inner loop' if k == 'loop' else 'mass law'}; "
                            f"controller {kind!r} has none (use controller: afc, or drop {k}:)")


def _trial_checks(doc, key, ilc, controller, mass, loop):
    """ilc-trial runs only from an ILC file, and an ILC file runs only it, in a loop with a filter or a hold."""
    if ilc and controller != "afc":
        raise doc.error(f"{key}.controller", f"an ILC file learns AFC's mass estimate over trials: controller must "
                        f"be afc; got {controller!r} (compare other controllers in a sweep: python -m afcjax.sweep)")
    if ilc and mass != "ilc-trial":
        raise doc.error(f"{key}.mass", f"an ILC file learns over trials: mass must be ilc-trial; got {mass!r} "
                        "(a single run of mass fixed or ilc is a sweep: python -m afcjax.sweep)")
    if not ilc and mass == "ilc-trial":
        raise doc.error(f"{key}.mass", "ilc-trial repeats the run over trials: run it with python -m afcjax.ilc FILE, "
                        "in a file with trials: (docs/MODEL.md 8.6)")
    if mass == "ilc-trial" and loop == "ideal":
        raise doc.error(f"{key}.loop", "mass ilc-trial runs the filtered or sampled AFC loop; 'ideal' is refused "
                        "(its algebraic loop divides by M^, which learning may drive through 0)")


def _samples(doc, s):
    check_keys(doc, s, SAMPLE_KEYS, "samples")
    n = number(doc, "samples.n", s.get("n"), integer=True)
    if n < 1:
        raise doc.error("samples.n", f"must be >= 1; got {n}")
    method = _choice(doc, "samples.method", s.get("method", "lhs"), SAMPLE_METHODS)
    seed = number(doc, "samples.seed", s.get("seed", 0), integer=True)
    if seed < 0:
        raise doc.error("samples.seed", f"must be >= 0; got {seed}")
    ranges = s.get("ranges")
    if not isinstance(ranges, dict) or not ranges:
        raise doc.error("samples.ranges", "must map parameter paths to [low, high]")
    out = {}
    for path, r in ranges.items():
        key = f"samples.ranges.{path}"
        if path not in _axis_paths():
            hint = P.closest(path, _axis_paths())
            raise doc.error(key, f"unknown parameter {path!r}" + (f"; did you mean {hint!r}?" if hint else ""))
        if path in P.LABELS:
            raise doc.error(key, f"{path} takes labels ({', '.join(P.LABELS[path])}), which cannot be drawn from a "
                            "range; sweep it under axes: with values:")
        if not isinstance(r, list) or len(r) != 2:
            raise doc.error(key, "must be [low, high]")
        lo, hi = (number(doc, key, x) for x in r)
        if not lo < hi:
            raise doc.error(key, f"low must be below high; got [{lo}, {hi}]")
        _check_values(doc, key, path, np.array([lo, hi]))
        kind = P.SPECS[path].rule.kind if path in P.SPECS else "real"
        if kind == "switch":
            raise doc.error(key, f"{path} is a switch (0 or 1), which cannot be drawn from a range; sweep it under "
                            "axes: with values: [0, 1]")
        out[path] = (float(lo), float(hi))
    return dict(n=n, method=method, seed=seed, ranges=out)


def _model(doc, m):
    m = m or {}
    check_keys(doc, m, MODEL_KEYS, "model")
    out = {"road": _choice(doc, "model.road", m.get("road", "bump_hole"), P.ROADS)}
    out["t_end"] = float(number(doc, "model.t_end", m.get("t_end", 20.0)))
    out["dt_save"] = float(number(doc, "model.dt_save", m.get("dt_save", 1e-3)))
    out["dtype"] = _choice(doc, "model.dtype", m.get("dtype", "float64"), DTYPES)
    out["max_steps"] = number(doc, "model.max_steps", m.get("max_steps", 0), integer=True)
    if not 0 < out["t_end"] <= MAX_T_END:
        raise doc.error("model.t_end", f"must be in (0, {MAX_T_END:g}] s; got {out['t_end']}")
    if not 1e-5 <= out["dt_save"] <= min(out["t_end"], 0.005):
        raise doc.error("model.dt_save", f"must be in [1e-05, 0.005] s (never coarser than tau_f) and <= t_end; "
                        f"got {out['dt_save']}")
    if not 0 <= out["max_steps"] <= MAX_STEPS:
        raise doc.error("model.max_steps", f"must be 0 (automatic) to {MAX_STEPS:,}; got {out['max_steps']}")
    ride = m.get("ride")
    if ride is not None and not isinstance(ride, bool):
        raise doc.error("model.ride", f"must be true or false (default: on for road iso8608); got {ride!r}")
    out["ride"] = ride
    out["road_lines"] = number(doc, "model.road_lines", m.get("road_lines", P.Static.road_lines), integer=True)
    if not 1 <= out["road_lines"] <= 256:
        raise doc.error("model.road_lines", f"must be 1 to 256 sinusoids per octave band; got {out['road_lines']}")
    if out["road_lines"] != P.Static.road_lines and out["road"] != "iso8608":
        raise doc.error("model.road_lines", f"is read by road iso8608 only; model.road is {out['road']!r}")
    out["spectral_road"] = _choice(doc, "model.spectral_road", m.get("spectral_road", "band"), P.SPECTRAL_ROADS)
    return out


def _ride_checks(doc, d, model, mets, paths):
    """Ride metrics need the ride states; a road class and gd0 cannot both be given."""
    ride = P.ride_on(P.Static(road=model["road"], ride=model["ride"]))
    for i, m in enumerate(mets):
        if m in M.RIDE_METRICS and not ride:
            raise doc.error(f"metrics[{i}]", f"{m} is a ride metric: use model.road: iso8608, or set model.ride: true")
    if "disturbance.road.class" in paths and "disturbance.road.gd0" in paths:
        raise doc.error(paths["disturbance.road.class"], "give the road class or disturbance.road.gd0, not both "
                        "(the class sets gd0 to its geometric mean)")


def _spectral_checks(doc, d, model, mets, axes, samples, base, controllers):
    """model.spectral_road is read by the spectral metrics only; the rational road (and so the
    envelope metrics) is the waviness-2 road (docs/MODEL.md 9.1-9.2)."""
    spectral, env = set(mets) & set(M.SPECTRAL_METRICS), set(mets) & set(M.ENVELOPE_METRICS)
    if "spectral_road" in (d.get("model") or {}) and not spectral:
        raise doc.error("model.spectral_road", f"is read by the spectral metrics only ({', '.join(M.SPECTRAL_METRICS)}); "
                        "the envelope metrics always use the rational road")
    if not (env or (spectral and model["spectral_road"] == "rational")):
        return
    path = "disturbance.road.waviness"
    given = [(f"axes.{path}", list(axes.get(path, [])))]
    given += [(f"samples.ranges.{path}", list((samples or {}).get("ranges", {}).get(path, [])))]
    given += [(base[path][1], [base[path][0]])] if path in base else []
    given += [(f"controllers[{i}].base.{path}", [c.base[path]]) for i, c in enumerate(controllers) if path in c.base]
    for key, values in given:
        if any(float(w) != 2.0 for w in values):
            what = "the envelope metrics use" if env else "model.spectral_road 'rational' is"
            raise doc.error(key, f"{what} the rational road, which has waviness 2 only; got {values}. Use "
                            "model.spectral_road: band (spectral metrics) for other wavinesses")


def produced(mets, ride: bool, ilc: bool) -> tuple:
    """The metric columns a run of this file writes: what a threshold or a worst-case rerun may name.
    A sweep writes every simulated metric (ride metrics only with the ride states) and the linear
    metrics it asks for; a linear-only sweep simulates nothing; an ILC file writes its summary."""
    if ilc:
        return ILC_SUMMARY
    lin = tuple(m for m in mets if m in M.LINEAR_METRICS)
    if set(mets) <= set(M.LINEAR_METRICS):
        return lin
    return tuple(m for m in M.METRICS if ride or m not in M.RIDE_METRICS) + lin


ILC_SUMMARY = ("e_rms", "e_rms_first", "e_rms_best", "e_max_after_2s", "e_max_after_2s_first", "mhat_min", "mhat_max")


def _metric_in(doc, key, metric, made, what):
    """`metric` must be a known metric (did-you-mean) that this run writes."""
    metric = _choice(doc, key, metric, M.SWEEP_METRICS + ILC_SUMMARY)
    if metric not in made:
        raise doc.error(key, f"{metric!r} is not {what}: this run writes {', '.join(made)}"
                        + (" (a ride metric needs model.road: iso8608 or model.ride: true)" if metric in M.RIDE_METRICS
                           else " (a linear metric must be listed under metrics:)" if metric in M.LINEAR_METRICS else ""))
    return metric


def _plot(doc, p, axis_names, metric_names, made=None):
    p = p or {}
    check_keys(doc, p, PLOT_KEYS, "plot")
    x = p.get("x", axis_names[0] if axis_names else None)
    y = p.get("y", axis_names[1] if len(axis_names) > 1 else None)
    for k, v in (("x", x), ("y", y)):
        if v is not None and v not in axis_names:
            raise doc.error(f"plot.{k}", f"must be one of the swept parameters {axis_names}; got {v!r}")
    out = dict(x=x, y=y, reduce=_choice(doc, "plot.reduce", p.get("reduce", "max"), REDUCE), threshold=None,
               scale=_choice(doc, "plot.scale", p.get("scale", "shared"), PLOT_SCALES), clip=None,
               capacity=p.get("capacity"), ratio_to=p.get("ratio_to"), stability=p.get("stability", False))
    if p.get("clip") is not None:
        clip = float(number(doc, "plot.clip", p["clip"]))
        if not 50 <= clip < 100:
            raise doc.error("plot.clip", f"is the percentile the colour scale is clipped at: 50 to 100 (below 100); got {clip:g}")
        out["clip"] = clip
    if not isinstance(out["stability"], bool):
        raise doc.error("plot.stability", f"must be true or false (draws the linearised loop's stability edge, "
                        f"docs/MODEL.md 8.5); got {out['stability']!r}")
    if out["capacity"] is not None and not isinstance(out["capacity"], bool):
        raise doc.error("plot.capacity", f"must be true or false (default: drawn wherever F* = F_max crosses the map); "
                        f"got {out['capacity']!r}")
    t = p.get("threshold")
    if t is not None:
        check_keys(doc, t, THRESHOLD_KEYS, "plot.threshold")
        metric = _metric_in(doc, "plot.threshold.metric", t.get("metric"), made or M.SWEEP_METRICS,
                            "in this run's results")
        value = float(number(doc, "plot.threshold.value", t.get("value")))
        if not np.isfinite(value):
            raise doc.error("plot.threshold.value", f"must be a finite number; got {value}")
        out["threshold"] = (metric, value)
    return out


def _trajectories(doc, t, n, made=None):
    t = t or {}
    check_keys(doc, t, TRAJECTORY_KEYS, "trajectories")
    out = {"scenarios": [], "worst": None}
    if "scenarios" in t:
        s = t["scenarios"]
        if not isinstance(s, list):
            raise doc.error("trajectories.scenarios", "must be a list of scenario indices")
        for k, i in enumerate(s):
            i = number(doc, f"trajectories.scenarios[{k}]", i, integer=True)
            if not 0 <= i < n:
                raise doc.error(f"trajectories.scenarios[{k}]", f"scenario {i} does not exist: the sweep has {n} "
                                f"scenario(s), numbered 0 to {n - 1}")
            out["scenarios"].append(i)
    if "worst" in t:
        w = t["worst"]
        check_keys(doc, w, WORST_KEYS, "trajectories.worst")
        k = number(doc, "trajectories.worst.n", w.get("n", 3), integer=True)
        if not 1 <= k <= 100:
            raise doc.error("trajectories.worst.n", f"must be 1 to 100 (scenarios rerun per controller); got {k}")
        sim = tuple(m for m in (made or M.METRICS) if m in M.METRICS)
        out["worst"] = (_metric_in(doc, "trajectories.worst.metric", w.get("metric"), sim, "a simulated metric of this "
                                   "run"), k)
    return out


def header(path, top):
    """The parts sweep and tune files share: (doc, data, name, base {path: (value, key)})."""
    doc = Doc(path)
    d = doc.data
    check_keys(doc, d, top, "")
    name = d.get("name")
    if not isinstance(name, str) or not re.fullmatch(NAME_PATTERN, name):
        raise doc.error("name", "must be a non-empty string naming the results folder (results/<name>): letters, "
                        "digits and . _ + -, starting with a letter or digit; "
                        + ("it is missing" if "name" not in d else f"got {name!r}"))
    base = flatten(doc, d.get("base"), "", "base")
    for p_, (v, k) in base.items():
        _check_values(doc, k, p_, v)
    return doc, d, name, base


def load(path, *, force=False, kind="sweep") -> SweepSpec:
    """Parse and validate a sweep file (kind 'ilc': an ILC file); raises io.FileError (file, key path, line).

    Every scenario's parameters are checked here (checks.first_broken), without building the
    grid. force: accept more than MAX_ROWS rows."""
    ilc = kind == "ilc"
    doc, d, name, base = header(path, ILC_TOP if ilc else TOP)
    axes_raw = d.get("axes") or {}
    if not isinstance(axes_raw, dict):
        raise doc.error("axes", f"must be a mapping of parameter path -> values; got {type_name(axes_raw)}")
    if axes_raw and d.get("samples"):
        raise doc.error("samples", "give axes: (a grid) or samples: (random draws), not both")
    axes = {str(k): _axis(doc, f"axes.{k}", str(k), v) for k, v in axes_raw.items()}
    samples = _samples(doc, d["samples"]) if d.get("samples") else None
    refuse_two_ways(doc, {**{p: f"axes.{p}" for p in axes},
                          **{p: f"samples.ranges.{p}" for p in (samples or {}).get("ranges", {})}})
    space = Space(axes, samples)
    mets = list(M.TRIAL_METRICS) if ilc else d.get("metrics", ["e_max_after_2s", "e_rms"])
    if not isinstance(mets, list) or not mets:
        raise doc.error("metrics", "must be a non-empty list of metric names")
    mets = mets if ilc else [_choice(doc, f"metrics[{i}]", m, M.SWEEP_METRICS) for i, m in enumerate(mets)]
    # 0 (not given): chosen at run time, per device kind (parallel.default_chunk; an ILC file: its memory budget)
    chunk = number(doc, "chunk_size", d["chunk_size"], integer=True) if "chunk_size" in d else 0
    if chunk < 1 and "chunk_size" in d:
        raise doc.error("chunk_size", f"must be >= 1; got {chunk}")
    model = _model(doc, d.get("model"))
    controllers, included = _controllers(doc, d.get("controllers"), kind)
    where = {**{p: k for p, (_, k) in base.items()}, **{p: f"axes.{p}" for p in axes},
             **{p: f"samples.ranges.{p}" for p in (samples or {}).get("ranges", {})},
             **{p: f"controllers[{i}].base.{p}" for i, c in enumerate(controllers) for p in c.base}}
    _ride_checks(doc, d, model, mets, where)
    _spectral_checks(doc, d, model, mets, axes, samples, base, controllers)
    if set(mets) <= set(M.LINEAR_METRICS) and d.get("trajectories"):
        raise doc.error("trajectories", f"this sweep asks only for linear metrics ({', '.join(mets)}) and runs no "
                        "time integration, so it has no trajectories; add a simulated metric or drop trajectories:")
    _check_size(doc, space, len(controllers), force)
    made = produced(mets, P.ride_on(P.Static(road=model["road"], ride=model["ride"])), ilc)
    spec = SweepSpec(
        name=name, file=str(path), hash=hashlib.sha256("\0".join([doc.text, *included]).encode()).hexdigest(),
        parsed=d, base={k: v for k, (v, _) in base.items()},
        model=model, controllers=controllers, axes=axes, samples=samples,
        metrics=mets, plot=_plot(doc, d.get("plot"), space.names, mets, made), chunk_size=chunk,
        trajectories=_trajectories(doc, d.get("trajectories"), space.n, made), space=space,
        trials=_trials(doc, d) if ilc else 0,
    )
    cases = [checks.Case(c.label, static_of(spec, c), {**spec.base, **c.base}, f"controllers[{i}]", tuple(c.base))
             for i, c in enumerate(controllers)]
    for case in cases:
        broken = checks.first_broken(space, case, "samples.ranges" if samples else "axes")
        if broken:
            raise doc.error(broken.key, broken.message)
    spectral = set(mets) & set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS)
    if spec.plot["capacity"] and any(not np.all(np.isfinite(possible_values(spec, c, "actuator.f_max")))
                                     for c in controllers if c.law is not None):
        raise doc.error("plot.capacity", "draws F* = F_max, but actuator.f_max is not set (inf: no saturation) for "
                        "every controller; set it in base: or sweep it")
    ref = spec.plot["ratio_to"]
    if ref is not None and (ref not in [c.label for c in controllers] or len(controllers) < 2):
        raise doc.error("plot.ratio_to", f"names the controller whose cells divide the others' in ratio maps: one of "
                        f"{[c.label for c in controllers]}, in a file with two or more; got {ref!r}")

    resolved = [c._replace(static=static_for(spec, ctrl)) for c, ctrl in zip(cases, controllers)]
    also = P.SPECTRAL_READS if spectral else ()
    spec.warnings = checks.unused(space, resolved, also)
    if "metrics" in d and "e_max_after_2s" in mets and model["t_end"] <= 2.0:
        spec.warnings.append(f"metrics: e_max_after_2s is measured after 2 s; with model.t_end {model['t_end']:g} s it "
                             "is NaN in every row")
    spec.warnings += [f"base.{p} is set but no controller of this sweep ({', '.join(c.label for c in cases)}) reads "
                      "it: it changes nothing" for p in spec.base
                      if p not in also and not any(P.uses(c.static, p) for c in resolved)]
    if set(mets) <= set(M.LINEAR_METRICS):
        read = P.SPECTRAL_READS if set(mets) & set(M.SPECTRAL_METRICS + M.ENVELOPE_METRICS) else ()
        spec.warnings += [f"{a} is swept but the linear analysis does not read it (docs/MODEL.md 8.5): its rows repeat"
                          for a in space.names if a not in read
                          and any(a == u or a.startswith(u + ".") for u in P.LINEAR_UNREAD)]
    return spec


def _trials(doc, d):
    if "trials" not in d:
        raise doc.error("trials", f"an ILC file needs trials: J, the number of trials (1 to {MAX_TRIALS})")
    j = number(doc, "trials", d["trials"], integer=True)
    if not 1 <= j <= MAX_TRIALS:
        raise doc.error("trials", f"must be 1 to {MAX_TRIALS}; got {j}")
    return j


def static_of(spec, ctrl) -> P.Static:
    """The configuration a controller runs under (before the automatic settings)."""
    m = spec.model
    return P.Static(ctrl.controller, ctrl.loop, ctrl.mass, m["road"], m["t_end"], m["dt_save"],
                    max_steps=m["max_steps"], dtype=m["dtype"], ride=m["ride"], road_lines=m["road_lines"],
                    outer=ctrl.outer, spectral_road=m["spectral_road"])


def _check_size(doc, space, n_ctrl, force):
    rows = space.n * n_ctrl
    if rows > MAX_ROWS and not force:
        key = "samples.n" if space.samples else "axes"
        hours = rows / 1500 / 3600
        raise doc.error(key, f"{space.n:,} scenarios x {n_ctrl} controller(s) = {rows:,} rows is over the limit of "
                        f"{MAX_ROWS:,} rows (about {hours:,.0f} h at ~1 500 rows/s on 2 cores); use samples: "
                        f"{{n: ..., ranges: ...}} to draw fewer scenarios, or a coarser grid, or pass --force")
    if rows >= 2**62:
        raise doc.error("axes", f"{space.n:.3g} scenarios cannot be numbered; use a coarser grid")


def possible_values(spec, ctrl, path) -> np.ndarray:
    """Every value `path` takes in the sweep (a drawn parameter: the ends of its range); a path set
    by a derived axis (actuator.tau from actuator.bandwidth) takes the values that axis gives it."""
    for d, (target, _, reads, _spec) in P.DERIVED.items():
        swept = d in spec.axes or (spec.samples and d in spec.samples["ranges"])
        if target == path and swept:
            inputs = {r: possible_values(spec, ctrl, r).reshape(-1, 1) for r in reads}
            values = P.resolve_derived({d: possible_values(spec, ctrl, d).reshape(1, -1), **inputs})[path]
            return np.asarray(values, float).reshape(-1)
    if path in spec.axes:
        return np.asarray(spec.axes[path])
    if spec.samples and path in spec.samples["ranges"]:
        return np.asarray(spec.samples["ranges"][path])
    return np.atleast_1d(ctrl.base.get(path, spec.base.get(path, P.get_path(P.Params(), path))))


def static_for(spec, ctrl) -> P.Static:
    """A controller's compiled configuration, with the automatic settings decided over all its scenarios."""
    drawn = tuple(spec.samples["ranges"]) if spec.samples else ()
    return core.resolve_auto(static_of(spec, ctrl), lambda path: possible_values(spec, ctrl, path), drawn)
