"""How many sinusoids the iso8608 road needs: AFC's and passive's ride metrics against the
number of lines per octave band (docs/MODEL.md section 8.1; the table goes into NOTES.md).

Each M runs the same seeds on a class C road; the reference is the largest M. The mean over
seeds converges from the first M (the line amplitudes are unbiased over the jitter); what M
buys is a smaller seed-to-seed spread, the error of a single realisation.

    python benchmarks/road_convergence.py [--seeds 32] [--speed 20] [--t-end 36]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax import simulate


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=32)
    ap.add_argument("--speed", type=float, default=20.0)
    ap.add_argument("--t-end", type=float, default=36.0)
    ap.add_argument("--lines", type=int, nargs="+", default=[4, 8, 16, 32, 64, 128])
    a = ap.parse_args(argv)
    over = {"disturbance.road.seed": np.arange(a.seeds), "disturbance.road.speed": a.speed,
            "disturbance.harmonic.on": 0, "tyre.unilateral": 0}
    rows = {}
    for ctrl in ("passive", "afc"):
        for m in a.lines:
            t0 = time.perf_counter()
            r = simulate(ctrl, road="iso8608", t_end=a.t_end, road_lines=m, overrides=over).metrics
            dt = time.perf_counter() - t0
            rows[ctrl, m] = (r, dt)
    ref_m = max(a.lines)
    print(f"# class C, {a.speed:g} m/s, window {a.t_end - 6:g} s, {a.seeds} seeds; reference M = {ref_m} lines/band")
    print("| controller | lines per band (N = 8 M) | metric | mean over seeds | mean vs reference | seed spread (std/mean) | steps | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for (ctrl, m), (r, dt) in rows.items():
        ref = rows[ctrl, ref_m][0]
        for k in ("ride_tyre_load_rms", "aw"):
            mean, sd = r[k].mean(), r[k].std()
            print(f"| {ctrl} | {m} ({8 * m}) | {k} | {mean:.4f} | {mean / ref[k].mean() - 1:+.2%} | {sd / mean:.1%} | "
                  f"{r.steps.mean():.0f} | {dt:.1f} |")


if __name__ == "__main__":
    main()
