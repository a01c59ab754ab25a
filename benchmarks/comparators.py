"""Cost per step of every controller on the paper's scenario, measured side by side.

PD, PID, LQI, AFC (filtered, ILC), AFC around PID, and AFC with accelerometer noise: scenarios/s,
mean steps, and the cost of one step of one lane (wall / (lanes x the batch's slowest lane's
steps): a batch runs until its slowest lane is done). One device, float64, rtol 1e-6.

    python benchmarks/comparators.py [--n 1024] [--reps 3]
"""
from __future__ import annotations

import argparse
import os
import time


CASES = {  # label -> (Static keywords, overrides)
    "pd": (dict(controller="pd"), {}),
    "pid": (dict(controller="pid"), {}),
    "lqi": (dict(controller="lqi"), {}),
    "afc": (dict(controller="afc"), {}),
    "afc+pid": (dict(controller="afc", outer="pid"), {}),
    "afc, accel noise 0.5 m/s^2 @ 50 Hz": (dict(controller="afc"), {"sensors.accel_noise": 0.5}),
    "afc, accel noise 0.5 m/s^2 @ 20 Hz": (dict(controller="afc"), {"sensors.accel_noise": 0.5,
                                                                    "sensors.bandwidth": 20.0}),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args(argv)
    os.environ.setdefault("XLA_FLAGS", "--xla_force_host_platform_device_count=1")
    import jax
    import numpy as np

    from afcjax.simulation import core
    from afcjax.physics import params as P

    payload = np.random.default_rng(0).uniform(0.0, 300.0, args.n)
    print(f"{'controller':38s} {'scen/s':>8s} {'mean steps':>11s} {'max steps':>10s} {'ns/step/lane':>13s} {'compile s':>10s}")
    for label, (kw, over) in CASES.items():
        static = P.Static(**kw)
        p, _ = core.batch_params({"vehicle.payload": payload, **over})
        static = core.finalize_static(static, p)
        fn = core.compiled(static)
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(p))
        compile_s = time.perf_counter() - t0
        walls = []
        for _ in range(args.reps):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(p))
            walls.append(time.perf_counter() - t0)
        wall = float(np.median(walls))
        steps = np.asarray(out.steps) + np.asarray(out.rejected)
        per = wall / (args.n * steps.max()) * 1e9
        print(f"{label:38s} {args.n / wall:8.0f} {steps.mean():11.0f} {steps.max():10.0f} {per:13.1f} {compile_s:10.1f}",
              flush=True)


if __name__ == "__main__":
    main()
