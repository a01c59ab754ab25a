"""Scenarios/s of AFC on a class C random road at 20 m/s next to the paper's bump road, in one run
(docs/MODEL.md 8.1-8.2; the figures go into RESULTS.md and NOTES.md).

Rows, all AFC (filtered loop, ILC), 20 s, rtol 1e-6, atol 1e-9, float64, payload ~ U(0, 300) kg:
  bump            the paper's scenario (throughput.py's workload)
  bump + ride     the same with the ride metrics on (Wk states, windowed quadratures)
  iso8608 C       class C at 20 m/s, ride metrics on (its default), seeds 0..n-1
  iso8608 C, no ride   the road alone, to separate the road's cost from the filter's
Each row is the median of 3 timed runs after a warm-up, on all local devices (a sweep chunk).

    python benchmarks/ride_throughput.py [--n 2048]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax import core, parallel, params as P
from throughput import median_wall, payloads


def measure(static, over, n):
    p, _ = core.batch_params(over)
    static = core.finalize_static(static, p)
    fn = parallel.sharded(static)
    t0 = time.perf_counter()
    exe = fn.lower(p).compile()
    compile_s = time.perf_counter() - t0
    wall, out = median_wall(lambda: exe(p))
    return dict(scen_per_s=n / wall, compile_s=compile_s, steps=float(np.asarray(out.steps).mean()),
                ok=int((np.asarray(out.status) == 0).sum()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2048)
    a = ap.parse_args(argv)
    n = a.n
    base = {"vehicle.payload": payloads(n), "solver.rtol": 1e-6, "solver.atol": 1e-9}
    iso = {**base, "disturbance.road.seed": np.arange(n, dtype=float), "disturbance.road.speed": 20.0}
    rows = {
        "bump": (P.Static("afc"), base),
        "bump + ride": (P.Static("afc", ride=True), base),
        "iso8608 C": (P.Static("afc", road="iso8608"), iso),
        "iso8608 C, no ride": (P.Static("afc", road="iso8608", ride=False), iso),
    }
    res = {k: measure(s, o, n) for k, (s, o) in rows.items()}
    print(f"# AFC, {n} scenarios, {parallel.n_devices()} device(s), {time.strftime('%Y-%m-%d')}")
    print("| workload | scen/s | vs bump | steps mean | compile s | ok |")
    print("|---|---|---|---|---|---|")
    for k, r in res.items():
        print(f"| {k} | {r['scen_per_s']:.0f} | {r['scen_per_s'] / res['bump']['scen_per_s']:.2f} | {r['steps']:.0f} | "
              f"{r['compile_s']:.1f} | {r['ok']}/{n} |")


if __name__ == "__main__":
    main()
