"""Peak memory of a sweep against its row count: a linear-only sweep (PD's eigenvalues, no time
integration: only linear metrics are asked) of 10^5, 10^6, ... rows, run by the CLI in a fresh process per size, locally and on
a local Dask cluster. The heatmap grid is fixed (50 x 50 cells); the rows grow along a third axis
(vehicle.c) that the maps reduce over, so a flat peak RSS means assembly, summaries (exact
medians), cells and maps are bounded by the chunk, not by the sweep.

    python benchmarks/streaming.py --rows 1e5 1e6 [--dask 2] [--keep]

Prints one line per run (wall s, rows/s, peak RSS of the process and of its children) and, per
backend, the RSS slope in bytes per row, and the wall time extrapolated to 10^8 rows.
"""
from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GRID = 50  # cells per map axis


def sweep_file(rows: int, folder: Path) -> Path:
    third = max(1, round(rows / GRID**2))
    f = folder / f"stream_{rows}.yaml"
    f.write_text(f"""name: stream_{rows}
controllers: [pd]
axes:
  vehicle.payload: {{linspace: [0, 500, {GRID}]}}
  vehicle.ks: {{linspace: [15000, 30000, {GRID}]}}
  vehicle.c: {{linspace: [500, 4000, {third}]}}
metrics: [growth_rate, min_damping]
plot: {{x: vehicle.payload, y: vehicle.ks, reduce: max}}
chunk_size: 8192
""")
    return f


def child(argv):
    """Run the CLI in this process; print its wall time and peak RSS as JSON."""
    from afcjax import sweep

    t0 = time.perf_counter()
    rc = sweep.main(argv)
    wall = time.perf_counter() - t0
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    print(json.dumps({"rc": rc, "wall_s": wall, "rss": own, "children_rss": kids}))
    sys.exit(rc)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=float, nargs="+", default=[1e5, 1e6])
    ap.add_argument("--dask", type=int, default=0, help="also run each size on a local Dask cluster of N workers")
    ap.add_argument("--keep", action="store_true", help="keep the output folders (in a temporary folder)")
    ap.add_argument("--child", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child is not None:
        return child(a.child)
    tmp = Path(tempfile.mkdtemp(prefix="afcjax-stream-"))
    runs = []
    try:
        for backend in ["local"] + (["dask"] if a.dask else []):
            for rows in (int(r) for r in a.rows):
                f, out = sweep_file(rows, tmp), tmp / f"out_{backend}_{rows}"
                argv = [str(f), "--out", str(out), "-q", "--force"] + (["--dask", str(a.dask)] if backend == "dask" else [])
                r = subprocess.run([sys.executable, __file__, "--child", *argv], capture_output=True, text=True)
                if r.returncode:
                    sys.exit(f"{backend} {rows}: {r.stderr[-2000:]}")
                res = json.loads(r.stdout.strip().splitlines()[-1])
                n = json.loads((out / "meta.json").read_text())["rows"]
                runs.append((backend, n, res))
                print(f"{backend:5s} rows={n:>10,d} wall={res['wall_s']:8.1f} s  rows/s={n / res['wall_s']:8.0f}  "
                      f"peak RSS={res['rss'] / 2**20:7.0f} MB  children={res['children_rss'] / 2**20:7.0f} MB", flush=True)
                if not a.keep:
                    shutil.rmtree(out)
        for backend in sorted({b for b, _, _ in runs}):
            pts = [(n, r) for b, n, r in runs if b == backend]
            if len(pts) >= 2:
                (n0, r0), (n1, r1) = pts[0], pts[-1]
                slope = (r1["rss"] - r0["rss"]) / (n1 - n0)
                rate = (r1["wall_s"] - r0["wall_s"]) / (n1 - n0)
                print(f"{backend}: peak RSS slope {slope:.2f} bytes/row between {n0:,d} and {n1:,d} rows; "
                      f"10^8 rows extrapolated at the marginal {1 / rate:.0f} rows/s: {r1['wall_s'] + rate * (1e8 - n1):.0f} s")
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
