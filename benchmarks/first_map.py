"""Time to first map: the README's main command with an empty and with a warm compilation cache.

Runs `python -m afcjax.sweep sweeps/payload.yaml` twice in fresh processes sharing one new cache
directory (AFCJAX_CACHE_DIR), then splits one chunk's first call per controller into tracing,
lowering, XLA compilation (or loading it from the cache) and running, cold and warm.

    python benchmarks/first_map.py [--sweep sweeps/payload.yaml]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SPLIT = r"""
import json, sys, time
from afcjax.simulation import parallel
from afcjax.files import sweepfile
from afcjax.runs.chunks import chunk_params
from afcjax.files.sweepfile import static_for
from afcjax.sweep import chunk_size_for
spec = sweepfile.load(sys.argv[1])
size = chunk_size_for(spec)
out = {}
for ctrl in spec.controllers:
    p = chunk_params(spec, ctrl, spec.columns(0, min(size, spec.n_scenarios())), size)
    fn = parallel.sharded(static_for(spec, ctrl))
    t0 = time.perf_counter(); traced = fn.trace(p)
    t1 = time.perf_counter(); lowered = traced.lower()
    t2 = time.perf_counter(); compiled = lowered.compile()
    t3 = time.perf_counter(); r = compiled(p); r.status.block_until_ready()
    t4 = time.perf_counter()
    out[ctrl.label] = dict(trace=t1 - t0, lower=t2 - t1, compile=t3 - t2, run=t4 - t3)
print(json.dumps(out))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="sweeps/payload.yaml")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="afcjax_first_map_"))
    env = dict(os.environ, AFCJAX_CACHE_DIR=str(tmp / "cache"))
    rows = []
    for label in ("cold (empty cache)", "warm"):
        out = tmp / f"out_{len(rows)}"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "afcjax.sweep", args.sweep, "--out", str(out), "--quiet"], cwd=ROOT,
                       env=env, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        meta = json.loads((out / "run.json").read_text())  # the timing of the run that computed the chunks
        rows.append((label, wall, meta.get("compile_s"), meta.get("wall_time_s")))
    splits = {}
    split_env = dict(env, AFCJAX_CACHE_DIR=str(tmp / "cache_split"))
    for label in ("cold", "warm"):
        r = subprocess.run([sys.executable, "-c", SPLIT, args.sweep], cwd=ROOT, env=split_env, check=True,
                           capture_output=True, text=True)
        splits[label] = json.loads(r.stdout.strip().splitlines()[-1])
    print(f"# {args.sweep}, {time.strftime('%Y-%m-%d')}")
    print("| run | command wall s | compile s per controller (sweep's meta.json) | sweep wall s |")
    print("|---|---|---|---|")
    for label, wall, comp, sweep_wall in rows:
        comp_s = ", ".join(f"{k} {v:.1f}" for k, v in (comp or {}).items())
        print(f"| {label} | {wall:.1f} | {comp_s} | {sweep_wall:.1f} |")
    print()
    print("| cache | controller | trace s | lower s | compile s | first run s |")
    print("|---|---|---|---|---|---|")
    for label, per in splits.items():
        for ctrl, t in per.items():
            print(f"| {label} | {ctrl} | {t['trace']:.2f} | {t['lower']:.2f} | {t['compile']:.2f} | {t['run']:.2f} |")


if __name__ == "__main__":
    main()
