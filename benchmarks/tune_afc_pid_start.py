"""Why AFC around PID tunes to a worse objective than AFC around PD: the start, not the law.

Tunes sweeps/tune_afc.yaml and sweeps/tune_afc_pid.yaml as shipped (Adam, 30 steps), then both with
L-BFGS to convergence, then AFC+PID with L-BFGS from K_i = 0.01 (bounds [0.001, 20]) instead of the
file's 0.5. Prints each run's objective, steps, final gradient norm and gains, with K_a K_p and
K_a K_d (the products that act). Nothing is written.

    python benchmarks/tune_afc_pid_start.py [--steps 60]
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml

from afcjax import tune
from afcjax.files import tunefile

ROOT = Path(__file__).resolve().parent.parent


def variant(name, folder, optimizer=None, ki=None):
    d = yaml.safe_load((ROOT / "sweeps" / f"tune_{name}.yaml").read_text())
    if optimizer:
        d["optimizer"] = optimizer
    if ki:
        d["tune"]["ki"] = ki
    f = Path(folder) / f"{name}.yaml"
    f.write_text(yaml.safe_dump(d))
    return tunefile.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=60, help="L-BFGS steps at most")
    a = ap.parse_args()
    lbfgs = {"name": "lbfgs", "steps": a.steps, "tol": 1e-7}
    runs = [("afc, shipped (adam)", "afc", None, None), ("afc+pid, shipped (adam)", "afc_pid", None, None),
            ("afc, lbfgs", "afc", lbfgs, None), ("afc+pid, lbfgs", "afc_pid", lbfgs, None),
            ("afc+pid, lbfgs from ki 0.01", "afc_pid", lbfgs, {"init": 0.01, "bounds": [0.001, 20]})]
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, opt, ki in runs:
            spec = variant(name, tmp, opt, ki)
            hist, gains, info = tune.optimise(spec, quiet=True)
            last = hist.iloc[-1]
            g = {k: float(v) for k, v in gains.items()}
            print(f"{label:30s} objective {hist.objective.iloc[0]:.4f} -> {hist.objective.min():.4f} in {len(hist) - 1} "
                  f"steps, grad norm {last.grad_norm:.2g}; " + ", ".join(f"{k} {v:.4g}" for k, v in g.items())
                  + f"; ka*kp {g['ka'] * g['kp']:.0f}, ka*kd {g['ka'] * g['kd']:.0f}", flush=True)


if __name__ == "__main__":
    main()
