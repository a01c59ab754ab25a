"""Wall time of spectral trade-off fronts (docs/MODEL.md 9.4): the shipped study files with a
given number of weight vectors, and a scipy peer that solves the same problems one at a time.

Rows, per front file:
  first solve     anchors (2 objectives x 16 starts) + the front's problems, compile included
  second solve    the same on the same Front (programs reused): the cost of a new weight set
  per problem     second solve / (anchor runs + front problems), the exchange off (one solve each)
  scipy peer      scipy.optimize.minimize (L-BFGS-B, bounds) on the same objective, jitted value and
                  gradient, one problem at a time, for the first 8 front problems; its J against afcjax's

    python benchmarks/front.py [--weights 64] [--files sweeps/front_pd.yaml ...]
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax.analysis import front as Fr
from afcjax.reports import front_report
from afcjax.files import tunefile


def bench(path, weights):
    spec = tunefile.load(path)
    static, batch = front_report.lanes(spec)
    # exchange off: the cost of one solve of every problem (the exchange and settle add solves)
    s = dataclasses.replace(spec.front["settings"], exchanges=0)
    W = Fr.weight_vectors(len(s.objectives), weights)
    t0 = time.perf_counter()
    fr = Fr.Front(static, batch, spec.front["knobs"], s)
    a, f, ideal, nadir = fr.anchors_and_front(W)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    a, f, ideal, nadir = fr.anchors_and_front(W)
    second = time.perf_counter() - t0
    problems = len(s.objectives) * Fr.STARTS + len(W)
    print(f"{spec.name:16s} {len(W)} weights: first solve {first:6.1f} s, second {second:6.1f} s, "
          f"{1e3 * second / problems:6.1f} ms per problem ({problems} problems, {s.steps} L-BFGS steps, "
          f"{int(f['converged'].sum())}/{len(W)} converged)", flush=True)
    return fr, W, f, ideal, nadir


def scipy_peer(fr, W, f, ideal, nadir, count=8):
    from scipy.optimize import minimize

    J = Fr.objective(fr.values, fr.settings)
    vg = jax.jit(jax.value_and_grad(lambda u, w: J(u, w, jnp.asarray(ideal), jnp.asarray(nadir), False, jnp.full(len(ideal), jnp.inf))[0]))
    vg(jnp.asarray(f["start"][0]), jnp.asarray(W[0]))  # compile outside the timing
    t0 = time.perf_counter()
    gaps = []
    for i in range(min(count, len(W))):
        fun = lambda u: tuple(np.asarray(x, float) for x in vg(jnp.asarray(u), jnp.asarray(W[i])))
        r = minimize(fun, f["start"][i], jac=True, method="L-BFGS-B", bounds=[(0, 1)] * len(f["start"][i]))
        gaps.append(r.fun - f["J"][i])
    wall = time.perf_counter() - t0
    print(f"{'':16s} scipy L-BFGS-B one problem at a time: {1e3 * wall / len(gaps):6.1f} ms per problem; "
          f"J(scipy) - J(afcjax) from {min(gaps):.2e} to {max(gaps):.2e}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", type=int, default=64)
    ap.add_argument("--files", nargs="+", default=["sweeps/front_pd.yaml", "sweeps/front_hook.yaml",
                                                    "sweeps/front_afc.yaml"])
    a = ap.parse_args()
    for path in a.files:
        scipy_peer(*bench(path, a.weights))


if __name__ == "__main__":
    main()
