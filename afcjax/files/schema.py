"""JSON Schemas (draft 2020-12) of sweep, ILC and tune files, generated from the declarations the
loaders check against: the parameters' units and ranges (params.declarations, params.DERIVED), and
the keys and choices of sweepfile, tunefile and frontfile. An editor with a YAML language server
completes keys and flags unknown keys, wrong types and out-of-range values as the user types.

    python -m afcjax.sweep --schema [sweep | ilc | tune]     # the files in docs/schema/

The schema sees the file's shape; what depends on more than one value (a parameter a controller
does not read, a window that starts after t_end, a metric the run does not produce) the loader
still checks, with the file and line.
"""
from __future__ import annotations

import math

from . import frontfile, sweepfile, tunefile
from ..simulation import metrics as M
from ..physics import params as P
from ..analysis.objective import AGGREGATES
from .tunefile import OPTIMIZERS

NUMBER = {"type": "number"}
POSITIVE_INT = {"type": "integer", "minimum": 1}
NAME = {"type": "string", "pattern": f"^{sweepfile.NAME_PATTERN}$", "description": "the results folder's name"}


def _closed(keys: dict) -> dict:
    return {"type": "object", "properties": keys, "additionalProperties": False}


def _choice(options) -> dict:
    return {"enum": list(options)}


def value(path: str) -> dict:
    """One value of a parameter or derived axis: its kind and range."""
    rule, infinite = P.rule(path)
    if rule.kind == "letter":
        return {"enum": list(P.LABELS[path]), "description": rule.text}
    if rule.kind == "switch":
        return {"enum": [0, 1], "description": rule.text}
    out = {"type": "integer" if rule.kind == "integer" else "number", "description": rule.text}
    if math.isfinite(rule.lo):
        out["exclusiveMinimum" if rule.lo_open else "minimum"] = rule.lo
    if math.isfinite(rule.hi) and not infinite:
        out["exclusiveMaximum" if rule.hi_open else "maximum"] = rule.hi
    return out


def _group(prefix: str, defs: dict) -> dict:
    """A parameter mapping at `prefix` ("" the top): each child by name (a group nests, as a $ref)
    and every descendant by its dotted suffix, as io.flatten reads them."""
    decl = P.declarations()
    props = {}
    for p in (*decl, *P.DERIVED):
        if prefix and not p.startswith(prefix + "."):
            continue
        suffix = p[len(prefix) + 1:] if prefix else p
        if p in P.PATHS or p in P.DERIVED:
            unit = (P.DERIVED[p].spec if p in P.DERIVED else decl[p]).unit
            props[suffix] = {**value(p), "title": p + (f" ({unit})" if unit not in ("", "1") else "")}
        else:
            name = f"group.{p}"
            if name not in defs:
                defs[name] = _group(p, defs)
            props[suffix] = {"$ref": f"#/$defs/{name}"}
    return _closed(props)


def _axis(path: str) -> dict:
    one = value(path)
    listed = {"type": "array", "items": one, "minItems": 1}
    span = {"type": "array", "prefixItems": [NUMBER, NUMBER, POSITIVE_INT], "minItems": 3, "maxItems": 3}
    forms = {"values": listed, "linspace": span, "logspace": span}
    assert tuple(forms) == sweepfile.AXIS_KEYS
    return {"anyOf": [listed, {**_closed(forms), "minProperties": 1, "maxProperties": 1}]}


def _axes() -> dict:
    return _closed({p: _axis(p) for p in (*P.PATHS, *P.DERIVED)})


def _samples() -> dict:
    keys = {"n": POSITIVE_INT, "method": _choice(sweepfile.SAMPLE_METHODS), "seed": {"type": "integer", "minimum": 0},
            "ranges": _closed({p: {"type": "array", "items": value(p), "minItems": 2, "maxItems": 2}
                               for p in P.PATHS if P.rule(p)[0].kind != "switch"})}  # a switch has no range
    assert tuple(keys) == sweepfile.SAMPLE_KEYS
    return _closed(keys)


def _model() -> dict:
    keys = {"road": _choice(P.ROADS), "t_end": {"type": "number", "exclusiveMinimum": 0, "maximum": sweepfile.MAX_T_END},
            "dt_save": {"type": "number", "minimum": 1e-5, "maximum": 0.005}, "dtype": _choice(sweepfile.DTYPES),
            "max_steps": {"type": "integer", "minimum": 0, "maximum": sweepfile.MAX_STEPS}, "ride": {"type": "boolean"},
            "road_lines": {"type": "integer", "minimum": 1, "maximum": 256}, "spectral_road": _choice(P.SPECTRAL_ROADS)}
    assert tuple(keys) == sweepfile.MODEL_KEYS
    return _closed(keys)


def _controllers(defs, ilc=False) -> dict:
    keys = {"label": {"type": "string"}, "controller": _choice(P.CONTROLLERS), "loop": _choice(P.LOOPS),
            "mass": _choice(P.MASS_LAWS), "outer": _choice(P.OUTERS), "base_file": {"type": "string"},
            "base": {"$ref": "#/$defs/base"}}
    assert tuple(keys) == sweepfile.CTRL_KEYS
    return {"type": "array", "minItems": 1,
            "items": {"anyOf": [_choice(P.CONTROLLERS), {**_closed(keys), "required": ["controller"]}]}}


def _plot(metrics) -> dict:
    keys = {"x": {"type": "string"}, "y": {"type": "string"}, "reduce": _choice(sweepfile.REDUCE),
            "threshold": _closed({"metric": _choice(metrics), "value": NUMBER}),
            "scale": _choice(sweepfile.PLOT_SCALES), "clip": {"type": "number", "minimum": 50, "exclusiveMaximum": 100},
            "capacity": {"type": "boolean"}, "ratio_to": {"type": "string"}, "stability": {"type": "boolean"}}
    assert tuple(keys) == sweepfile.PLOT_KEYS and tuple(keys["threshold"]["properties"]) == sweepfile.THRESHOLD_KEYS
    return _closed(keys)


def _trajectories() -> dict:
    keys = {"worst": _closed({"metric": _choice(M.METRICS), "n": {"type": "integer", "minimum": 1, "maximum": 100}}),
            "scenarios": {"type": "array", "items": {"type": "integer", "minimum": 0}}}
    assert tuple(keys) == sweepfile.TRAJECTORY_KEYS and tuple(keys["worst"]["properties"]) == sweepfile.WORST_KEYS
    return _closed(keys)


def _document(title: str, keys: dict, top: tuple, defs: dict, required=()) -> dict:
    assert tuple(keys) == top, (tuple(keys), top)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": title,
            **_closed(keys), "required": list(required), "$defs": defs}


def sweep_schema(ilc: bool = False) -> dict:
    """A sweep file's schema, or with ilc an ILC file's (python -m afcjax.ilc)."""
    defs = {}
    defs["base"] = _group("", defs)
    common = {"name": NAME, "description": {"type": "string"}, "base": {"$ref": "#/$defs/base"},
              "model": _model(), "controllers": _controllers(defs), "axes": _axes(), "samples": _samples()}
    if ilc:
        keys = {**common, "plot": _plot(sweepfile.ILC_SUMMARY), "chunk_size": POSITIVE_INT,
                "trials": {"type": "integer", "minimum": 1, "maximum": sweepfile.MAX_TRIALS}}
        return _document("afcjax ILC file", keys, sweepfile.ILC_TOP, defs, ("name", "trials"))
    keys = {**common, "metrics": {"type": "array", "items": _choice(M.SWEEP_METRICS)},
            "plot": _plot(M.SWEEP_METRICS), "chunk_size": POSITIVE_INT, "trajectories": _trajectories()}
    return _document("afcjax sweep file", keys, sweepfile.TOP, defs, ("name",))


def tune_schema() -> dict:
    defs = {}
    defs["base"] = _group("", defs)
    gain = _closed({"init": NUMBER, "bounds": {"type": "array", "items": NUMBER, "minItems": 2, "maxItems": 2},
                    "scale": _choice(frontfile.SCALES)})
    assert tuple(gain["properties"])[:2] == tunefile.GAIN_KEYS and tuple(gain["properties"]) == frontfile.KNOB_KEYS
    objective = _closed({"weights": _closed({m: {"type": "number", "minimum": 0} for m in M.WEIGHTABLE}),
                         "limits": _closed({m: {"type": "number", "exclusiveMinimum": 0} for m in tunefile.OBJECTIVE_LIMITS}),
                         "penalty": NUMBER, "aggregate": _choice(AGGREGATES),
                         "temperature": {"type": "number", "exclusiveMinimum": 0},
                         "alpha": {"type": "number", "exclusiveMinimum": 0, "maximum": 1}})
    assert tuple(objective["properties"]) == tunefile.OBJECTIVE_KEYS
    optimizer = _closed({"name": _choice(OPTIMIZERS), "learning_rate": {"type": "number", "exclusiveMinimum": 0},
                         "steps": POSITIVE_INT, "tol": {"type": "number", "minimum": 0}})
    assert tuple(optimizer["properties"]) == tunefile.OPTIMIZER_KEYS
    batch = _closed({"axes": _axes(), "samples": _samples()})
    assert tuple(batch["properties"]) == tunefile.BATCH_KEYS
    from ..analysis.front import LIMITS, OBJECTIVES, SIM_LIMITS, SIM_OBJECTIVES

    validate = _closed({"axes": _axes(), "base": {"$ref": "#/$defs/base"}, "t_end": {"type": "number", "exclusiveMinimum": 0},
                        "road_lines": {"type": "integer", "minimum": 1, "maximum": 64}})
    assert tuple(validate["properties"]) == frontfile.VALIDATE_KEYS
    front = _closed({
        "objectives": {"type": "array", "minItems": 2, "maxItems": 3, "uniqueItems": True,
                       "items": _choice(OBJECTIVES + SIM_OBJECTIVES)},
        "limits": _closed({k: {"type": "number", "exclusiveMinimum": 0, **({"exclusiveMaximum": 1} if "liftoff" in k else {})}
                           for k in dict.fromkeys(LIMITS + SIM_LIMITS)}),
        "weights": {"anyOf": [{"type": "integer", "minimum": 2, "maximum": 256},
                              {"type": "array", "minItems": 1, "items": {"type": "array", "items": {"type": "number", "minimum": 0}}}]},
        "aggregate": _choice(frontfile.AGGREGATES), "temperature": {"type": "number", "exclusiveMinimum": 0},
        "augmentation": {"type": "number", "minimum": 0}, "penalty": {"type": "number", "exclusiveMinimum": 0},
        "exchange": {"type": "integer", "minimum": 0, "maximum": frontfile.MAX_EXCHANGE},
        "validate": validate,
        "refine": _closed({"steps": {"type": "integer", "minimum": 1, "maximum": frontfile.MAX_REFINE}})})
    assert tuple(front["properties"]) == frontfile.KEYS
    keys = {"name": NAME, "description": {"type": "string"}, "controller": _choice(P.CONTROLLERS),
            "loop": _choice(P.LOOPS), "mass": _choice(P.MASS_LAWS), "outer": _choice(P.OUTERS),
            "base": {"$ref": "#/$defs/base"}, "model": _model(),
            "tune": {"type": "object", "additionalProperties": {"anyOf": [gain, {"type": "null"}]}},
            "objective": objective, "batch": batch, "optimizer": optimizer, "front": front}
    return _document("afcjax tune file", keys, tunefile.TOP, defs, ("name", "controller"))


SCHEMAS = {"sweep": sweep_schema, "ilc": lambda: sweep_schema(ilc=True), "tune": tune_schema}


def text(kind: str) -> str:
    """The schema of `kind` (sweep, ilc, tune) as the JSON text of docs/schema/<kind>.schema.json."""
    import json

    return json.dumps(SCHEMAS[kind](), indent=1) + "\n"
