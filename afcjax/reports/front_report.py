"""`python -m afcjax.tune FILE` for a file with `front:` (docs/MODEL.md 9.4): the anchors and the
front's problems, the feasible and non-dominated points, their envelope efficiency, their
re-simulation on the held-out validation set, front.csv, nondominated.csv and front.png."""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from ..simulation import core, metrics as M
from .. import envelope
from ..analysis import front as Fr
from ..files import io
from ..physics import params as P
from ..files.scenarios import Space

VALIDATION = ("aw", "ride_accel_rms", "ride_tyre_load_rms", "ride_travel_rms", "liftoff_share", "fa_peak", "power_mean")
# The mean squares the envelope's efficiency reads (acceleration, tyre load, travel, a_w): spectral
# ones on a spectral front, the ride window's on a simulated one.
EFFICIENCY_READS = {False: ("spectral_accel_rms", "spectral_tyre_load_rms", "spectral_travel_rms", "spectral_aw"),
                    True: ("ride_accel_rms", "ride_tyre_load_rms", "ride_travel_rms", "aw")}


def lanes(spec):
    """(static, (lanes,) Params) of the tuning batch."""
    static, batch, _ = core.configure(spec.static, {**spec.base, **spec.scenarios()}, spec.model["dtype"])
    return static, batch


def short(path):
    return path.rpartition(".")[2]


def effective_gains(frame, batch, static):
    """K_a K_p, K_a K_d, K_a K_i where K_a multiplies a tuned gain (the non-redundant products)."""
    ka = float(np.asarray(batch.gains.ka).ravel()[0])
    for g in ("kp", "kd", "ki"):
        if g in frame and P.uses(static, "gains.ka"):
            frame[f"ka_{g}"] = ka * frame[g]
    return frame


def started_from(anchor_seeds, front_seeds) -> pd.Series:
    """front.csv's `started_from`: the seeds (front indices, -1: none) of the anchors, then of the
    front points, as point numbers (the anchors come first); NA where a point was never restarted."""
    seed = np.concatenate([anchor_seeds, front_seeds])
    return pd.Series(seed + len(anchor_seeds), dtype="Int64").where(seed >= 0)


def tune_front(spec, say=print) -> tuple[pd.DataFrame, dict]:
    """Solve the front; returns (points, info): one row per anchor and per weight vector."""
    fs = spec.front
    static, batch = lanes(spec)
    s = fs["settings"]
    t0 = time.perf_counter()
    fr = Fr.Front(static, batch, fs["knobs"], s)
    a, f, ideal, nadir = fr.anchors_and_front(fs["weights"])
    wall = time.perf_counter() - t0
    W = np.vstack([np.eye(len(s.objectives)), fs["weights"]])
    rows = pd.DataFrame({"point": np.arange(len(W)), "kind": ["anchor"] * len(s.objectives) + ["front"] * len(fs["weights"])})
    for i, o in enumerate(s.objectives):
        rows[f"w_{o}"] = W[:, i]
    U = np.vstack([a["u"], f["u"]])
    G = fr.gains(U)
    for i, k in enumerate(fs["knobs"]):
        rows[short(k.path)] = G[:, i]
    rows = effective_gains(rows, batch, static)
    F, L, ok = np.vstack([a["F"], f["F"]]), np.vstack([a["L"], f["L"]]), np.concatenate([a["ok"], f["ok"]])
    for i, o in enumerate(s.objectives):
        rows[o] = F[:, i]
    for i, (n, bound) in enumerate(s.limits):
        rows[f"worst_{n}"] = L[:, i]
    rows["feasible"] = Fr.feasible(L, ok, s.limits)
    for key in ("converged", "steps", "grad_norm", "solves"):
        rows[key] = np.concatenate([a[key], f[key]])
    rows["started_from"] = started_from(a["seed"], f["seed"])
    rows["J"] = np.concatenate([a["J"], f["J"]])
    rows["on_bound"] = fr.on_bound(U)
    rows["nondominated"] = Fr.nondominated(F, rows.feasible.to_numpy())
    eff = efficiency(fr, U, batch)
    for k, v in eff.items():
        rows[k] = v
    say(f"  {len(W)} problems x {s.steps} {'L-BFGS' if s.method == 'lbfgs' else 'Adam'} steps on "
        f"{batch.vehicle.ms0.shape[0]} {'simulated' if fr.simulated else 'spectral'} lanes in {wall:.1f} s "
        f"(with compile); {int((f['seed'] >= 0).sum())} points solved again from another point's optimum, "
        f"{int((a['solves'] > 1).sum())} anchors from a point (at most {most_solves(a, f)} "
        f"solves a problem; `steps` and `converged` are the last one's); "
        f"{int(rows.converged.sum())} converged, {int(rows.feasible.sum())} feasible, {int(rows.nondominated.sum())} non-dominated")
    info = dict(front=fr, U=U, ideal=ideal, nadir=nadir, static=static, batch=batch, solve_s=wall,
                history=np.vstack([a["history"], f["history"]]))
    if fs["refine"] is not None:
        rows = rows.join(refine(spec, fr, a["u"], f["u"], say))
    return rows, info


def most_solves(anchors: dict, front: dict) -> int:
    """The most solves one problem took (Front.exchange and settle)."""
    return int(max(front["solves"].max(), anchors["solves"].max()))


def refined_settings(s: Fr.Settings, steps: int) -> Fr.Settings:
    """A spectral front's settings with every objective and limit its simulated counterpart."""
    return dataclasses.replace(s, objectives=tuple(M.SIMULATED_OF[o] for o in s.objectives), steps=steps,
                               limits=tuple((M.SIMULATED_OF[n], b) for n, b in s.limits))


def refine(spec, fr, anchors, U, say=print) -> pd.DataFrame:
    """Each spectral point re-solved from where it ended by simulated steps on the file's batch
    (Front.refine, exchanged and settled as a spectral front is): ref_<parameter>, ref_<objective>,
    ref_worst_<limit>, ref_feasible, ref_converged, ref_steps, ref_nondominated, one row per point
    as tune_front's."""
    fs = spec.front
    s = refined_settings(fs["settings"], fs["refine"]["steps"])
    t0 = time.perf_counter()
    sfr = Fr.Front(fr.static_config, fr.batch, fr.knobs, s)
    a, f, _, _ = sfr.refine(anchors, U, fs["weights"])
    out = pd.DataFrame(index=range(len(anchors) + len(U)))
    V = np.vstack([a["u"], f["u"]])
    for i, k in enumerate(fr.knobs):
        out[f"ref_{short(k.path)}"] = sfr.gains(V)[:, i]
    F, L, ok = np.vstack([a["F"], f["F"]]), np.vstack([a["L"], f["L"]]), np.concatenate([a["ok"], f["ok"]])
    for i, o in enumerate(s.objectives):
        out[f"ref_{o}"] = F[:, i]
    for i, (n, _) in enumerate(s.limits):
        out[f"ref_worst_{n}"] = L[:, i]
    out["ref_feasible"] = Fr.feasible(L, ok, s.limits)
    for key in ("converged", "steps"):
        out[f"ref_{key}"] = np.concatenate([a[key], f[key]])
    out["ref_nondominated"] = Fr.nondominated(F, out.ref_feasible.to_numpy())
    say(f"  refined: {len(out)} points x {s.steps} simulated {'L-BFGS' if s.method == 'lbfgs' else 'Adam'} steps on "
        f"{fr.batch.vehicle.ms0.shape[0]} lanes "
        f"in {time.perf_counter() - t0:.1f} s, at most {most_solves(a, f)} solves a problem "
        f"(exchange); {int(out.ref_converged.sum())} converged, "
        f"{int(out.ref_feasible.sum())} feasible")
    return out


def efficiency(fr, U, batch) -> dict:
    """Mean over the lanes of each point's envelope efficiencies (z_s'' and a_w) at its own tyre
    load and travel (envelope.efficiency); needs waviness 2 (the rational road). On a simulated
    front they are read from the ride window's mean squares, so a finite window's sampling error
    (and the nonlinear tyre or stops) can put them a little above 1."""
    v, ok = fr.lanes(U)
    k, n = ok.shape
    none = {name: np.full(k, np.nan) for name in ("envelope_efficiency", "envelope_efficiency_aw")}
    if not np.all(np.asarray(batch.disturbance.road.waviness) == 2.0) or (
            fr.simulated and fr.static_config.road != "iso8608"):
        return none  # the envelope is the rational road's (waviness 2): another road has no envelope here
    p = jax.tree_util.tree_map(lambda x: jnp.tile(jnp.asarray(x, jnp.float64), k), batch)
    accel, tyre, travel, aw = (np.where(ok, v[name] ** 2, np.nan).ravel() for name in EFFICIENCY_READS[fr.simulated])
    e = envelope.efficiency(p, accel, tyre, travel, aw)
    return {name: np.nanmean(e[name].reshape(k, n), 1) if np.any(np.isfinite(e[name])) else none[name]
            for name in none}


def validate(spec, points: pd.DataFrame, say=print) -> pd.DataFrame:
    """Every point re-simulated on the held-out set: the mean of each VALIDATION metric over the
    scenarios that finished ok (tyre load over F_st, as the spectral one), and how many failed.
    A refined front's points are validated at their refined gains (ref_<parameter>)."""
    v = spec.front["validate"]
    grid = Space(v["axes"], None).all() if v["axes"] else {}
    n_s = len(next(iter(grid.values()))) if grid else 1
    k = len(points)
    over = {**spec.base, **v["base"]}
    over = {p_: np.tile(np.asarray(x), k) if np.ndim(x) else x for p_, x in over.items()}
    over.update({p_: np.tile(np.asarray(x), k) for p_, x in grid.items()})
    gain = "ref_{}" if spec.front["refine"] is not None else "{}"
    for knob in spec.front["knobs"]:
        over[knob.path] = np.repeat(points[gain.format(short(knob.path))].to_numpy(), n_s)
    t0 = time.perf_counter()
    r = core.simulate(spec.controller, loop=spec.loop, mass=spec.mass, outer=spec.outer, road="iso8608",
                      t_end=v["t_end"], overrides=P.resolve_derived(over), ride=True, road_lines=v["road_lines"])
    m = r.metrics
    ok = (m.status == "ok").to_numpy()
    out = pd.DataFrame(index=points.index)
    for name in VALIDATION:
        x = np.where(ok, m[name].to_numpy(), np.nan).reshape(k, n_s)
        out[f"val_{name}"] = np.nanmax(x, 1) if name == "fa_peak" else np.nanmean(x, 1)
    out["val_failed"] = (~ok).reshape(k, n_s).sum(1)
    out["val_scenarios"] = n_s
    wall = time.perf_counter() - t0
    say(f"  validation: {k} points x {n_s} held-out scenarios = {k * n_s} simulations in {wall:.1f} s "
        f"({int((~ok).sum())} not ok)")
    return out


def write(spec, points: pd.DataFrame, info: dict, out: Path):
    out.mkdir(parents=True, exist_ok=True)
    io.atomic_write(out / "front.csv", lambda p: points.to_csv(p, index=False, float_format="%.8g"))
    nd = points[points.nondominated].sort_values(spec.front["settings"].objectives[-1])
    io.atomic_write(out / "nondominated.csv", lambda p: nd.to_csv(p, index=False, float_format="%.8g"))
    hist = pd.DataFrame(info["history"].T, columns=[f"J_{i}" for i in points.point])
    hist.insert(0, "step", np.arange(len(hist)))
    io.atomic_write(out / "history.csv", lambda p: hist.to_csv(p, index=False, float_format="%.8g"))
    draw(spec, pd.read_csv(out / "front.csv"), out)  # from the CSV as written: `--redraw` gives the same pixels


def draw(spec, points: pd.DataFrame, out: Path):
    """front.png from the points (front.csv), stamped with the command that writes it."""
    from . import plots, stamp

    fig = plots.front_figure(points, spec.front["settings"], f"{spec.name}: {spec.controller}"
                             + (f" ({spec.mass} M^, outer {spec.outer})" if spec.afc else ""))
    stamp.save_png(fig, out / "front.png", plots.front_figure, f"python -m afcjax.tune {spec.file}")
    plots.plt.close(fig)
