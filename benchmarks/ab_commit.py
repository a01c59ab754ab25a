"""A/B of the working tree's afcjax against a git revision's, in one process.

The revision's package is extracted (git archive) under another name, both are compiled for the
same configuration and batch, and timed runs alternate, so that the shared VM's drift falls on
both alike. Prints the median scenarios/s of each and checks that the results agree. With
--programs it times nothing: it lowers both to StableHLO (no debug info) and says whether the
programs are identical, which proves a refactor changes neither results nor speed.

    python benchmarks/ab_commit.py [--rev 451d5b4] [--n 2048] [--reps 6] [--controller afc --loop filtered]
    python benchmarks/ab_commit.py --programs --road iso8608 --set tyre.unilateral=1 --set stops.gap=0.08
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import io
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load_revision(rev: str, name: str = "afcjax_ab"):
    """Import `rev`'s afcjax package as module `name` (its imports are relative)."""
    tmp = Path(tempfile.mkdtemp(prefix="afcjax_ab_"))
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "afcjax"], check=True, capture_output=True).stdout
    tarfile.open(fileobj=io.BytesIO(data)).extractall(tmp)
    (tmp / "afcjax").rename(tmp / name)
    sys.path.insert(0, str(tmp))
    return importlib.import_module(name)


def part(pkg, name: str):
    """pkg's module `name` wherever its layout keeps it: flat (before 2026-12-22) or in its layer."""
    for where in ("physics", "simulation", None):
        full = ".".join(n for n in (pkg.__name__, where, name) if n)
        if importlib.util.find_spec(full.rpartition(".")[0]) and importlib.util.find_spec(full):
            return importlib.import_module(full)
    raise ModuleNotFoundError(f"{pkg.__name__} has no module {name}")


def over_names(over: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in over.items() if k != "vehicle.payload") or "payloads only"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="HEAD", help="the git revision to compare against (default HEAD)")
    ap.add_argument("--n", type=int, default=2048, help="scenarios per batch")
    ap.add_argument("--reps", type=int, default=6, help="timed runs of each, alternating")
    ap.add_argument("--controller", default="afc")
    ap.add_argument("--loop", default="filtered")
    ap.add_argument("--mass", default="ilc")
    ap.add_argument("--road", default="bump_hole", help="e.g. iso8608 (a class C ride run, ride metrics on)")
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="a parameter for every scenario, e.g. actuator.tau=0.01 (repeatable)")
    ap.add_argument("--programs", action="store_true", help="compare the lowered programs instead of timing")
    args = ap.parse_args(argv)
    os.environ.setdefault("XLA_FLAGS", "--xla_force_host_platform_device_count=1")
    import afcjax as new  # noqa: F401  (sets jax's configuration)
    import jax
    import numpy as np

    old = load_revision(args.rev)
    payload = np.random.default_rng(0).uniform(0.0, 300.0, args.n)
    over = {"vehicle.payload": payload, **{k: float(v) for k, v in (a.split("=", 1) for a in args.set)}}
    runs, texts = {}, {}
    for label, pkg in (("rev " + args.rev, old), ("working tree", new)):
        params, core = part(pkg, "params"), part(pkg, "core")
        static = params.Static(args.controller, args.loop, args.mass, args.road, args.t_end)
        p, _ = core.batch_params(over)
        static = core.finalize_static(static, p)
        fn = core.compiled(static)
        if args.programs:
            texts[label] = fn.lower(p).as_text()
            continue
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(p))
        print(f"{label}: compile + first run {time.perf_counter() - t0:.1f} s", flush=True)
        runs[label] = (fn, p, out)
    if args.programs:
        (a, ta), (b, tb) = texts.items()
        print(f"{args.controller}/{args.loop}/{args.road} {over_names(over)}: " + (
            f"identical programs ({len(ta):,} characters of StableHLO)" if ta == tb else
            f"the programs differ ({len(ta):,} against {len(tb):,} characters)"))
        return 0 if ta == tb else 1
    walls = {k: [] for k in runs}
    for _ in range(args.reps):
        for label, (fn, p, _) in runs.items():
            t0 = time.perf_counter()
            jax.block_until_ready(fn(p))
            walls[label].append(time.perf_counter() - t0)
    (a, (_, _, oa)), (b, (_, _, ob)) = runs.items()
    for label, w in walls.items():
        print(f"{label}: {args.n / np.median(w):.0f} scen/s (median of {args.reps}; runs "
              + ", ".join(f"{args.n / x:.0f}" for x in w) + ")")
    same_steps = bool(np.array_equal(np.asarray(oa.steps), np.asarray(ob.steps)))
    rel = {k: float(np.nanmax(np.abs(np.asarray(oa.metrics[k]) - np.asarray(ob.metrics[k]))
                              / np.maximum(np.abs(np.asarray(oa.metrics[k])), 1e-300), initial=0.0))
           for k in oa.metrics if k in ob.metrics}
    moved = {k: v for k, v in rel.items() if v > 1e-12}
    print(f"same steps: {same_steps}; metrics that differ by more than 1e-12 relative: "
          + (", ".join(f"{k} {v:.3g}" for k, v in moved.items()) or "none"))
    print(f"ratio working tree / rev: {np.median(walls[a]) / np.median(walls[b]):.3f}")


if __name__ == "__main__":
    sys.exit(main())
