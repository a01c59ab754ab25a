"""Trials per second of `mass: ilc-trial` (docs/MODEL.md 8.6) and what a trial costs, side by side.

One batch of N scenarios (the paper's, payload drawn 0-300 kg), on all local devices, float64:
  sweep       one paper run of `mass: fixed`, metrics only (what `afcjax.sweep` runs)
  recorded    the same run recording e and e' at every save-grid point (what the update reads)
  trial       one trial: the recorded run with M^_j(t) from the spline, plus the update
  update      the update alone (spline on the grid, Q, window, forgetting, clamp)
The spline's cost is trial - recorded - update. Prints the median of --reps timed calls, the
trials per second of J trials through `trials.run`, and this process's peak RSS.

    python benchmarks/ilc_trials.py [--n 1024] [--reps 3] [--trials 5]
"""
from __future__ import annotations

import argparse
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--trials", type=int, default=5)
    args = ap.parse_args(argv)
    import jax
    import numpy as np

    from afcjax.simulation import core, parallel
    from afcjax import ilc
    from afcjax.physics import learning, params as P
    from afcjax.analysis import trials as T

    payload = np.random.default_rng(0).uniform(0.0, 300.0, args.n)
    p, _ = core.batch_params({"vehicle.payload": payload})
    fixed = core.finalize_static(P.Static("afc", mass="fixed"), p)
    learning_static = core.finalize_static(P.Static("afc", mass="ilc-trial"), p)
    trial = T.trial_static(learning_static)
    k = T.n_knots(trial, 5.0)
    knots = learning.initial_knots(p, k, np.float64)
    stride = trial.n_grid // (k - 1)
    rec_static = T.trial_static(fixed)

    def recorded(p):
        sol = core.solve_one(rec_static, p, observe=T.recorded(rec_static))
        return sol.traj, sol.status

    def update(knots, e, p):
        return learning.update(knots, e, e, p, trial.dt_save, stride)

    e = np.zeros((args.n, trial.n_grid + 1))
    cases = {
        "sweep": (parallel.sharded(fixed), (p,)),
        "recorded": (parallel.over_lanes(recorded), (p,)),
        "trial": (T.compiled(trial), (p, knots)),
        "update": (parallel.over_lanes(update), (knots, e, p)),
    }
    print(f"{args.n} lanes, {parallel.n_devices()} device(s), {jax.devices()[0].platform}; knots every {stride} ms")
    exes, compile_s = {}, {}
    for name, (fn, a) in cases.items():
        t0 = time.perf_counter()
        exes[name] = fn.lower(*a).compile()
        compile_s[name] = time.perf_counter() - t0
        jax.block_until_ready(exes[name](*a))
    walls = {name: [] for name in cases}
    for _ in range(args.reps):  # rounds over the cases, so that the shared VM's drift falls on all alike
        for name, (_, a) in cases.items():
            t0 = time.perf_counter()
            jax.block_until_ready(exes[name](*a))
            walls[name].append(time.perf_counter() - t0)
    times = {name: float(np.median(w)) for name, w in walls.items()}
    print(f"{'case':10s} {'compile s':>10s} {'median s':>9s} {'lanes/s':>9s}   runs (s)")
    for name in cases:
        print(f"{name:10s} {compile_s[name]:10.1f} {times[name]:9.3f} {args.n / times[name]:9.0f}   "
              + ", ".join(f"{w:.2f}" for w in walls[name]))
    spline = times["trial"] - times["recorded"] - times["update"]
    print(f"recording e, e' on the grid: {times['recorded'] / times['sweep'] - 1:+.0%} over the sweep run")
    print(f"spline M^_j(t): {spline:+.3f} s a trial ({spline / times['recorded']:+.0%} of the recorded run); "
          f"update {times['update'] / times['trial']:.0%} of a trial")
    T.warm(learning_static, p, 5.0)  # compiled apart from the timed trials
    t0 = time.perf_counter()
    T.run(learning_static, p, args.trials, 5.0)
    wall = time.perf_counter() - t0
    print(f"trials.run: {args.trials} trials x {args.n} lanes in {wall:.1f} s = {args.trials * args.n / wall:.0f} "
          f"lane-trials/s ({args.trials / wall:.2f} batch trials/s); peak RSS {ilc.peak_rss_mb():.0f} MB")


if __name__ == "__main__":
    main()
