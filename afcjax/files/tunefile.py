"""Tune file (YAML) -> validated TuneSpec; shares the sweep file's validators and error style."""
from __future__ import annotations

from dataclasses import dataclass

from . import checks, frontfile
from ..simulation import metrics as M
from ..physics import params as P
from ..physics.controllers import LAWS
from .io import check_keys, number
from ..analysis.objective import AGGREGATES
from .scenarios import Space
from .sweepfile import _axis, _choice, _model, _samples, afc_only, header

TOP = ("name", "description", "controller", "loop", "mass", "outer", "base", "model", "tune", "objective", "batch",
       "optimizer", "front")
OPTIMIZERS = ("adam", "lbfgs")
GAIN_KEYS = ("init", "bounds")
OBJECTIVE_KEYS = ("weights", "limits", "penalty", "aggregate", "temperature", "alpha")
OBJECTIVE_LIMITS = ("fa_peak", "travel_max", "accel_peak", "fa_rms")
OPTIMIZER_KEYS = ("name", "learning_rate", "steps", "tol")
BATCH_KEYS = ("axes", "samples")


@dataclass
class TuneSpec(P.Configuration):
    name: str
    file: str
    hash: str
    parsed: dict
    controller: str
    loop: str
    mass: str
    outer: str
    base: dict
    model: dict
    tune: dict  # gain -> (init, lo, hi)
    weights: dict
    limits: dict
    penalty: float
    aggregate: str
    aggregate_param: float
    axes: dict
    samples: dict | None
    optimizer: dict
    warnings: list
    static: P.Static  # the configuration it runs under (before the automatic settings)
    front: dict | None = None  # a trade-off front (frontfile.parse): settings, weights, knobs, validation


    def scenarios(self):
        return Space(self.axes, self.samples).all()


def _tune(doc, t, static):
    controller, mass = static.controller, static.mass
    allowed = tuple(g for g in P.tunable_gains() if P.uses(static, f"gains.{g}"))
    if not isinstance(t, dict) or not t:
        raise doc.error("tune", f"must map gains to tune ({', '.join(allowed)}) to {{init:, bounds: [lo, hi]}}")
    out = {}
    for g, spec in t.items():
        key = f"tune.{g}"
        if g not in allowed:
            hint = P.closest(str(g), allowed)
            raise doc.error(key, f"cannot tune {g!r} for {controller}"
                            + (f"/{mass}/outer {static.outer}" if static.afc else "")
                            + f"; allowed: {', '.join(allowed)}"
                            + (f" (did you mean {hint!r}?)" if hint and hint != g else ""))
        spec = spec or {}
        check_keys(doc, spec, GAIN_KEYS, key)
        init = float(number(doc, f"{key}.init", spec.get("init", getattr(P.Gains, g))))
        b = spec.get("bounds", [init / 10, init * 10])
        if not isinstance(b, list) or len(b) != 2:
            raise doc.error(f"{key}.bounds", "must be [low, high]")
        lo, hi = (float(number(doc, f"{key}.bounds", x)) for x in b)
        if not 0 < lo < hi:
            raise doc.error(f"{key}.bounds", f"must satisfy 0 < low < high (gains are tuned in log space); got [{lo}, {hi}]")
        if not lo <= init <= hi:
            raise doc.error(f"{key}.init", f"{init} lies outside bounds [{lo}, {hi}]")
        out[g] = (init, lo, hi)
    return out


def _objective(doc, o):
    o = o or {}
    check_keys(doc, o, OBJECTIVE_KEYS, "objective")
    w = o.get("weights", {"itae": 1.0})
    if not isinstance(w, dict) or not w:
        raise doc.error("objective.weights", f"must map metrics ({', '.join(M.WEIGHTABLE)}) to weights")
    weights = {}
    for m, v in w.items():
        _choice(doc, f"objective.weights.{m}", m, M.WEIGHTABLE)
        weights[m] = float(number(doc, f"objective.weights.{m}", v))
        if weights[m] < 0:
            raise doc.error(f"objective.weights.{m}", "must be >= 0")
    limits = {}
    for m, v in (o.get("limits") or {}).items():
        key = f"objective.limits.{m}"
        _choice(doc, key, m, OBJECTIVE_LIMITS)
        limits[m] = float(number(doc, key, v))
        if limits[m] <= 0:
            raise doc.error(key, "must be > 0")
    penalty = float(number(doc, "objective.penalty", o.get("penalty", 10.0)))
    how = _choice(doc, "objective.aggregate", o.get("aggregate", "mean"), AGGREGATES)
    param = 0.0
    if how == "smoothmax":
        param = float(number(doc, "objective.temperature", o.get("temperature", 0.1)))
        if param <= 0:
            raise doc.error("objective.temperature", "must be > 0")
    if how == "cvar":
        param = float(number(doc, "objective.alpha", o.get("alpha", 0.2)))
        if not 0 < param <= 1:
            raise doc.error("objective.alpha", "must be in (0, 1]")
    return weights, limits, penalty, how, param


def _optimizer(doc, o):
    o = o or {}
    check_keys(doc, o, OPTIMIZER_KEYS, "optimizer")
    out = dict(name=_choice(doc, "optimizer.name", o.get("name", "adam"), OPTIMIZERS),
               learning_rate=float(number(doc, "optimizer.learning_rate", o.get("learning_rate", 0.05))),
               steps=number(doc, "optimizer.steps", o.get("steps", 30), integer=True),
               tol=float(number(doc, "optimizer.tol", o.get("tol", 1e-5))))
    if out["learning_rate"] <= 0 or out["steps"] < 1 or out["tol"] < 0:
        raise doc.error("optimizer", "learning_rate must be > 0, steps >= 1 and tol >= 0")
    return out


def load(path) -> TuneSpec:
    doc, d, name, base = header(path, TOP)
    fronted = "front" in d
    controller = _choice(doc, "controller", d.get("controller"),
                         P.CONTROLLERS if fronted else tuple(c for c in P.CONTROLLERS if c != "passive"))
    afc_only(doc, "", d, controller)
    loop = _choice(doc, "loop", d.get("loop", "filtered"), P.LOOPS)
    if d.get("mass") == "ilc-trial":  # a tune file's objective is one run per scenario
        raise doc.error("mass", "ilc-trial learns over repeated trials (python -m afcjax.ilc FILE); "
                        "a tune file takes fixed or ilc")
    mass = _choice(doc, "mass", d.get("mass", "ilc"), P.MASS_LAWS)
    outer = _choice(doc, "outer", d.get("outer", "pd"), P.OUTERS)
    if outer != "pd" and controller != "afc":
        raise doc.error("outer", f"is the outer law under AFC; controller {controller!r} is its own law")
    batch = d.get("batch") or {}
    check_keys(doc, batch, BATCH_KEYS, "batch")
    axes = {str(k): _axis(doc, f"batch.axes.{k}", str(k), v) for k, v in (batch.get("axes") or {}).items()}
    samples = _samples(doc, batch["samples"]) if batch.get("samples") else None
    if axes and samples:
        raise doc.error("batch", "give axes: or samples:, not both")
    if fronted and "objective" in d:
        raise doc.error("objective", "a file with front: tunes the front's objectives; give objective: or front:, not both")
    weights, limits, penalty, how, param = _objective(doc, d.get("objective"))
    space = Space(axes, samples)
    if space.n > 4096:
        raise doc.error("batch", f"{space.n} scenarios; at most 4096 per tuning batch (each step simulates all of them)")
    model = _model(doc, d.get("model"))
    for part, names in (("weights", weights), ("limits", limits)):
        if "e_max_after_2s" in names and model["t_end"] <= 2.0:
            raise doc.error(f"objective.{part}.e_max_after_2s", f"is measured after 2 s, but model.t_end is "
                            f"{model['t_end']:g} s: it has no value (NaN); lengthen t_end or drop it")
    if "spectral_road" in (d.get("model") or {}):
        raise doc.error("model.spectral_road", "is read by the spectral metrics of linear-only sweeps; a tune file "
                        "simulates its batch; a front: section always uses the rational road (docs/MODEL.md 9.4)")
    static = P.Static(controller, loop, mass, model["road"], model["t_end"], model["dt_save"],
                      max_steps=model["max_steps"], dtype=model["dtype"], ride=model["ride"],
                      road_lines=model["road_lines"], outer=outer)
    tuned = {} if fronted else _tune(doc, d.get("tune"), static)
    case = checks.Case(controller, static, {k: v for k, (v, _) in base.items()}, "controller")
    broken = checks.first_broken(space, case, "batch.samples.ranges" if samples else "batch.axes")
    if broken:
        raise doc.error(broken.key, broken.message)
    scaled = sorted(set(LAWS[static.law].scaled if static.law else ()) & set(tuned))
    if "ka" in tuned and scaled:
        warnings_ka = [f"tune.ka: only K_a times {', '.join(scaled)} acts under {static.law}, so ka and "
                       f"{', '.join(scaled)} are redundant: the optimiser slides along the redundancy, often to a bound; "
                       "hold ka and tune the others (a front: section does)"]
    else:
        warnings_ka = []
    read = P.SPECTRAL_READS if fronted else ()  # a front's spectral metrics read the ISO road's parameters
    warnings = checks.unused(space, [case], read)
    warnings += [f"base.{p} is set but controller {controller!r} does not read it" for p in case.base
                 if not P.uses(static, p) and p not in read] + warnings_ka
    spec = TuneSpec(name=name, file=str(path), hash=doc.hash, parsed=d, controller=controller, loop=loop, mass=mass,
                    outer=outer, base=case.base, model=model, tune=tuned, weights=weights, limits=limits,
                    penalty=penalty, aggregate=how, aggregate_param=param, axes=axes, samples=samples,
                    optimizer=_optimizer(doc, d.get("optimizer")), warnings=warnings, static=static)
    if fronted:
        spec.front = frontfile.parse(doc, d, spec)
    return spec
