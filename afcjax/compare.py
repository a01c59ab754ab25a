"""`python -m afcjax.compare TUNE_FILE ...`: tuned against tuned (docs/MODEL.md 8.4).

Each tune file's tuned gains (results/tune-<name>/tuned.yaml, written by `afcjax tune`) are run
on that file's batch and on its nominal scenario (the file's base: the paper's scenario). The files
must share one objective and batch, so that the table compares like with like; that is checked.
Ride metrics (aw, power_mean) are computed on the bump road over [onset + fade, t_end] = [6, 20] s.
Writes results/compare/tuned_vs_tuned.csv and tuned_vs_tuned.png, and prints the table;
--redraw draws the figure again from the CSV.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import cli
from .simulation import core
from .files import io, tunefile
from .physics import params as P
from .analysis.objective import FAILED_COST, aggregate, scenario_costs

COLUMNS = ("e_max_after_2s", "fa_peak", "power_mean", "aw")
PANELS = (("objective", 1.0, "objective (log)"), ("e_max_after_2s", 1e3, "largest error after 2 s (mm)"),
          ("fa_peak", 1e-3, "peak actuator force (kN)"), ("power_mean", 1.0, "mean actuator power (W)"),
          ("aw", 1.0, "a_w over 6-20 s (m/s²)"))  # (column, scale, label): nominal and worst bars where both exist


def compare_figure(table: pd.DataFrame):
    """One panel per column of the table: each controller's nominal and batch-worst value (the
    objective: one bar, on a log scale)."""
    from .reports.plots import plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.1 * len(PANELS), 3.8), layout="constrained")
    x = np.arange(len(table))
    for ax, (col, scale, title) in zip(axes, PANELS):
        if col == "objective":
            ax.bar(x, table[col], color="0.45")
            ax.set_yscale("log")
        else:
            for dx, kind, colour in ((-0.2, "nominal", "tab:blue"), (0.2, "worst", "tab:orange")):
                ax.bar(x + dx, table[f"{kind}_{col}"] * scale, width=0.4, color=colour,
                       label=kind if kind == "nominal" else "worst over the batch")
        ax.set_xticks(x, table.controller, rotation=30, ha="right")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    fig.legend(*axes[1].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=8)
    batch = f"{int(table.batch_n.iloc[0])}-scenario batch" if "batch_n" in table else "batch"
    fig.suptitle(f"Tuned against tuned: each controller at its own tuned gains, nominal scenario and {batch}")
    return fig


def draw(table: pd.DataFrame, out: Path):
    from .reports import stamp
    from .reports.plots import plt

    fig = compare_figure(table)
    stamp.save_png(fig, out / "tuned_vs_tuned.png", compare_figure, "python -m afcjax.compare")
    plt.close(fig)
DEFAULT = ["sweeps/tune_pd_common.yaml", "sweeps/tune_pid.yaml", "sweeps/tune_lqi.yaml", "sweeps/tune_afc.yaml",
           "sweeps/tune_afc_pid.yaml"]


def redraw(out: Path) -> list[Path]:
    """tuned_vs_tuned.png again from the tuned_vs_tuned.csv in `out`: nothing is run."""
    draw(pd.read_csv(io.need(out / "tuned_vs_tuned.csv", "python -m afcjax.compare")), out)
    return [out / "tuned_vs_tuned.png"]


def label(spec) -> str:
    if not spec.afc:
        return spec.controller
    return "afc" + ("" if spec.outer == "pd" else f"+{spec.outer}") + ("" if spec.loop == "filtered" else f" ({spec.loop})")


def _same_task(specs):
    key = lambda s: (s.weights, s.limits, s.penalty, s.aggregate, s.aggregate_param, repr(s.axes), repr(s.samples),
                     s.base, s.model)
    first = key(specs[0])
    for s in specs[1:]:
        if key(s) != first:
            raise ValueError(f"{s.file} does not share the objective and batch of {specs[0].file}; "
                             "tuned against tuned needs one task")


def run_one(spec, gains: dict) -> dict:
    """The row of one tuned controller: objective over the batch, nominal and worst-of-batch metrics."""
    g = {f"gains.{k}": v for k, v in gains.items()}
    kw = dict(loop=spec.loop, mass=spec.mass, outer=spec.outer, road=spec.model["road"], t_end=spec.model["t_end"],
              ride=True)
    batch = P.resolve_derived({**spec.base, **spec.scenarios(), **g})
    m = core.simulate(spec.controller, overrides=batch, **kw).metrics
    nominal = core.simulate(spec.controller, overrides={**spec.base, **g}, **kw).metrics.iloc[0]
    ok = (m.status == "ok").to_numpy()
    safe = {k: np.where(ok, m[k].to_numpy(), 0.0) for k in spec.weights.keys() | spec.limits.keys()}
    costs = np.where(ok, np.asarray(scenario_costs(safe, spec.weights, spec.limits, spec.penalty)), FAILED_COST)
    row = {"controller": label(spec), "tune_file": spec.file, "objective": float(aggregate(costs, spec.aggregate,
                                                                                          spec.aggregate_param)),
           "batch_ok": int(ok.sum()), "batch_n": len(ok)}
    row.update({f"nominal_{k}": nominal[k] for k in COLUMNS})
    row.update({f"worst_{k}": float(m[k].max()) if ok.all() else np.nan for k in COLUMNS})
    row.update({f"gain_{k}": v for k, v in gains.items()})
    return row


def tuned_gains(path: Path, spec) -> dict:
    """base.gains of a tuned.yaml, checked as a tune file is: known gains this controller reads, physical values."""
    doc = io.Doc(path)
    base = (doc.data or {}).get("base") if isinstance(doc.data, dict) else None
    if not isinstance(base, dict) or not isinstance(base.get("gains"), dict):
        raise doc.error("base.gains", "must map the tuned gains to their values (as afcjax tune writes it)")
    out = {}
    static = P.Static(spec.controller, loop=spec.loop, mass=spec.mass, outer=spec.outer)
    for p_, (v, key) in io.flatten(doc, {"gains": base["gains"]}, "", "base").items():
        if not P.uses(static, p_):
            raise doc.error(key, f"{label(spec)} does not read {p_}; this file's tuned gains must be ones it reads")
        try:
            P.check_value(p_, v)
        except ValueError as e:
            raise doc.error(key, str(e)) from None
        out[p_.partition(".")[2]] = float(v)
    return out


def _ride_window_fits(spec):
    """The ride columns (aw, power_mean) need a window [onset + fade + delay, t_end] that is not empty."""
    start = sum(float(spec.base.get(p, P.get_path(P.Params(), p)))
                for p in ("disturbance.road.onset", "disturbance.road.fade", "ride.delay"))
    if not start < spec.model["t_end"]:
        raise io.FileError(spec.file, "model.t_end", None, f"is {spec.model['t_end']:g} s, but compare's ride columns "
                           f"are measured from t_w = onset + fade + ride.delay = {start:g} s; lengthen t_end")


def main(argv=None):
    ap = cli.parser(prog="afcjax compare", description="Tuned against tuned: run each tune file's tuned "
                    "gains on the shared batch and nominal scenario; writes tuned_vs_tuned.csv.",
                    quiet="no progress lines")
    ap.add_argument("files", nargs="*", default=DEFAULT, help=f"tune files (default: {' '.join(DEFAULT)})")
    ap.add_argument("--out", type=Path, default=Path("results/compare"), help="output folder (default results/compare)")
    ap.add_argument("--redraw", action="store_true", help="draw tuned_vs_tuned.png again from the tuned_vs_tuned.csv "
                    "already in the output folder, without running anything")
    args = cli.parse(ap, argv)
    if args.redraw:
        return io.redraw_command(redraw, args.out)
    try:
        specs = [tunefile.load(f) for f in args.files]
        _same_task(specs)
        gains = []
        for s in specs:
            _ride_window_fits(s)
            path = Path("results") / f"tune-{s.name}" / "tuned.yaml"
            if not path.is_file():
                raise ValueError(f"{path} is missing: run `python -m afcjax.tune {s.file}` first")
            gains.append(tuned_gains(path, s))
        io.check_out(args.out)
    except (io.FileError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rows = []
    for i, (s, g) in enumerate(zip(specs, gains)):  # each: a compile and the batch, then the nominal run
        n = len(next(iter(s.scenarios().values()), [0]))
        if not args.quiet:
            print(f"[{i + 1}/{len(specs)}] {label(s)}: tuned gains on the {n}-scenario batch and the nominal "
                  "scenario ...", flush=True)
        rows.append(run_one(s, g))
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    io.atomic_write(args.out / "tuned_vs_tuned.csv", lambda p: table.to_csv(p, index=False, float_format="%.6g"))
    draw(table, args.out)
    print(io.terminal_table(table, "controller"))
    return 0


if __name__ == "__main__":
    cli.run(main)
