"""The parameter reference (docs/PARAMETERS.md, `python -m afcjax.sweep --list-params`), generated
from the declarations in afcjax/physics/params.py: every key, its unit, default, allowed values and who reads it."""
from __future__ import annotations

from ..physics import params as P

_WHO = {"law": "law", "controller": "controller", "mass": "mass", "loop": "loop", "road": "road",
        "ride": "ride metrics on", "stops": "bump stops on", "driven": "any actuated controller",
        "controller_is_afc": "not AFC", "noisy": "some sensor noise"}


def _where(where) -> str:
    if isinstance(where, tuple):
        return " or ".join(_where(w) for w in where)
    parts = []
    for key, values in where.items():
        if key == "driven" and "controller_is_afc" in where:
            continue
        if key in ("ride", "stops", "driven", "noisy"):
            parts.append(_WHO[key])
        elif key == "controller_is_afc":
            parts.append("controller afc" if values == (True,) else f"controller {'/'.join(P.OUTERS)}")
        else:
            parts.append(f"{_WHO[key]} {'/'.join(map(str, values))}")
    return ", ".join(parts)


def read_by(path: str) -> str:
    """Who reads `path`, in words: its own entry or its group's; 'all' where no entry limits it."""
    target = P.DERIVED[path].target if path in P.DERIVED else path
    while target:
        if target in P.USES:
            return _where(P.USES[target])
        target = target.rpartition(".")[0]
    return "all"


def rows() -> list[dict]:
    out = []
    defaults = P.Params()
    for path in P.PATHS:
        s = P.SPECS[path]
        out.append(dict(key=path, unit=s.unit, default=f"{P.get_path(defaults, path):g}",
                        allowed=("any number (±inf allowed)" if s.rule.text == "a finite number" else s.rule.text + " (inf allowed)")
                        if s.infinite else s.rule.text, read_by=read_by(path),
                        linear=_linear(path), doc=s.doc))
    for path, d in P.DERIVED.items():
        out.append(dict(key=path, unit=d.spec.unit, default="", allowed=d.spec.rule.text, read_by=read_by(path),
                        linear=_linear(path), doc=f"axis only: sets {d.target} ({d.description})"))
    return out


def _linear(path: str) -> str:
    if path in P.SPECTRAL_READS:
        return "spectral"
    return "no" if any(path == u or path.startswith(u + ".") for u in P.LINEAR_UNREAD) else "yes"


def markdown() -> str:
    head = ("# Parameter reference\n\nGenerated from the declarations in `afcjax/physics/params.py` by "
            "`python -m afcjax.sweep --list-params > docs/PARAMETERS.md`; tests/test_registry.py checks it is current.\n"
            "Every key may be set in a file's `base:` (nested or dotted) or swept as an axis. *Read by* names the "
            "configurations that read a key: a swept key that a controller does not read gets a warning. *Linear*: "
            "read by the linear and spectral analysis (docs/MODEL.md 8.5, 9.1); *spectral*: by the spectral metrics "
            "only.\n\n"
            "| key | unit | default | allowed | read by | linear | meaning |\n|---|---|---|---|---|---|---|\n")
    cell = lambda v: str(v).replace("|", "\\|")
    return head + "".join("| " + " | ".join(cell(r[k]) for k in ("key", "unit", "default", "allowed", "read_by",
                                                                      "linear", "doc")) + " |\n" for r in rows())


def metrics_markdown() -> str:
    """docs/METRICS.md: every result column's unit, meaning and how its values read, from metrics.DECLARED."""
    from ..simulation import metrics as M

    of = lambda *sources: [k for k, m in M.DECLARED.items() if m.source in sources]  # noqa: E731
    groups = [("simulated, whole run", of("run")), ("simulated, ride window (docs/MODEL.md 8.2)", of("ride")),
              ("linear analysis, no integration (8.5)", of("linear")),
              ("spectral and envelope, no integration (9.1-9.2)", of("spectral", "envelope")),
              ("a trade-off front's spectral limits (9.4; front.csv, not sweep columns)", of("limit")),
              ("bookkeeping and learning", of("learning", "solver"))]
    assert sorted(k for _, g in groups for k in g) == sorted(M.DECLARED), "every declared column in one group"
    reads = {"magnitude": ">= 0", "signed": "either sign", "fraction": "0 to 1", "state": "a label or a flag"}
    head = ("# Metric reference\n\nGenerated from `metrics.DECLARED` in `afcjax/simulation/metrics.py` by "
            "`python -m afcjax.sweep --list-metrics > docs/METRICS.md`; tests/test_registry.py checks it is current. "
            "Every column of `results.parquet` and `summary.csv` (as `<metric>_worst` and `<metric>_median`) is one "
            "of these; `meta.json` lists their units. *Worst* is the summary's worst value: the largest, or the "
            "smallest where lower is worse; it is NaN where any scenario of the controller failed (see `share_ok`).\n")
    cell = lambda v: str(v).replace("|", "\\|")  # noqa: E731
    out = [head]
    for title, names in groups:
        out.append(f"\n## {title[0].upper() + title[1:]}\n\n| metric | unit | meaning | values | worst |\n|---|---|---|---|---|\n")
        for k in names:
            d = M.declared(k)
            out.append(f"| `{k}` | {cell(d.unit) or '-'} | {cell(d.words)} | {reads[d.kind]}"
                       f"{f' (about {d.centre:g})' if d.kind == 'signed' and d.centre else ''} | "
                       f"{'smallest' if d.worse == 'lower' else 'largest'} |\n")
    return "".join(out)
