"""A tune file's `front:` section (docs/MODEL.md 9.4) -> the trade-off front's settings, weight
vectors, tuned parameters and validation set; errors name the file and key."""
from __future__ import annotations

import numpy as np

from ..physics import params as P
from ..analysis.front import LIMITS, OBJECTIVES, SIM_LIMITS, SIM_OBJECTIVES, Knob, Settings, simulated, weight_vectors
from .io import check_keys, flatten, number, type_name
from .sweepfile import _axis, _check_values, _choice

KEYS = ("objectives", "limits", "weights", "aggregate", "temperature", "augmentation", "penalty", "exchange",
        "validate", "refine")
MAX_REFINE = 200
MAX_EXCHANGE = 20
VALIDATE_KEYS = ("axes", "base", "t_end", "road_lines")
KNOB_KEYS = ("init", "bounds", "scale")
SCALES = ("log", "linear")
AGGREGATES = ("mean", "worst")
REFINE_KEYS = ("steps",)
# Only K_a K_p and K_a K_d (K_a K_i) act, so K_a is held and K_p, K_d, K_i are tuned; A and B
# have no spectral effect (M^ is fixed on the linear loop), but they do act on a simulated front.
REDUNDANT = {"ka": "only K_a K_p and K_a K_d act: K_a is held at its base value and kp, kd (ki) are tuned",
             "A": "the spectral metrics hold M^ fixed (docs/MODEL.md 9.4), so the ILC constants have no effect",
             "B": "the spectral metrics hold M^ fixed (docs/MODEL.md 9.4), so the ILC constants have no effect"}
OTHER = ("vehicle.c", "afc.tau_f")  # tunable beyond the gains: the passive damper, AFC's filter


def _redundant(sim: bool) -> dict:
    return {"ka": REDUNDANT["ka"]} if sim else REDUNDANT


def _tunable(static, sim=False):
    gains = [f"gains.{g}" for g in P.tunable_gains() if g not in _redundant(sim) and P.uses(static, f"gains.{g}")]
    return tuple(gains + [p for p in OTHER if P.uses(static, p)])


def _signed(static, path):
    """Tuned in linear space: a gain that may be zero or change sign."""
    return path == "gains.c_gnd" or (path == "gains.kp" and static.law == "hook")


def knobs(doc, t, static, sim=False) -> tuple:
    allowed = _tunable(static, sim)
    if not isinstance(t, dict) or not t:
        raise doc.error("tune", f"must map parameters to tune ({', '.join(allowed)}) to {{init:, bounds: [lo, hi]}}")
    out = []
    for name, spec in t.items():
        key = f"tune.{name}"
        path = str(name) if "." in str(name) else f"gains.{name}"
        if path.rpartition(".")[2] in _redundant(sim) and path.startswith("gains."):
            raise doc.error(key, f"is not tuned on a {'simulated' if sim else 'spectral'} front: "
                            f"{REDUNDANT[path.rpartition('.')[2]]}")
        if path not in allowed:
            hint = P.closest(path, allowed)
            raise doc.error(key, f"cannot be tuned for this controller; allowed: {', '.join(allowed)}"
                            + (f" (did you mean {hint!r}?)" if hint and hint != path else ""))
        spec = spec or {}
        check_keys(doc, spec, KNOB_KEYS, key)
        default = P.get_path(P.Params(), path)
        init = float(number(doc, f"{key}.init", spec.get("init", default)))
        scale = _choice(doc, f"{key}.scale", spec.get("scale", "linear" if _signed(static, path) else "log"),
                        SCALES)
        b = spec.get("bounds", [init / 100, init * 100] if scale == "log" and init > 0 else None)
        if not isinstance(b, list) or len(b) != 2:
            raise doc.error(f"{key}.bounds", f"must be [low, high]; got {type_name(b)}"
                            + (" (a linear-scale parameter has no default bounds)" if b is None else ""))
        lo, hi = (float(number(doc, f"{key}.bounds", x)) for x in b)
        if not lo < hi or (scale == "log" and not lo > 0):
            raise doc.error(f"{key}.bounds", f"must satisfy {'0 < ' if scale == 'log' else ''}low < high"
                            f"{' (log scale)' if scale == 'log' else ''}; got [{lo}, {hi}]")
        if not lo <= init <= hi:
            raise doc.error(f"{key}.init", f"{init} lies outside bounds [{lo}, {hi}]")
        _check_values(doc, f"{key}.bounds", path, [lo, hi])
        out.append(Knob(path, init, lo, hi, scale == "log"))
    return tuple(out)


def _positive(doc, key, x):
    x = float(number(doc, key, x))
    if not x > 0:
        raise doc.error(key, f"must be > 0; got {x}")
    return x


def _weights(doc, w, m):
    key = "front.weights"
    if isinstance(w, int) and not isinstance(w, bool):
        if not 2 <= w <= 256:
            raise doc.error(key, f"must be a count in [2, 256] or a list of weight vectors; got {w}")
        return weight_vectors(m, w)
    if not isinstance(w, list) or not w:
        raise doc.error(key, f"must be a count or a list of {m}-element weight vectors; got {type_name(w)}")
    rows = []
    for i, row in enumerate(w):
        if not isinstance(row, list) or len(row) != m:
            raise doc.error(f"{key}[{i}]", f"must be a list of {m} weights (one per objective); got {row!r}")
        row = [float(number(doc, f"{key}[{i}]", x)) for x in row]
        if min(row) < 0 or sum(row) <= 0:
            raise doc.error(f"{key}[{i}]", f"weights must be >= 0 with a positive sum; got {row}")
        rows.append(np.asarray(row) / sum(row))
    return np.asarray(rows)


def _validate(doc, v):
    if v is None:
        return None
    check_keys(doc, v, VALIDATE_KEYS, "front.validate")
    axes = {str(k): _axis(doc, f"front.validate.axes.{k}", str(k), a) for k, a in (v.get("axes") or {}).items()}
    base = flatten(doc, v.get("base"), "", "front.validate.base")
    for path, (value, key) in base.items():
        _check_values(doc, key, path, value)
    t_end = _positive(doc, "front.validate.t_end", v.get("t_end", 26.0))
    lines = number(doc, "front.validate.road_lines", v.get("road_lines", P.Static.road_lines), integer=True)
    if not 1 <= lines <= 64:
        raise doc.error("front.validate.road_lines", f"must be in [1, 64]; got {lines}")
    return dict(axes=axes, base={p: val for p, (val, _) in base.items()}, t_end=t_end, road_lines=lines)


def parse(doc, d, spec) -> dict:
    """{settings, weights (k, m), knobs, validate (None or dict)} from the file's data d."""
    f = d.get("front")
    check_keys(doc, f, KEYS, "front")
    static = spec.static
    if spec.limits or spec.weights != {"itae": 1.0}:
        raise doc.error("objective", "a file with front: takes its objectives and limits from front:")
    objs = f.get("objectives")
    if not isinstance(objs, list) or not 2 <= len(objs) <= 3 or len(set(objs)) != len(objs):
        raise doc.error("front.objectives", f"must list 2 or 3 different objectives, all spectral ({', '.join(OBJECTIVES)}) "
                        f"or all simulated ({', '.join(SIM_OBJECTIVES)}); got {objs!r}")
    sim = simulated(objs)
    family, kind = (SIM_OBJECTIVES, "simulated") if sim else (OBJECTIVES, "spectral")
    for i, o in enumerate(objs):
        if o in (OBJECTIVES if sim else SIM_OBJECTIVES):
            raise doc.error(f"front.objectives[{i}]", f"{o!r} is not {kind} like {objs[0]!r}: a front's objectives are "
                            f"all spectral (the rational road) or all simulated (the file's batch); got {objs!r}")
        _choice(doc, f"front.objectives[{i}]", o, family)
    if sim and not P.ride_on(static):
        raise doc.error("front.objectives", f"simulated objectives ({', '.join(objs)}) are ride metrics: they need "
                        "the ride states, as on model: {road: iso8608} (or model.ride: true)")
    if not sim and static.sampled:
        raise doc.error("loop", "the sampled AFC loop has no single transfer function: a spectral front "
                        "needs loop filtered or ideal (or simulated objectives)")
    limits = f.get("limits") or {}
    allowed = SIM_LIMITS if sim else LIMITS
    for k in limits if isinstance(limits, dict) else ():
        if k in (LIMITS if sim else SIM_LIMITS) and k not in allowed:
            raise doc.error(f"front.limits.{k}", f"is a {'spectral' if sim else 'simulated'} limit, but this front is "
                            f"{kind}; its limits are {', '.join(allowed)}")
    check_keys(doc, limits, allowed, "front.limits")
    lim = tuple((k, _positive(doc, f"front.limits.{k}", v)) for k, v in limits.items())
    for k, b in lim:
        if k in ("liftoff_probability", "liftoff_share") and not b < 1:
            raise doc.error(f"front.limits.{k}", f"must be in (0, 1); got {b}")
    opt = {k: spec.optimizer[k] for k in (d.get("optimizer") or {})}  # a front's own defaults elsewhere
    settings = Settings(objectives=tuple(objs), limits=lim,
                        aggregate=_choice(doc, "front.aggregate", f.get("aggregate", "mean"), AGGREGATES),
                        temperature=_positive(doc, "front.temperature", f.get("temperature", 0.01)),
                        augmentation=float(number(doc, "front.augmentation", f.get("augmentation", 0.01))),
                        penalty=_positive(doc, "front.penalty", f.get("penalty", 1.0e4)),
                        steps=opt.get("steps", 60), method=opt.get("name", "lbfgs"),
                        learning_rate=spec.optimizer["learning_rate"], tol=opt.get("tol", 1e-9),
                        exchanges=number(doc, "front.exchange", f.get("exchange", 3), integer=True))
    if not 0 <= settings.exchanges <= MAX_EXCHANGE:
        raise doc.error("front.exchange", f"is a number of passes in [0, {MAX_EXCHANGE}] (0: none); got {settings.exchanges}")
    if settings.augmentation < 0:
        raise doc.error("front.augmentation", f"must be >= 0; got {settings.augmentation}")
    return dict(settings=settings, weights=_weights(doc, f.get("weights", 16), len(objs)),
                knobs=knobs(doc, d.get("tune"), static, sim), validate=_validate(doc, f.get("validate")),
                refine=_refine(doc, f.get("refine"), sim, static))


def _refine(doc, r, sim, static):
    """front.refine: {steps: N}: a spectral front's points re-solved by N simulated steps on the file's
    own batch (its objectives and limits as their simulated counterparts, metrics.SIMULATED_OF)."""
    if r is None:
        return None
    check_keys(doc, r, REFINE_KEYS, "front.refine")
    if sim:
        raise doc.error("front.refine", "refines a spectral front by simulated steps; this front is simulated already")
    if not P.ride_on(static):
        raise doc.error("front.refine", "re-solves the points on the file's own batch with ride metrics: it needs "
                        "the ride states, as on model: {road: iso8608}")
    steps = number(doc, "front.refine.steps", r.get("steps", 10), integer=True)
    if not 1 <= steps <= MAX_REFINE:
        raise doc.error("front.refine.steps", f"must be in [1, {MAX_REFINE}]; got {steps}")
    return {"steps": steps}
