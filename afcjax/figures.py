"""`python -m afcjax.figures` (also `afcjax figures`): every committed figure drawn again from the
data committed beside it, with no simulation.

Each PNG's stamp (afcjax.reports.stamp) names the command that wrote it. That command's module has a
`redraw` that reads only what the command commits in its folder, and draws through the same
functions as the run:

  sweep FILE       heatmap.parquet, trajectories_figure.parquet
  ilc FILE         learning.parquet, summary.csv
  tune FILE        history.csv, comparison_traces.parquet, batch_costs.csv; or front.csv
  compare          tuned_vs_tuned.csv
  linear           modes.csv, frf.csv, vehicles.csv, band.csv, band_failed.csv, z_plane.csv,
                   root_locus.csv, aw_psd.csv, wheel_hop_damping.csv
  paper            trajectories.csv, trajectories_1ms.parquet
  ride_report      road_psd.csv, comfort_vs_holding.csv, trace.parquet, response_psd.csv
  envelope         envelope.csv, points.csv
  front_study      the fronts' front.csv, envelope_curve.csv, reference.yaml

A figure whose data is missing is named with the command that writes it, and the exit code is 1.
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from . import cli
from .files import io
from .reports import stamp

ROOT = Path("results")


def committed_pngs(root: Path = ROOT) -> list[Path]:
    """The PNGs git tracks under root (every PNG there, outside a git checkout)."""
    try:
        out = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True).stdout
        tracked = [root / p for p in out.split() if p.endswith(".png")]
        if tracked:
            return tracked
    except (OSError, subprocess.CalledProcessError):
        pass
    return sorted(root.rglob("*.png"))


def plan(pngs) -> dict:
    """{command: [its PNGs]}, from each PNG's stamp; unstamped PNGs under None."""
    out = {}
    for png in pngs:
        out.setdefault(stamp.read(png).get("afcjax-command"), []).append(png)
    return out


def _out(pngs) -> Path:
    return Path(pngs[0]).parent


def redraw(command: str, pngs) -> list[Path]:
    """Run one command's redraw; `pngs` are its committed figures (their folder is its output)."""
    words = command.split()
    if words[:2] != ["python", "-m"] or not words[2].startswith("afcjax."):
        raise ValueError(f"not an afcjax command: {command!r}")
    module, args = words[2].removeprefix("afcjax."), words[3:]
    if module in ("sweep", "ilc"):
        from .files import sweepfile

        spec = sweepfile.load(args[0], kind="ilc" if module == "ilc" else "sweep")
        if module == "ilc":
            from . import ilc

            return ilc.redraw(spec, _out(pngs))
        from . import sweep

        return sweep.redraw(spec, _out(pngs))
    if module == "tune":
        from . import tune
        from .files import tunefile

        return tune.redraw(tunefile.load(args[0]), _out(pngs), simulate_missing=False)
    if module in ("compare", "paper", "ride_report", "envelope", "front_study", "linear"):
        import importlib

        name = {"envelope": ".reports.envelope_report", "linear": ".reports.linear_report"}.get(module, f".{module}")
        return importlib.import_module(name, __package__).redraw(_out(pngs))
    raise ValueError(f"no redraw for {command!r}")


def main(argv=None) -> int:
    ap = cli.parser(prog="afcjax figures", description=cli.summary(__doc__),
                    epilog="Each command also redraws its own figures: add --redraw to it.",
                    quiet="only errors and the total")
    ap.add_argument("--root", type=Path, default=ROOT, help="where the committed figures are (default results)")
    ap.add_argument("--only", metavar="TEXT", help="only the commands that contain TEXT (for example ride)")
    ap.add_argument("--list", action="store_true", help="print each command and its figures, draw nothing")
    a = cli.parse(ap, argv)
    todo = plan(committed_pngs(a.root))
    if not todo:
        print(f"error: no figures under {a.root}/: run this in the checkout, or pass --root", file=sys.stderr)
        return 2
    unstamped = todo.pop(None, [])
    if a.only:
        every, todo = sorted(todo), {c: p for c, p in todo.items() if a.only in c}
        if not todo:
            print(f"error: --only {a.only!r} matches no command; the commands are:\n  " + "\n  ".join(every),
                  file=sys.stderr)
            return 2
    if a.list:
        for command, pngs in todo.items():
            print(f"{command}: {len(pngs)} figure(s) in {_out(pngs)}/")
        return 0
    say = (lambda *_: None) if a.quiet else (lambda m: print(m, flush=True))
    t0, drawn, failed = time.perf_counter(), 0, []
    for command, pngs in todo.items():
        t = time.perf_counter()
        try:
            written = redraw(command, pngs)
        except (io.MissingData, io.FileError, ValueError) as e:
            failed.append(command)
            print(f"error: {command}: {e}", file=sys.stderr)
            continue
        drawn += len(written)
        left = sorted(set(map(str, pngs)) - set(map(str, written)))
        say(f"{command}: {len(written)} figure(s) in {time.perf_counter() - t:.1f} s"
            + (f"; not redrawn: {', '.join(left)}" if left else ""))
        if left:
            failed.append(command)
    unstamped = [] if a.only else unstamped  # --only: the commands asked for, and nothing else
    for png in unstamped:
        print(f"error: {png} has no stamp: rerun the command that writes it", file=sys.stderr)
    print(f"{drawn} figure(s) from {len(todo)} command(s) in {time.perf_counter() - t0:.0f} s"
          + (f"; {len(failed)} command(s) failed" if failed else ""))
    return 1 if failed or unstamped else 0


if __name__ == "__main__":
    cli.run(main)
