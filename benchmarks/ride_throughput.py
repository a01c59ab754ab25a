"""Scenarios/s of AFC on a class C random road next to the paper's bump road, in interleaved rounds
(docs/MODEL.md 8.1-8.2; the figures go into NOTES.md).

Rows, all AFC (filtered loop, ILC), 20 s, rtol 1e-6, atol 1e-9, float64, payload ~ U(0, 300) kg:
  bump                  the paper's scenario (throughput.py's workload)
  bump + ride           the same with the ride metrics on (Wk states, windowed quadratures)
  C, 8 seeds            class C, ride metrics on: 8 seeds across the lanes, speeds 10-30 m/s (the
                        shipped ride sweeps' shape): the tabulated road (roads.iso_table)
  C, 8 seeds, line sum  the same forced to sum its 128 lines at every call (Branches.road_table=())
  C, seed per lane      one seed per lane at 20 m/s: too many roads to tabulate, the line sum
The line-sum rows run --n-slow lanes (they are 10-30x slower). Each row is compiled once and
warmed; then every round times each row once (A B C D E A B C D E ...), so a slow minute of this
shared VM hits all rows alike. Ratios are taken within each round and reported as the median over
rounds with their range.

    python benchmarks/ride_throughput.py [--n 1024] [--n-slow 256] [--rounds 5]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax.simulation import core, parallel
from afcjax.physics import params as P
from throughput import payloads

SOLVER = {"solver.rtol": 1e-6, "solver.atol": 1e-9}


def workloads(n, n_slow):
    def bump(k):
        return {"vehicle.payload": payloads(k), **SOLVER}

    def iso(k, seeds, speed):
        return {**bump(k), "disturbance.road.seed": seeds, "disturbance.road.speed": speed}

    speeds = lambda k: np.repeat(np.linspace(10.0, 30.0, -(-k // 8)), 8)[:k]
    eight = lambda k: np.arange(k) % 8.0
    line_sum = dict(road_table=())
    return {
        "bump": (P.Static("afc"), bump(n), {}),
        "bump + ride": (P.Static("afc", ride=True), bump(n), {}),
        "C, 8 seeds": (P.Static("afc", road="iso8608"), iso(n, eight(n), speeds(n)), {}),
        "C, 8 seeds, line sum": (P.Static("afc", road="iso8608"), iso(n_slow, eight(n_slow), speeds(n_slow)), line_sum),
        "C, seed per lane": (P.Static("afc", road="iso8608"), iso(n_slow, np.arange(n_slow, dtype=float), 20.0), {}),
    }


def compile_row(static, over, forced):
    p, n = core.batch_params(over)
    static = core.finalize_static(static, p).with_branches(**forced)
    t0 = time.perf_counter()
    exe = parallel.sharded(static).lower(p).compile()
    compile_s = time.perf_counter() - t0
    out = exe(p)  # warm-up
    table = static.branches.road_table if static.branches.road_table else "line sum" if static.road == "iso8608" else "-"
    return dict(run=lambda: exe(p), n=n, compile_s=compile_s, table=table,
                steps=float(np.asarray(out.steps).mean()), ok=int((np.asarray(out.status) == 0).sum()))


def timed(run) -> float:
    t0 = time.perf_counter()
    np.asarray(run().steps)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024, help="lanes of the bump and tabulated rows")
    ap.add_argument("--n-slow", type=int, default=256, help="lanes of the line-sum rows")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    rows = {k: compile_row(*w) for k, w in workloads(a.n, a.n_slow).items()}
    rate = {k: [] for k in rows}
    for r in range(a.rounds):
        for k, row in rows.items():
            rate[k].append(row["n"] / timed(row["run"]))
        print(f"# round {r + 1}/{a.rounds}: " + ", ".join(f"{k} {v[-1]:.0f}" for k, v in rate.items()), flush=True)
    rate = {k: np.array(v) for k, v in rate.items()}
    ref = rate["bump + ride"]
    print(f"\n# AFC, {parallel.n_devices()} device(s), {a.rounds} interleaved rounds, {time.strftime('%Y-%m-%d %H:%M')}")
    print("| workload | lanes | table (keys, cells) | scen/s median (range) | vs bump + ride, median (range) "
          "| steps mean | compile s | ok |")
    print("|---|---|---|---|---|---|---|---|")
    for k, row in rows.items():
        ratio = rate[k] / ref
        print(f"| {k} | {row['n']} | {row['table']} | {np.median(rate[k]):.0f} ({rate[k].min():.0f}-{rate[k].max():.0f}) | "
              f"{np.median(ratio):.3f} ({ratio.min():.3f}-{ratio.max():.3f}) | {row['steps']:.0f} | "
              f"{row['compile_s']:.1f} | {row['ok']}/{row['n']} |")
    gain = rate["C, 8 seeds"] / rate["C, 8 seeds, line sum"]
    print(f"\ntable / line sum, 8 seeds: median {np.median(gain):.1f}x ({gain.min():.1f}-{gain.max():.1f})")


if __name__ == "__main__":
    main()
