"""A large sweep through the sweep machinery: wall time, scenarios/s, peak RSS.

AFC (filtered loop, ILC) over a payload x constant-force x Kp grid with about N scenarios,
written to a temporary folder (or --out) exactly as `python -m afcjax.sweep` would.

    python benchmarks/scale.py [--n 100000] [--out DIR] [--dtype float32]

float32 runs at rtol 1e-5 / atol 1e-7 (the loosest the test suite checks it at, ~1e-7 m in z_s);
float64, the default, at the sweep defaults rtol 1e-6 / atol 1e-9.
"""
from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import yaml


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--dtype", choices=("float64", "float32"), default="float64")
    a = ap.parse_args()
    side = max(1, round((a.n / 10) ** 0.5))
    spec_d = {"name": "scale", "controllers": ["afc"], "metrics": ["e_max_after_2s"],  # default chunk per device kind
              "axes": {"vehicle.payload": {"linspace": [0, 500, side]},
                       "disturbance.constant.force": {"linspace": [0, 5000, side]},
                       "gains.kp": {"linspace": [0.2, 0.4, 10]}}}
    if a.dtype == "float32":
        spec_d.update(model={"dtype": "float32"}, base={"solver": {"rtol": 1e-5, "atol": 1e-7}})
    from afcjax import sweep
    from afcjax.files import sweepfile

    with tempfile.TemporaryDirectory() as tmp:
        out = a.out or Path(tmp) / "out"
        f = Path(tmp) / "scale.yaml"
        f.write_text(yaml.safe_dump(spec_d))
        spec = sweepfile.load(f)
        t0 = time.perf_counter()
        ran = sweep.run(spec, out, overwrite=True, quiet=a.quiet, load=False)  # the table is never read back
        wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"scenarios={ran.rows} wall_s={wall:.1f} scenarios_per_s={ran.rows / wall:.0f} peak_rss_mb={rss:.0f} "
          f"ok={float(ran.summary.share_ok.iloc[0]):.4f} dtype={a.dtype}")


if __name__ == "__main__":
    main()
