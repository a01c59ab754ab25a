"""afcjax vs numba vs diffrax vs scipy on the same batch: scenarios/s, compile, steps, accuracy, peak RSS.

Workload: the paper's AFC scenario (filtered loop, ILC), payload ~ U(0, 300) kg (seed 0),
20 s, rtol 1e-6, atol 1e-9, float64. Each solver runs in its own process (so peak RSS is
its own); afcjax, numba and diffrax report the median of 3 timed runs after a warm-up, in --rounds
interleaved rounds (A B C A B C ...: the rate is the median over rounds, each ratio the median of the
rounds' ratios, with their range), the scipy loop one pass; accuracy (first round) is max |z_s - ref|
on a 10 ms grid against scipy DOP853 at rtol 1e-11.
Rows:
  afcjax          a sweep chunk: the metrics, with extremes on the 1 ms grid from the dense output
  numba           benchmarks/numba_peer.py: the same outputs from a scalar loop per scenario, prange
  diffrax         Dopri5 saving only t_end: the lower bound of diffrax's cost
  diffrax_dense   Dopri5 with the same outputs: afcjax's extremes saved on the 1 ms grid (SaveAt fn,
                  f evaluated there for z_s''), the quadratures from t_end, chunked to fit memory
  scipy           solve_ivp(RK45) on an independent numpy model, a Python loop

    python benchmarks/throughput.py [--rounds 5] [--n 2048] [--n-scipy 20] [--n-acc 6] [--dense-chunk 256]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))  # the independent numpy model (tests/reference.py)
RTOL, ATOL, T_END = 1e-6, 1e-9, 20.0
T_ACC = np.round(np.arange(0, T_END + 1e-9, 0.01), 10)


def payloads(n, seed=0):
    return np.random.default_rng(seed).uniform(0.0, 300.0, n)


def median_wall(fn, reps=3):
    """Median wall time of `reps` timed runs after one warm-up (this shared VM drifts ~20%)."""
    import jax

    jax.block_until_ready(fn())
    walls, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        walls.append(time.perf_counter() - t0)
    return float(np.median(walls)), out


def rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def reference(m):
    import reference as ref

    return ref.solve("afc", "filtered", "ilc", t_eval=T_ACC, rtol=1e-11, atol=1e-13, payload=m)


def run_afcjax(n, n_acc):
    import jax

    import afcjax
    from afcjax.simulation import core, parallel
    from afcjax.physics import params as P

    base = {"vehicle.payload": payloads(n), "solver.rtol": RTOL, "solver.atol": ATOL}
    p, _ = core.batch_params(base)
    static = core.finalize_static(P.Static("afc", "filtered", "ilc"), p)
    fn = parallel.sharded(static)  # a sweep chunk as one program (a sweep runs it in segments: NOTES.md)
    t0 = time.perf_counter()
    exe = fn.lower(p).compile()
    compile_s = time.perf_counter() - t0
    wall, out = median_wall(lambda: exe(p))
    steps = np.asarray(out.steps)
    err = float("nan")  # measured in the first round only (--rounds)
    if n_acc:
        r = afcjax.simulate("afc", overrides={**base, "vehicle.payload": payloads(n)[:n_acc]}, trajectory_dt=0.01)
        err = max(np.max(np.abs(r.traj["zs"][i] - reference(m))) for i, m in enumerate(payloads(n)[:n_acc]))
    return dict(solver="afcjax", scen_per_s=n / wall, compile_s=compile_s, steps_mean=steps.mean(),
                steps_max=int(steps.max()), max_err=err, devices=parallel.n_devices(), n=n,
                ok=int((np.asarray(out.status) == 0).sum()),
                e_max_after_2s_mean=float(np.mean(np.asarray(out.metrics["e_max_after_2s"]))))


def _diffrax_solver():
    """(solve1(m, saveat), the model's static, base params): afcjax's vector field under diffrax's
    Dopri5 + PIDController with the same error norm and breakpoints."""
    import diffrax
    import jax.numpy as jnp

    import afcjax  # noqa: F401  (x64, one CPU device per core)
    from afcjax.physics import model, params as P
    from afcjax.physics.roads import breakpoints

    static = P.Static("afc", "filtered", "ilc")
    f = model.vector_field(static)
    p1 = P.Params()
    jumps = np.unique(np.asarray(breakpoints(static.road, p1.disturbance, T_END)))
    jumps = jnp.asarray(jumps[(jumps > 0) & (jumps < T_END)])
    mask = jnp.asarray(model.ERROR_MASK)

    def norm(x):  # the same error norm as afcjax: RMS over the dynamic states only
        return jnp.sqrt(jnp.sum(jnp.where(mask, x**2, 0.0)) / jnp.sum(mask))

    def params(m):
        return P.with_overrides(p1, {"vehicle.payload": m})

    def solve1(m, saveat):
        p = params(m)
        return diffrax.diffeqsolve(
            diffrax.ODETerm(lambda t, y, a: f(t, y, a)), diffrax.Dopri5(), 0.0, T_END, None,
            model.initial_state(p, jnp.float64), args=p,
            stepsize_controller=diffrax.PIDController(rtol=RTOL, atol=ATOL, jump_ts=jumps, norm=norm),
            saveat=saveat, max_steps=100_000, throw=False)

    return solve1, static, f, params


def _sharded(fn):
    import jax
    from jax.sharding import Mesh, PartitionSpec

    mesh = Mesh(np.array(jax.local_devices()), ("lanes",))
    return jax.jit(jax.shard_map(fn, mesh=mesh, in_specs=PartitionSpec("lanes"), out_specs=PartitionSpec("lanes"),
                                 check_vma=False))


def _compile(batched, m):
    """The same XLA options as afcjax's own jit (core.CPU_OPTIONS), so that the ratio compares
    integrators, not compiler settings; --diffrax-default-options measures diffrax without them."""
    from afcjax.simulation import core

    opts = None if os.environ.get("DIFFRAX_DEFAULT_OPTIONS") else core.compiler_options()
    return batched.lower(m).compile(compiler_options=opts)


def _diffrax_accuracy(solve1, n, n_acc):
    if not n_acc:
        return float("nan")
    import diffrax
    import jax
    import jax.numpy as jnp

    from afcjax.physics import model

    acc = jax.jit(jax.vmap(lambda mi: solve1(mi, diffrax.SaveAt(ts=jnp.asarray(T_ACC))).ys[:, model.ZS]))(
        jnp.asarray(payloads(n)[:n_acc]))
    return max(np.max(np.abs(np.asarray(acc[i]) - reference(mi))) for i, mi in enumerate(payloads(n)[:n_acc]))


def run_diffrax(n, n_acc):
    import diffrax
    import jax
    import jax.numpy as jnp

    solve1, *_ = _diffrax_solver()

    def one(mi):
        sol = solve1(mi, diffrax.SaveAt(ts=jnp.asarray([T_END])))
        return sol.stats["num_accepted_steps"], sol.result._value

    batched = _sharded(lambda m: jax.vmap(one)(m))
    m = jnp.asarray(payloads(n))
    t0 = time.perf_counter()
    exe = _compile(batched, m)
    compile_s = time.perf_counter() - t0
    wall, (steps, res) = median_wall(lambda: exe(m))
    steps = np.asarray(steps)
    return dict(solver="diffrax", scen_per_s=n / wall, compile_s=compile_s, steps_mean=steps.mean(),
                steps_max=int(steps.max()), max_err=_diffrax_accuracy(solve1, n, n_acc),
                devices=jax.local_device_count(), n=n, ok=int((np.asarray(res) == 0).sum()))


def run_diffrax_dense(n, n_acc, chunk):
    """diffrax with afcjax's outputs: the extremes on the 1 ms grid (f evaluated at each point for
    z_s'') and the quadratures at t_end, turned into the same metrics by afcjax.simulation.metrics.compute."""
    import diffrax
    import jax
    import jax.numpy as jnp

    from afcjax.simulation import core, dopri, metrics
    from afcjax.physics import model

    solve1, static, f, params = _diffrax_solver()
    static = core.finalize_static(static, core.batch_params({"vehicle.payload": payloads(2)})[0])
    ext = model.extremes(static)
    grid = jnp.linspace(0.0, T_END, static.n_grid + 1)
    lay = model.layout(static)

    def one(mi):
        p = params(mi)
        fn = lambda t, y, a: ext(t, y[:lay.n_dynamic], f(t, y, a)[:lay.n_dynamic], a)
        sol = solve1(mi, diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=grid, fn=fn), diffrax.SubSaveAt(t1=True)]))
        status = jnp.where(sol.result._value == 0, dopri.OK, dopri.MAX_STEPS)
        s = dopri.Solution(y=sol.ys[1][0], t=T_END, obs_max=jnp.max(sol.ys[0], axis=0), traj=None, status=status,
                           n_accepted=0, n_rejected=0, n_rhs=0)
        return metrics.compute(s, p, static), sol.stats["num_accepted_steps"], status

    batched = _sharded(lambda m: jax.vmap(one)(m))
    size = min(chunk, n)
    chunks = [jnp.asarray(payloads(n)[lo:lo + size]) for lo in range(0, n, size)]
    t0 = time.perf_counter()
    exe = _compile(batched, chunks[0])
    compile_s = time.perf_counter() - t0
    wall, outs = median_wall(lambda: [exe(c) for c in chunks])
    steps = np.concatenate([np.asarray(o[1]) for o in outs])
    ok = int(sum((np.asarray(o[2]) == 0).sum() for o in outs))
    e_max = np.concatenate([np.asarray(o[0]["e_max_after_2s"]) for o in outs])
    return dict(solver="diffrax_dense", scen_per_s=n / wall, compile_s=compile_s, steps_mean=steps.mean(),
                steps_max=int(steps.max()), max_err=_diffrax_accuracy(solve1, n, n_acc),
                devices=jax.local_device_count(), n=n, ok=ok, e_max_after_2s_mean=float(np.mean(e_max)),
                chunk=size)


def run_numba(n, n_acc):
    import numba

    import numba_peer as NP

    ms = payloads(n)
    t0 = time.perf_counter()
    NP.run(ms[:2])  # compiles (numba compiles on the first call)
    compile_s = time.perf_counter() - t0
    walls = []
    NP.run(ms)
    for _ in range(3):
        t0 = time.perf_counter()
        m, acc, rej, status, _ = NP.run(ms)
        walls.append(time.perf_counter() - t0)
    err = float("nan")
    if n_acc:
        _, _, _, _, rec = NP.run(ms[:n_acc], n_rec=n_acc)
        err = max(np.max(np.abs(rec[i] - reference(mi))) for i, mi in enumerate(ms[:n_acc]))
    return dict(solver="numba", scen_per_s=n / float(np.median(walls)), compile_s=compile_s, steps_mean=acc.mean(),
                steps_max=int(acc.max()), max_err=err, devices=numba.get_num_threads(), n=n,
                ok=int((status == 0).sum()), e_max_after_2s_mean=float(np.mean(m["e_max_after_2s"])))


def run_scipy(n, n_acc):
    import reference as ref
    from scipy.integrate import solve_ivp

    ms = payloads(n)
    steps, errs = [], []
    t0 = time.perf_counter()
    for i, m in enumerate(ms):
        p = dict(ref.PAPER, payload=m)
        x = np.zeros(7)  # the reference model's states: zs vs zu vu q M^, and the (unused) integral
        x[5] = p["M0"]
        edges = [0.0, p["tb"], p["tb"] + p["Tb"], T_END]
        zs = []
        nst = 0
        for a, b in zip(edges[:-1], edges[1:]):  # piecewise between breakpoints, as a careful user would
            sol = solve_ivp(ref.rhs, (a, b), x, method="RK45", rtol=RTOL, atol=ATOL, dense_output=True,
                            args=(p, "afc", "filtered", "ilc"))
            sel = (T_ACC >= a) & (T_ACC <= b) if i < n_acc else np.zeros_like(T_ACC, bool)
            if sel.any():
                zs.append((sel, sol.sol(T_ACC[sel])[0]))
            nst += len(sol.t) - 1
            x = sol.y[:, -1]
        steps.append(nst)
        if i < n_acc:
            z = np.empty_like(T_ACC)
            for sel, v in zs:
                z[sel] = v
            errs.append((z, m))
    wall = time.perf_counter() - t0
    err = max(np.max(np.abs(z - reference(m))) for z, m in errs)
    return dict(solver="scipy", scen_per_s=n / wall, compile_s=0.0, steps_mean=float(np.mean(steps)),
                steps_max=int(np.max(steps)), max_err=err, devices=1, n=n, ok=n)


def child(which, n, n_acc, dense_chunk):
    runs = {"afcjax": run_afcjax, "numba": run_numba, "diffrax": run_diffrax, "scipy": run_scipy,
            "diffrax_dense": lambda n, n_acc: run_diffrax_dense(n, n_acc, dense_chunk)}
    res = runs[which](n, n_acc)
    res["peak_rss_mb"] = rss_mb()
    print("RESULT " + json.dumps(res, default=float))


SOLVERS = ("afcjax", "numba", "diffrax", "diffrax_dense", "scipy")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=2048, help="batch size for afcjax, numba and diffrax")
    ap.add_argument("--n-scipy", type=int, default=20, help="scenarios for the scipy loop")
    ap.add_argument("--n-acc", type=int, default=6, help="scenarios checked against DOP853")
    ap.add_argument("--dense-chunk", type=int, default=256, help="lanes per call of the diffrax_dense row (memory)")
    ap.add_argument("--solvers", default=",".join(SOLVERS), help=f"comma-separated subset of {', '.join(SOLVERS)}")
    ap.add_argument("--diffrax-default-options", action="store_true",
                    help="compile diffrax without afcjax's XLA options (fast math, NaN/inf kept)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds of every solver but scipy (each in its "
                    "own process); rates and ratios are medians over them")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.diffrax_default_options:
        os.environ["DIFFRAX_DEFAULT_OPTIONS"] = "1"
    if a.child:
        return child(a.child, a.n, a.n_acc, a.dense_chunk)
    solvers = a.solvers.split(",")
    rows, rates = {}, {w: [] for w in solvers}
    for k in range(a.rounds):  # interleaved: A B C ... A B C, so that a slow hour slows every solver alike
        for which in solvers:
            if which == "scipy" and k:  # a Python loop: one pass, its rate is not a ratio target
                continue
            n = a.n_scipy if which == "scipy" else a.n
            print(f"round {k + 1}/{a.rounds}: {which} (n={n}) ...", file=sys.stderr, flush=True)
            r = subprocess.run([sys.executable, __file__, "--child", which, "--n", str(n),
                                "--n-acc", str(0 if k else a.n_acc), "--dense-chunk", str(a.dense_chunk)],
                               capture_output=True, text=True, env=os.environ)
            line = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT ")]
            if r.returncode or not line:
                sys.exit(f"{which} failed:\n{r.stderr[-3000:]}")
            res = json.loads(line[0][7:])
            rows.setdefault(which, res)  # the first round's row: accuracy, compile, steps, RSS
            rates[which].append(res["scen_per_s"])
            print(f"  {which}: {res['scen_per_s']:.1f} scen/s", file=sys.stderr, flush=True)
    print(f"{'solver':<14} {'n':>6} {'dev':>3} {'scen/s':>9} {'range':>15} {'compile s':>9} {'steps mean':>10} "
          f"{'steps max':>9} {'max|dzs| m':>11} {'peak RSS MB':>11} {'mean e_max_after_2s m':>21}")
    for w, r in rows.items():
        lo, hi = min(rates[w]), max(rates[w])
        print(f"{r['solver']:<14} {r['n']:>6} {r['devices']:>3} {np.median(rates[w]):>9.1f} {f'{lo:.0f}-{hi:.0f}':>15} "
              f"{r['compile_s']:>9.2f} {r['steps_mean']:>10.0f} {r['steps_max']:>9d} {r['max_err']:>11.2e} "
              f"{r['peak_rss_mb']:>11.0f} {r.get('e_max_after_2s_mean', float('nan')):>21.10e}")
    af = rows.get("afcjax")
    if af is None:
        return
    for k, r in rows.items():
        if k != "afcjax":
            same = abs(af["max_err"] - r["max_err"]) <= 0.01 * r["max_err"]
            verdict = ("the same accuracy" if same else "afcjax more accurate" if af["max_err"] < r["max_err"]
                       else f"afcjax LESS accurate than {k}: speed-up not at matched accuracy")
            print(f"accuracy: afcjax {af['max_err']:.2e} m vs {k} {r['max_err']:.2e} m at the same rtol/atol -> {verdict}")
    print(f"speed-up of afcjax, median over {a.rounds} interleaved round(s) of each round's ratio (range):")
    for k in rows:
        if k != "afcjax":
            ratio = np.asarray(rates["afcjax"][:len(rates[k])]) / np.asarray(rates[k])
            print(f"  speedup_vs_{k}={np.median(ratio):.2f} ({ratio.min():.2f}-{ratio.max():.2f}, {len(ratio)} round(s))")


if __name__ == "__main__":
    main()
