"""Derivative-free baseline for the tuner: scipy Nelder-Mead on the same objective, same bounds.

Prints the objective reached against the number of scenario simulations for both
afcjax's gradient tuner (adam, forward mode) and Nelder-Mead, and writes the comparison to
results/tune-<name>/nelder_mead.csv (the README's tuning table quotes it; a test checks that).

    python benchmarks/tune_baseline.py sweeps/tune_pd.yaml --maxfev 120
    python benchmarks/tune_baseline.py sweeps/tune_afc.yaml --maxfev 150
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from afcjax import tune
from afcjax.files import tunefile


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--maxfev", type=int, default=120, help="objective evaluations for Nelder-Mead")
    ap.add_argument("--out", help="folder for nelder_mead.csv (default results/tune-<name>)")
    a = ap.parse_args()
    spec = tunefile.load(a.file)
    hist, gains, info = tune.optimise(spec, quiet=True)
    f, names, n = info["f"], info["names"], info["scenarios"]
    prim = lambda z: f(z)[0]  # f is jitted (afcjax's compiler options go on the outermost jit)
    x0 = np.log([spec.tune[g][0] for g in names])
    bounds = [(np.log(spec.tune[g][1]), np.log(spec.tune[g][2])) for g in names]
    trace = []
    t0 = time.perf_counter()

    def obj(x):
        v = float(prim(x))
        trace.append(v)
        return v

    res = minimize(obj, x0, method="Nelder-Mead", bounds=bounds, options={"maxfev": a.maxfev, "xatol": 1e-6,
                                                                          "fatol": 1e-9})
    nm_time = time.perf_counter() - t0
    best = np.minimum.accumulate(trace)
    print(f"{spec.name}: batch of {n} scenarios; objective at the paper's gains {hist.objective.iloc[0]:.6g}")
    print(f"gradient (adam, forward mode, {info['tangents']} tangents): {hist.objective.min():.6g} after "
          f"{len(hist)} evaluations = {len(hist) * n} simulations, {hist.time_s.iloc[-1]:.1f} s")
    print(f"Nelder-Mead: {res.fun:.6g} after {len(trace)} evaluations = {len(trace) * n} simulations, {nm_time:.1f} s")
    rows = [dict(method="adam", evaluations=len(hist), simulations=len(hist) * n, tangents=info["tangents"],
                 best_objective=hist.objective.min(), paper_objective=hist.objective.iloc[0])]
    for k in (len(hist), 2 * len(hist), len(trace)):
        if k <= len(trace):
            print(f"  Nelder-Mead best after {k} evaluations ({k * n} simulations): {best[k - 1]:.6g}")
            rows.append(dict(method="nelder-mead", evaluations=k, simulations=k * n, tangents=0,
                             best_objective=best[k - 1], paper_objective=hist.objective.iloc[0]))
    out = Path(a.out or f"results/tune-{spec.name}") / "nelder_mead.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).drop_duplicates().to_csv(out, index=False, float_format="%.6g")
    print(f"-> {out}")
    print("NM gains: " + ", ".join(f"{g}={np.exp(v):.5g}" for g, v in zip(names, res.x)))
    print("adam gains: " + ", ".join(f"{g}={v:.5g}" for g, v in gains.items()))


if __name__ == "__main__":
    main()
