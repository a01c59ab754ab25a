"""`python -m afcjax.tune FILE`: gradient-based gain tuning over a scenario batch (optax); a file
with a `front:` section runs a trade-off front instead (afcjax.analysis.front, afcjax.reports.front_report).

Gains are optimised in log space (so they stay positive) and projected onto their
bounds after every step. Gradients are forward mode through the adaptive integrator.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import cli
from .simulation import core
from .files import io, tunefile
from .reports import stamp
from .analysis.objective import make_objective, value_and_grad


def build(spec):
    """(static, batch params, jitted value-and-grad, value) for a tune spec (the value is not
    jitted: it is called inside the jitted L-BFGS update, and compiler options go on the outer jit)."""
    static, batch, n = core.configure(spec.static, {**spec.base, **spec.scenarios()}, spec.model["dtype"])
    names = tuple(spec.tune)
    f = make_objective(static, batch, names, spec.weights, spec.limits, spec.penalty, spec.aggregate,
                       spec.aggregate_param)
    return static, batch, n, names, core.jit(value_and_grad(f)), f


def optimise(spec, quiet=False):
    """Run the optimiser; returns (history DataFrame, best gains dict, info dict)."""
    import jax.numpy as jnp
    import optax
    from tqdm import tqdm

    static, batch, n, names, vg, f = build(spec)
    lo = np.log([spec.tune[g][1] for g in names])
    hi = np.log([spec.tune[g][2] for g in names])
    x = jnp.log(jnp.asarray([spec.tune[g][0] for g in names]))
    o = spec.optimizer
    if o["name"] == "adam":
        opt = optax.adam(o["learning_rate"])
    else:  # backtracking needs only values: the default zoom line search would need reverse mode
        opt = optax.lbfgs(linesearch=optax.scale_by_backtracking_linesearch(max_backtracking_steps=20))
    # One compiled update (the line search evaluates the objective inside it, so it is traced once).
    lbfgs_update = core.jit(lambda g, s, z, v: opt.update(g, s, z, value=v, grad=g, value_fn=lambda w: f(w)[0]))
    state = opt.init(x)
    t0 = time.perf_counter()
    vg_c = vg.lower(x).compile()
    compile_s = time.perf_counter() - t0
    rows, best, prev = [], (np.inf, x), None
    bar = tqdm(range(o["steps"]), desc=f"tune {spec.name}", disable=quiet, dynamic_ncols=True)
    t0 = time.perf_counter()
    interrupted = False
    try:  # Ctrl-C keeps the finished iterations
        for it in bar:
            val, grad, _ = vg_c(x)
            val = float(val)
            rows.append({"iteration": it, "objective": val, **{g: float(np.exp(x[i])) for i, g in enumerate(names)},
                         "grad_norm": float(jnp.linalg.norm(grad)), "time_s": time.perf_counter() - t0})
            bar.set_postfix(objective=f"{val:.5g}")
            if val < best[0]:
                best = (val, x)
            if not np.all(np.isfinite(np.asarray(grad))):
                break
            if prev is not None and abs(prev - val) <= o["tol"] * abs(prev):
                break
            prev = val
            if o["name"] == "adam":
                upd, state = opt.update(grad, state, x)
            else:
                upd, state = lbfgs_update(grad, state, x, val)
            x = jnp.clip(optax.apply_updates(x, upd), lo, hi)  # projection onto the bounds
    except KeyboardInterrupt:
        interrupted = True
    bar.close()
    hist = pd.DataFrame(rows)
    gains = {g: float(np.exp(best[1][i])) for i, g in enumerate(names)}
    info = dict(compile_s=compile_s, scenarios=n, iterations=len(rows), simulations=len(rows) * n,
                tangents=len(names), static=static, batch=batch, f=core.jit(f), names=names, interrupted=interrupted)
    return hist, gains, info


def write_outputs(spec, hist, gains, info, out: Path):
    import yaml

    out.mkdir(parents=True, exist_ok=True)
    f, names = info["f"], info["names"]
    x_paper = np.log([spec.tune[g][0] for g in names])
    x_tuned = np.log([gains[g] for g in names])
    j_paper, c_paper = (np.asarray(v) for v in f(x_paper))
    j_tuned, c_tuned = (np.asarray(v) for v in f(x_tuned))
    header = (f"# Tuned by `afcjax tune {spec.file}` ({spec.controller}, {spec.aggregate} objective "
              f"{float(j_paper):.6g} -> {float(j_tuned):.6g}).\n# Use it from a sweep file's controller as base_file: <this file> (sweeps/tuned.yaml), or paste\n# its base: block.\n")
    io.atomic_text(out / "tuned.yaml", header + yaml.safe_dump({"base": {"gains": gains}}, sort_keys=False))
    io.atomic_write(out / "history.csv", lambda p: hist.to_csv(p, index=False, float_format="%.8g"))
    nominal = {k: v for k, v in spec.base.items()}
    runs = {}
    for label, g in (("paper", {n: spec.tune[n][0] for n in names}), ("tuned", gains)):
        over = {**nominal, **{f"gains.{k}": v for k, v in g.items()}}
        runs[label] = core.simulate(spec.controller, loop=spec.loop, mass=spec.mass, outer=spec.outer,
                                    road=spec.model["road"],
                                    t_end=spec.model["t_end"], overrides=over, trajectory_dt=0.01,
                                    ride=spec.model["ride"], road_lines=spec.model["road_lines"])
    rows = []
    for label, j, c in (("paper", j_paper, c_paper), ("tuned", j_tuned, c_tuned)):
        m = runs[label].metrics.iloc[0]
        g = {n: spec.tune[n][0] for n in names} if label == "paper" else gains
        rows.append({"gains": label, "objective": float(j), "batch_cost_worst": float(np.max(c)),
                     "batch_cost_median": float(np.median(c)), **g,
                     **{f"nominal_{k}": m[k] for k in ("e_rms", "e_max_after_2s", "itae", "accel_rms", "fa_peak")}})
    table = pd.DataFrame(rows)
    io.atomic_write(out / "comparison.csv", lambda p: table.to_csv(p, index=False, float_format="%.6g"))
    traces = pd.concat([pd.DataFrame({"gains": label, "t": r.t, **{k: r.traj[k][0] for k in TRACED}})
                        for label, r in runs.items()], ignore_index=True)
    costs = pd.DataFrame({"paper": c_paper, "tuned": c_tuned})
    io.atomic_write(out / TRACES, lambda p: traces.to_parquet(p, index=False, compression="zstd"))
    io.atomic_write(out / COSTS, lambda p: costs.to_csv(p, index=False))  # every digit: the figure redraws exactly
    draw_outputs(spec, hist, traces, costs, out)
    return table


TRACED = ("zs", "fa", "e")  # the nominal scenario's signals the comparison figure draws
TRACES, COSTS = "comparison_traces.parquet", "batch_costs.csv"  # committed, so the figures redraw


def draw_outputs(spec, hist, traces: pd.DataFrame, costs: pd.DataFrame, out: Path):
    """convergence.png and comparison.png from the history, the nominal traces and the batch's costs."""
    from types import SimpleNamespace

    from .reports import plots

    names = list(spec.tune)  # as build() orders them
    bounds = {g: tuple(spec.tune[g][:3]) for g in names}
    runs = {label: SimpleNamespace(t=g.t.to_numpy(), traj={k: g[k].to_numpy()[None] for k in TRACED})
            for label, g in traces.groupby("gains", sort=False)}
    command = f"python -m afcjax.tune {spec.file}"
    for name, drawer, fig in (("convergence", plots.convergence_figure, plots.convergence_figure(hist, names, bounds)),
                              ("comparison", plots.tune_comparison_figure,
                               plots.tune_comparison_figure(runs, costs.paper.to_numpy(), costs.tuned.to_numpy(),
                                                            spec.aggregate))):
        stamp.save_png(fig, out / f"{name}.png", drawer, command)
        plots.plt.close(fig)


def redraw(spec, out: Path, simulate_missing: bool = True) -> list[Path]:
    """The figures again from the results already in `out`: front.csv for a front; history.csv,
    tuned.yaml and the comparison's traces and costs otherwise. Nothing is tuned; with
    simulate_missing, traces and costs an older run did not write are computed (two simulations
    and the batch objective at both gains) and written. Returns the PNGs written."""
    import yaml

    need = ["front.csv"] if spec.front is not None else ["history.csv", "tuned.yaml"]
    if spec.front is None and not simulate_missing:
        need += [TRACES, COSTS]
    for name in need:
        io.need(out / name, f"python -m afcjax.tune {spec.file}")
    if spec.front is not None:
        from .reports import front_report

        front_report.draw(spec, pd.read_csv(out / "front.csv"), out)
        return [out / "front.png"]
    hist = pd.read_csv(out / "history.csv")
    if (out / TRACES).is_file() and (out / COSTS).is_file():
        draw_outputs(spec, hist, pd.read_parquet(out / TRACES), pd.read_csv(out / COSTS), out)
    else:
        gains = yaml.safe_load((out / "tuned.yaml").read_text())["base"]["gains"]
        _, _, _, names, _, f = build(spec)
        write_outputs(spec, hist, gains, {"f": f, "names": names}, out)
    return [out / "convergence.png", out / "comparison.png"]


def main(argv=None):
    ap = cli.parser(prog="afcjax tune", description="Tune gains by gradient descent through the "
                    "simulation, robust over a scenario batch; or, for a file with a front: section, "
                    "a comfort / road-holding / working-space trade-off front on the spectral ride "
                    "metrics, validated in simulation (README: Trade-off fronts; docs/MODEL.md 9.4). "
                    "Writes results/tune-<name>/.", quiet="no progress bar")
    ap.add_argument("file", help="tune file (YAML), e.g. sweeps/tune_pd.yaml")
    ap.add_argument("--out", type=Path, help="output folder (default results/tune-<name>)")
    ap.add_argument("--redraw", action="store_true", help="redraw the figures from the results already in the output "
                    "folder (front.csv; or history.csv and tuned.yaml) without tuning")
    args = cli.parse(ap, argv)

    def work():
        spec = tunefile.load(args.file)
        out = args.out or Path("results") / f"tune-{spec.name}"
        io.check_out(out)
        if args.redraw:
            return spec, out, "redraw"
        for w in spec.warnings:
            print(f"warning: {spec.file}: {w}", file=sys.stderr)
        return spec, out, None if spec.front is not None else optimise(spec, quiet=args.quiet)

    def work_front(spec, out):
        from .reports import front_report

        say = (lambda *_: None) if args.quiet else (lambda m: print(m, flush=True))
        say(f"front {spec.name}: {spec.controller}, {len(spec.front['weights'])} weight vectors, "
            f"objectives {', '.join(spec.front['settings'].objectives)}")
        points, info = front_report.tune_front(spec, say)
        if spec.front["validate"] is not None:
            points = points.join(front_report.validate(spec, points, say))
        front_report.write(spec, points, info, out)
        return points

    try:
        done, code = io.run_or_refuse(args.file, work)
        if code:
            return code
        spec, out, result = done
        if isinstance(result, str):  # --redraw
            return io.redraw_command(redraw, spec, out)
        if spec.front is not None:
            points = work_front(spec, out)
            cols = ["point", "kind", *[short for short in points.columns if short.startswith("ka_")],
                    *spec.front["settings"].objectives, "feasible", "converged", "nondominated", "envelope_efficiency_aw"]
            print(points[[c for c in dict.fromkeys(cols) if c in points]].to_string(index=False))
            print(f"-> {out}/front.csv, nondominated.csv, front.png")
            return 0
        hist, gains, info = result
    except KeyboardInterrupt:
        print("\ninterrupted; nothing written", file=sys.stderr)
        return 130
    if not len(hist):
        print("\ninterrupted before the first iteration; nothing written", file=sys.stderr)
        return 130
    table = write_outputs(spec, hist, gains, info, out)
    if info["interrupted"]:
        print(f"\ninterrupted after {info['iterations']} iteration(s): the best gains so far are in {out}/tuned.yaml "
              "(history.csv holds every finished step); rerun the same command to tune again, or start from them "
              "(tune.<gain>.init)", file=sys.stderr)
        return 130
    print(io.terminal_table(table))
    print(f"{info['iterations']} iterations x {info['scenarios']} scenarios = {info['simulations']} simulations "
          f"(forward mode, {info['tangents']} tangents each); compile {info['compile_s']:.1f} s -> {out}/")
    return 0


if __name__ == "__main__":
    cli.run(main)
