"""Adding an outer law, a road or a simulated metric from outside the package
(docs/CONTRIBUTING.md): `register` puts a law in controllers.LAWS, `register_road` a road in
roads.ROADS, `register_metric` a metric in metrics.DECLARED; each regenerates the tables they
feed (params.rebuild, metrics.rebuild) and forgets the compiled programs, whose state layout or
names they change. It sits above the layers it updates, so none of them imports it."""
from __future__ import annotations

import dataclasses

from .physics import controllers, params, roads
from .simulation import core, metrics, parallel
from . import linear
from .analysis import trials
from .physics.controllers import Law
from .simulation.metrics import Metric
from .physics.roads import Profile


def register(name: str, law: Law) -> None:
    """Add an outer law: it becomes a controller of its own and an `outer` for AFC, and the
    gains it declares become parameters (params.rebuild regenerates every table)."""
    if name in controllers.LAWS or name in ("passive", "afc"):
        raise ValueError(f"a law named {name!r} exists already")
    controllers.check_law(name, law, {f.name for f in dataclasses.fields(params.Gains)})
    _add(controllers.LAWS, name, law, params.rebuild)


def unregister(name: str) -> None:
    """Remove a law added by `register` (and the gains it declared)."""
    _remove(controllers.LAWS, name, params.rebuild)


def register_road(name: str, profile: Profile) -> None:
    """Add a road: `model.road` accepts it, and the disturbance.road.* fields it reads warn as the
    built-in roads' do. Its parameters are existing params.Road fields (`profile.reads`)."""
    fields = {f.name for f in dataclasses.fields(params.Road)}
    if name in roads.ROADS:
        raise ValueError(f"a road named {name!r} exists already")
    unknown = [r for r in profile.reads if r not in fields]
    if unknown or not callable(profile.height) or not callable(profile.breakpoints):
        raise ValueError(f"road {name!r}: height and breakpoints must be functions, and reads names "
                         f"disturbance.road fields ({', '.join(sorted(fields))}); got {', '.join(unknown) or 'no functions'}")
    _add(roads.ROADS, name, profile, params.rebuild)


def unregister_road(name: str) -> None:
    """Remove a road added by `register_road`."""
    _remove(roads.ROADS, name, params.rebuild)


def register_metric(name: str, metric: Metric) -> None:
    """Add a simulated metric (source "run" or "ride", with its formula and any integral of its
    own): every simulation then computes it, a sweep or tune file may ask for it, and its unit
    and words label its figures."""
    if name in metrics.DECLARED:
        raise ValueError(f"a metric named {name!r} exists already")
    if metric.source not in ("run", "ride") or not callable(metric.formula):
        raise ValueError(f"metric {name!r}: a registered metric is simulated (source 'run' or 'ride') and needs a "
                         f"formula (metrics.Window) -> value; got source {metric.source!r}")
    _add(metrics.DECLARED, name, metric, metrics.rebuild)


def unregister_metric(name: str) -> None:
    """Remove a metric added by `register_metric` (and its integrals' rows)."""
    _remove(metrics.DECLARED, name, metrics.rebuild)


def _add(table: dict, name: str, value, rebuild) -> None:
    """table[name] = value and the generated tables rebuilt; on a failed rebuild, as before."""
    table[name] = value
    try:
        rebuild()
    except BaseException:
        del table[name]
        rebuild()
        raise
    _forget_programs()


def _remove(table: dict, name: str, rebuild) -> None:
    del table[name]
    rebuild()
    _forget_programs()


def _forget_programs() -> None:
    """Compiled programs are cached per static configuration (the law's name): a law registered
    again under that name must not reuse the old one's."""
    for cache in (core.compiled, parallel.sharded, parallel.segmented, trials.compiled, linear._compiled):
        cache.cache_clear()
    trials._EXECUTABLES.clear()
