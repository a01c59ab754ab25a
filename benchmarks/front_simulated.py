"""Cost of a simulated trade-off front (docs/MODEL.md 9.4): hook's comfort / road-holding front on a
class C road at 20 m/s over 16 seeds x 3 payloads (48 lanes, 8 s, ride window from 2 s), tuned
through the integrator, against the integrator alone on the same scenarios, measured in one run.

Rows:
  simulate      core.simulate of one block's scenarios (16 problems x 48 lanes = 768), warm: the plain
                integrator, the peer every other row is a ratio to
  value         the front's objective for a block of 16 problems (one vmapped solve), warm
  value + grad  the same with its forward-mode gradient (one tangent per tuned parameter), warm
  compile       lowering and compiling the solve of one block (S L-BFGS steps of 16 vmapped problems)
  block         that compiled solve, called once: what each block of a front costs
  front         the anchors (2 objectives x 8 starts) and W weight vectors, S L-BFGS steps each,
                first solve (compile included) and second solve (programs reused)

    python benchmarks/front_simulated.py [--seeds 16] [--t-end 8] [--weights 8] [--steps 10] [--reps 3]
                                         [--no-block] [--no-front]
"""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import afcjax  # noqa: F401  (sets up the CPU devices)
from afcjax.simulation import core
from afcjax.analysis import front as Fr
from afcjax.reports import front_report
from afcjax.files import tunefile

FILE = """\
name: front_sim_hook
controller: hook
tune:
  kp: {init: 0.3, bounds: [0, 3]}
  c_sky: {init: 2500, bounds: [10, 100000]}
  c_gnd: {init: 0, bounds: [-2500, 2500]}
model: {road: iso8608, t_end: {t_end}}
base:
  disturbance:
    constant: {on: 0}
    harmonic: {on: 0}
    road: {class: C, speed: 20, onset: 1, fade: 1}
  tyre: {unilateral: 1}
batch:
  axes:
    vehicle.payload: [0, 150, 300]
    disturbance.road.seed: {linspace: [0, {last_seed}, {seeds}]}
front:
  objectives: [aw, ride_tyre_load_rms]
  limits: {ride_travel_rms: 0.0104, fa_rms: 3300}
  weights: {weights}
optimizer: {name: lbfgs, steps: {steps}}
"""


def timed(fn, reps):
    """The median wall time of fn() over reps calls, after one warm-up call."""
    jax.block_until_ready(fn())
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        walls.append(time.perf_counter() - t0)
    return float(np.median(walls))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", type=int, default=8)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--t-end", type=float, default=8.0)
    ap.add_argument("--no-block", action="store_true", help="leave out the compile and block rows")
    ap.add_argument("--no-front", action="store_true", help="leave out the front row")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "front_sim_hook.yaml"
        path.write_text(FILE.replace("{weights}", str(a.weights)).replace("{steps}", str(a.steps))
                        .replace("{t_end}", f"{a.t_end:g}").replace("{seeds}", str(a.seeds))
                        .replace("{last_seed}", str(a.seeds - 1)))
        spec = tunefile.load(path)
    static, batch = front_report.lanes(spec)
    s, knobs = spec.front["settings"], spec.front["knobs"]
    fr = Fr.Front(static, batch, knobs, s)
    lanes, k = batch.vehicle.ms0.shape[0], fr.bucket
    scenarios = k * lanes
    U = jnp.asarray(np.random.default_rng(0).uniform(0.2, 0.8, (k, len(knobs))))

    # the plain integrator on the same k x lanes scenarios (the rows of U tiled over the lanes)
    big = jax.tree_util.tree_map(lambda x: jnp.tile(jnp.asarray(x), k), batch)
    for i, kn in enumerate(knobs):
        big = Fr.P.set_path(big, kn.path, jnp.repeat(kn.from_unit(U[:, i]), lanes))
    solve = core.compiled(static)
    t_sim = timed(lambda: solve(big).metrics["aw"], a.reps)

    J = Fr.objective(fr.values, s)
    w, ideal, nadir = jnp.full((k, 2), 0.5), jnp.zeros((k, 2)), jnp.ones((k, 2))
    anchor, cap = jnp.zeros(k, bool), jnp.full((k, 2), jnp.inf)
    value = core.jit(jax.vmap(lambda *q: J(*q)[0]))
    grad = core.jit(jax.vmap(jax.jacfwd(lambda *q: J(*q)[0])))
    t_val = timed(lambda: value(U, w, ideal, nadir, anchor, cap), a.reps)
    t_grad = timed(lambda: grad(U, w, ideal, nadir, anchor, cap), a.reps)
    print(f"hook, {len(knobs)} tuned parameters, {lanes} lanes x {k} problems = {scenarios} scenarios of "
          f"{static.t_end:g} s (measured {time.strftime('%Y-%m-%d')}, {jax.device_count()} CPU device(s))")
    print(f"  simulate      {scenarios / t_sim:8.1f} scenarios/s  ({t_sim:6.2f} s)  1.00x")
    print(f"  value         {scenarios / t_val:8.1f} scenarios/s  ({t_val:6.2f} s)  {t_val / t_sim:.2f}x simulate")
    print(f"  value + grad  {scenarios / t_grad:8.1f} scenario-gradients/s  ({t_grad:6.2f} s)  "
          f"{t_grad / t_sim:.2f}x simulate, {t_grad / t_val:.2f}x value", flush=True)
    if not a.no_block:  # the solve's compile and one call, apart (the front row has both in its first solve)
        t0 = time.perf_counter()
        solve_block = fr.run.lower(U, w, ideal, nadir, anchor, cap).compile()
        t_compile = time.perf_counter() - t0
        print(f"  compile       {t_compile:8.1f} s for the solve of a block ({k} problems, {s.steps} L-BFGS steps)",
              flush=True)
        t0 = time.perf_counter()
        jax.block_until_ready(solve_block(U, w, ideal, nadir, anchor, cap))
        t_block = time.perf_counter() - t0
        print(f"  block         {t_block:8.1f} s a call = {t_block / s.steps:6.1f} s per L-BFGS step of {k} problems "
              f"({t_block / s.steps / t_grad:.2f}x value + grad); a front of 2 blocks "
              f"(16 anchor runs, up to 16 weights, exchange off) about {2 * t_block:.0f} s after the compile",
              flush=True)
    if a.no_front:
        return

    W = Fr.weight_vectors(2, a.weights)
    fr.settings = dataclasses.replace(fr.settings, exchanges=0)  # one solve of every problem (host-side: no recompile)
    t0 = time.perf_counter()
    _, f, _, _ = fr.anchors_and_front(W)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, f, _, _ = fr.anchors_and_front(W)
    second = time.perf_counter() - t0
    problems = 2 * Fr.SIM_STARTS + len(W)
    print(f"  front         {len(W)} weights + {2 * Fr.SIM_STARTS} anchor runs, {s.steps} L-BFGS steps: first solve "
          f"{first:6.1f} s (compile included), second {second:6.1f} s = {second / problems:5.1f} s per problem; "
          f"{int(f['converged'].sum())}/{len(W)} converged, {int(np.sum(f['ok']))}/{len(W)} with every lane ok")


if __name__ == "__main__":
    main()
