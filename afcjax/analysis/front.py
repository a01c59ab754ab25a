"""Trade-off fronts on the spectral or the simulated ride metrics (docs/MODEL.md 9.4). Pure JAX.

One weight vector is one augmented-Chebyshev problem over the tuned parameters u (each mapped to
[0, 1]: log or linear between its bounds):
    J(u) = T log sum_i exp(w_i f_i / T) + rho sum_i w_i f_i + penalty sum_l excess_l^2,
    f_i = (F_i - ideal_i) / (nadir_i - ideal_i),
F_i the batch mean (or worst) of objective i over the lanes (payloads), excess_l the relative
excess of limit l's worst lane over its bound (an exterior penalty: 0 inside). The ideal and
nadir points come from the anchor problems (one objective each, from several starts), solved
first; all problems of a stage run as one vmapped optimiser loop, and the iterate with the lowest J
is returned. The problems are not convex (AFC around hook has local optima that a longer
budget does not leave), so the front is then exchanged: a point whose problem another point's
optimum solves better is solved again from there (Front.exchange). The default optimiser is L-BFGS
projected onto the box, its line search one evaluation per iteration of the loop (flat_lbfgs), so
that vmapped problems do not wait for each other; Adam converged to within a grid's resolution on
only half of PD's problems in 200 steps.

The objectives name the front's speed. Spectral ones (the rational road, reverse mode through the
Lyapunov solve) take microseconds a lane. Simulated ones (the ride metrics of the tune file's own
batch, an ISO road through the integrator) see the nonlinear effects; their gradients are forward
mode through the adaptive loop (one tangent per tuned parameter), so L-BFGS uses a value-only
backtracking line search there, as the single-objective tuner does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import jax
import jax.numpy as jnp
import numpy as np

from ..simulation import core, dopri
from .. import linear
from ..physics import model, params as P
from . import spectral
from . import flat_lbfgs
from .objective import FAILED_COST

# objective or limit name -> the rational-road variance it reads (docs/MODEL.md 9.1)
SPECTRAL = {"spectral_accel_rms": "accel", "spectral_aw": "aw", "spectral_tyre_load_rms": "tyre_load",
            "spectral_travel_rms": "travel", "spectral_force_rms": "force"}
OBJECTIVES = tuple(k for k in SPECTRAL if k != "spectral_force_rms")
LIMITS = (*SPECTRAL, "liftoff_probability")  # Phi(-1 / sigma_t): the Gaussian share of time with F_t < 0
# The simulated counterparts (docs/MODEL.md 8.2, over the ride window), and the limits a simulated
# front may hold: the force's RMS (whole run) and peak, the lift-off share and the largest travel
# (step functions of the gains where the tyre lifts or a stop is hit: they mark points infeasible,
# but their penalty has no gradient there).
SIM_OBJECTIVES = ("aw", "ride_accel_rms", "ride_tyre_load_rms", "ride_travel_rms", "power_mean")
SIM_LIMITS = (*SIM_OBJECTIVES, "fa_rms", "fa_peak", "liftoff_share", "ride_travel_max")
BOUND_TOL = 1e-6  # a parameter within this share of its range from a bound sits on it
LIMIT_MARGIN = 1e-3  # the penalty starts this share inside each limit (an exterior penalty overshoots a little)
GRAD_TOL = 1e-6  # a projected gradient (unit box) this small, relative to max(1, |J|), is a KKT point
EVALS_PER_STEP = 5  # a spectral problem's evaluation budget, per L-BFGS step allowed
# anchor runs per objective: the file's start and Halton points. The problems are not convex: with
# 8 starts AFC's comfort anchor ended at a corner of its box (a_w 0.03% above the interior optimum
# that the 15th start finds); a simulated run costs a block of the slow objective, so it keeps 8
STARTS, SIM_STARTS = 16, 8


@dataclass(frozen=True)
class Knob:
    """One tuned parameter: a dotted path, its bounds and start, tuned in log or linear space."""
    path: str
    init: float
    lo: float
    hi: float
    log: bool

    def to_unit(self, x):
        return (np.log(x) - math.log(self.lo)) / math.log(self.hi / self.lo) if self.log \
            else (np.asarray(x) - self.lo) / (self.hi - self.lo)

    def from_unit(self, u):
        return jnp.exp(math.log(self.lo) + u * math.log(self.hi / self.lo)) if self.log \
            else self.lo + u * (self.hi - self.lo)


@dataclass(frozen=True)
class Settings:
    objectives: tuple
    limits: tuple  # ((name, bound), ...)
    aggregate: str = "mean"  # or "worst"
    temperature: float = 0.01
    augmentation: float = 0.01
    penalty: float = 1.0e4
    steps: int = 60
    method: str = "lbfgs"  # or "adam" (cosine-decayed learning rate)
    learning_rate: float = 0.05
    tol: float = 1e-6
    exchanges: int = 3  # passes of Front.exchange and rounds of Front.settle (0: neither)


def weight_vectors(m: int, count: int) -> np.ndarray:
    """Das-Dennis simplex lattice: for m objectives, the smallest lattice with at least `count`
    vectors (exactly `count` for two objectives); rows sum to 1."""
    h = count - 1 if m == 2 else next(h for h in range(1, 200) if math.comb(h + m - 1, m - 1) >= count)
    rows = []
    for bars in combinations(range(h + m - 1), m - 1):  # stars and bars
        edges = (-1, *bars, h + m - 1)
        rows.append([edges[i + 1] - edges[i] - 1 for i in range(m)])
    return np.asarray(rows, float)[::-1] / h


def simulated(objectives) -> bool:
    """Is a front with these objectives simulated (else spectral)?"""
    return objectives[0] in SIM_OBJECTIVES


def _at(batch: P.Params, knobs: tuple, u):
    """The batch with every lane's tuned parameters at the unit-box point u."""
    n = batch.vehicle.ms0.shape[0]
    for i, k in enumerate(knobs):
        batch = P.set_path(batch, k.path, jnp.broadcast_to(k.from_unit(u[i]), (n,)))
    return batch


def evaluator(static: P.Static, batch: P.Params, knobs: tuple):
    """values(u) -> ({limit or objective: (lanes,)}, ok (lanes,)): the rational-road metrics of every
    lane at the parameters u (unit box). batch: (lanes,) Params."""
    one = spectral.rational_lane(static)
    ast = linear.analysis_static(static)

    def values(u):
        var, stable = jax.vmap(one)(model.prepare(ast, _at(batch, knobs, u)))
        out = {name: _rms(var[v]) for name, v in SPECTRAL.items()}
        out["liftoff_probability"] = jax.scipy.stats.norm.cdf(-1.0 / out["spectral_tyre_load_rms"])
        ok = stable & jnp.all(jnp.stack([jnp.isfinite(v) for v in out.values()]), 0)
        return out, ok

    return values


def simulated_evaluator(static: P.Static, batch: P.Params, knobs: tuple):
    """values(u) as `evaluator`, from a simulation of every lane (static: the tune file's, with its
    ride states): the SIM_LIMITS metrics, ok where the lane finished with status ok."""

    def values(u):
        out = core.solve_batch(static, _at(batch, knobs, u))
        return {name: out.metrics[name] for name in SIM_LIMITS}, out.status == dopri.OK

    return values


def _rms(var):
    """sqrt(var) with a finite gradient where var = 0 (the passive car's force): 0 there."""
    pos = var > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, var, 1.0)), 0.0)


def _aggregate(x, ok, how):
    x = jnp.where(ok, x, 0.0)
    return jnp.max(x) if how == "worst" else jnp.mean(x)


def objective(values, s: Settings):
    """J(u, w, ideal, nadir, anchor, cap) -> (J, (F, limit values, all lanes ok)); cap (m,): an
    epsilon constraint on each aggregated objective (inf: none), data like the weights."""

    def J(u, w, ideal, nadir, anchor, cap):
        v, ok = values(u)
        F = jnp.stack([_aggregate(v[o], ok, s.aggregate) for o in s.objectives])
        f = (F - ideal) / (nadir - ideal)
        cheb = s.temperature * jax.nn.logsumexp(w * f / s.temperature)
        # anchor: the one objective w selects, alone (its minimum is the ideal point's coordinate)
        total = jnp.where(anchor, w @ f, cheb + s.augmentation * jnp.sum(w * f))
        L = jnp.stack([_aggregate(v[name], ok, "worst") for name, _ in s.limits]) if s.limits else jnp.zeros(0)
        bounds = jnp.asarray([b for _, b in s.limits])
        total = total + s.penalty * jnp.sum(excess(L, bounds) ** 2)
        total = total + s.penalty * jnp.sum(excess(F, cap) ** 2)
        all_ok = jnp.all(ok)
        return jnp.where(all_ok, total, FAILED_COST), (F, L, all_ok)

    return J


class Front:
    """The compiled problems of one configuration, lane batch, knob set and settings: the solver is
    traced once, and weights, ideal and nadir points are arguments (no recompile across them)."""

    def __init__(self, static: P.Static, batch: P.Params, knobs: tuple, s: Settings, bucket: int = 16):
        import optax

        self.knobs, self.settings, self.bucket = knobs, s, bucket
        self.static_config, self.batch = static, batch
        self.simulated = simulated(s.objectives)
        # jitted, so that its Python is traced once: the objective, its gradient and the line search
        # each call it, and every call was traced afresh (4 traces of ~8 s for a spectral front)
        self.values = jax.jit((simulated_evaluator if self.simulated else evaluator)(static, batch, knobs))
        J = objective(self.values, s)

        def run(u0, w, ideal, nadir, anchor, cap):
            """Projected L-BFGS on the unit box (flat_lbfgs: spectral objectives), or, for simulated
            ones and Adam, optax's in-step loop with the objective read at the clipped point, every
            iterate clipped and the best iterate returned."""
            if s.method == "lbfgs" and not self.simulated:  # the box is kept by the solver: J is read at its points as they are
                vg = jax.value_and_grad(lambda u: J(u, w, ideal, nadir, anchor, cap)[0])
                return flat_lbfgs.minimise(vg, u0, s.steps, GRAD_TOL, EVALS_PER_STEP * s.steps)
            value = lambda u: J(jnp.clip(u, 0.0, 1.0), w, ideal, nadir, anchor, cap)[0]
            if self.simulated:  # forward mode through the adaptive loop: value and gradient in one pass
                forward = jax.jacfwd(lambda u: (lambda v: (v, v))(value(u)), has_aux=True)  # one solve
                plain = lambda u: forward(u)[::-1]
            else:
                plain = jax.value_and_grad(value)
            if s.method == "lbfgs":  # simulated: a line search on values only (no reverse mode)
                opt = optax.lbfgs(linesearch=optax.scale_by_backtracking_linesearch(max_backtracking_steps=15))
                value_grad = lambda u, state: plain(u)
                update = lambda g, state, u, v: opt.update(g, state, u, value=v, grad=g, value_fn=value)
            else:
                opt = optax.adam(optax.cosine_decay_schedule(s.learning_rate, s.steps))
                value_grad = lambda u, state: plain(u)
                update = lambda g, state, u, v: opt.update(g, state, u)

            def step(c, _):
                u, state, best = c
                j, g = value_grad(u, state)
                g = jnp.where(jnp.isfinite(g), g, 0.0)
                better = j < best[0]
                gnorm = jnp.linalg.norm(flat_lbfgs.projected(u, g))
                best = jax.tree_util.tree_map(lambda a, b: jnp.where(better, a, b), (j, u, gnorm), best)
                upd, state = update(g, state, u, j)
                return (jnp.clip(optax.apply_updates(u, upd), 0.0, 1.0), state, best), j

            init = (u0, opt.init(u0), (jnp.asarray(jnp.inf), u0, jnp.asarray(jnp.inf)))
            (_, _, (j, u, gnorm)), history = jax.lax.scan(step, init, None, length=s.steps)
            return u, j, gnorm, history, jnp.asarray(-1)  # evaluations: not counted inside optax's line search

        self.run_one = run  # one problem, unbatched (the reference the batched solve is tested against)
        self.run = core.jit(jax.vmap(run))  # every call has `bucket` problems: one program
        self.batched = core.jit(jax.vmap(self.values))

    def _chunks(self, fn, X):
        """fn over the rows of X in blocks of `bucket` rows (the last padded by repeating a row),
        so that every call has one shape; a numpy pytree of len(X) rows."""
        X = np.asarray(X, float)
        k = len(X)
        pad = -k % self.bucket
        Xp = np.concatenate([X, np.repeat(X[-1:], pad, 0)]) if pad else X
        parts = [fn(jnp.asarray(Xp[i:i + self.bucket])) for i in range(0, len(Xp), self.bucket)]
        return jax.tree_util.tree_map(lambda *xs: np.concatenate([np.asarray(x) for x in xs])[:k], *parts)

    def solve(self, u0, W, ideal, nadir, anchor, cap=None) -> dict:
        """Every problem (rows of W) from u0 (one start, or one per row), with the objectives capped
        at cap (m,) (None: no cap); numpy results: u, J, grad_norm, steps, converged, history (J
        per step), start, and F, L, ok at the returned u."""
        s, k = self.settings, W.shape[0]
        n, m = np.shape(u0)[-1], W.shape[1]
        rows = np.concatenate([np.broadcast_to(np.asarray(u0, float), (k, n)), np.asarray(W, float),
                               np.broadcast_to(np.asarray(ideal, float), W.shape),
                               np.broadcast_to(np.asarray(nadir, float), W.shape),
                               np.broadcast_to(np.inf if cap is None else np.asarray(cap, float), W.shape),
                               np.broadcast_to(np.asarray(anchor, float), (k,))[:, None]], 1)
        split = lambda r: self.run(r[:, :n], r[:, n:n + m], r[:, n + m:n + 2 * m], r[:, n + 2 * m:n + 3 * m],
                                   r[:, -1] > 0.5, r[:, n + 3 * m:n + 4 * m])
        u, j, gnorm, hist, evals = self._chunks(split, rows)
        scale = np.maximum(np.abs(j), 1e-12)
        # steps: the first iterate within tol of the best; converged: the last tenth of the run stays there
        steps = np.argmax(hist <= (j + s.tol * scale)[:, None], 1) + 1
        tail = hist[:, -max(1, s.steps // 10):]
        # or a KKT point: on a bound, every gradient component pushing out through it (clipped away)
        kkt = gnorm <= GRAD_TOL * np.maximum(1.0, np.abs(j))
        converged = (np.all(np.abs(tail - j[:, None]) <= 10 * s.tol * scale[:, None], 1) | kkt) & (j < FAILED_COST)
        out = dict(u=u, J=j, grad_norm=gnorm, steps=steps, converged=converged, history=hist, start=rows[:, :n],
                   evaluations=evals)
        out["F"], out["L"], out["ok"] = self.metrics(u)
        return out

    def lanes(self, U) -> tuple[dict, np.ndarray]:
        """Every lane's metrics at the rows of U: ({name: (k, lanes)}, ok (k, lanes))."""
        return self._chunks(self.batched, U)

    def metrics(self, U):
        """(F (k, m), L (k, limits), ok (k,)) at the rows of U, aggregated as the objective does."""
        v, ok = self.lanes(U)
        agg = lambda x, how: np.max(np.where(ok, x, 0.0), 1) if how == "worst" else np.mean(np.where(ok, x, 0.0), 1)
        s = self.settings
        F = np.stack([agg(v[o], s.aggregate) for o in s.objectives], 1)
        L = np.stack([agg(v[n], "worst") for n, _ in s.limits], 1) if s.limits else np.zeros((len(U), 0))
        all_ok = np.all(ok, 1)[:, None]  # a point with a failed lane has no value: NaN, not a mean over the rest
        return np.where(all_ok, F, np.nan), np.where(all_ok, L, np.nan), all_ok[:, 0]

    def best_under_caps(self, objective: str, caps: dict, seeds=None):
        """The epsilon-constraint problem: `objective` alone with the aggregated objectives in caps
        ({name: bound}) held below their bounds, from every start and every row of seeds (unit box,
        for example a front's points: the problem has local optima); the best feasible run (a
        solve() dict of one row, with `feasible`). Caps are data: no recompile."""
        names = self.settings.objectives
        m = len(names)
        cap = np.array([caps.get(n, np.inf) for n in names], float)
        U0 = self.starts()
        F0 = self.scale(U0[:1])
        if seeds is not None:
            U0 = np.vstack([U0, np.clip(np.asarray(seeds, float), 0.0, 1.0)])
        w = np.eye(m)[names.index(objective)]
        runs = self.solve(U0, np.tile(w, (len(U0), 1)), np.zeros(m), F0, True, cap)
        good = runs["ok"] & feasible(runs["L"], runs["ok"], self.settings.limits) & np.all(runs["F"] <= cap, 1)
        i = int(np.argmin(np.where(good, runs["J"], np.inf))) if good.any() else int(np.argmin(runs["J"]))
        return {k: v[i:i + 1] for k, v in runs.items()} | {"feasible": good[i:i + 1]}

    def scale(self, u) -> np.ndarray:
        """The objectives at u (one row), which normalise the anchor problems: any positive scale
        does, so 1 stands in where a lane failed there."""
        F0 = self.metrics(u)[0][0]
        return np.where(np.isfinite(F0) & (F0 > 0), F0, 1.0)

    def starts(self) -> np.ndarray:
        """The file's start and STARTS - 1 (simulated: SIM_STARTS - 1) Halton points of the unit box
        (deterministic)."""
        from scipy.stats import qmc

        u0 = np.array([k.to_unit(k.init) for k in self.knobs], float)
        count = SIM_STARTS if self.simulated else STARTS
        return np.vstack([u0, qmc.Halton(len(self.knobs), scramble=False).random(count)[1:]])

    def anchors_and_front(self, W):
        """The anchors (each objective alone, normalised by the start's value) from every start; the
        best run of each sets the ideal point and the nadir. Each front problem then starts from the
        anchor run with the lowest value of its own objective; the front is exchanged, and anchors
        that its points beat are settled. Returns (anchors, front, ideal, nadir): solve() dicts, the
        anchors' one row per objective (the best run)."""
        s, m = self.settings, len(self.settings.objectives)
        U0 = self.starts()
        F0 = self.scale(U0[:1])
        S = len(U0)
        runs = self.solve(np.tile(U0, (m, 1)), np.repeat(np.eye(m), S, 0), np.zeros(m), F0, True)
        best = [i * S + int(np.argmin(runs["J"][i * S:(i + 1) * S])) for i in range(m)]
        a = {k: v[best] for k, v in runs.items()}
        ideal, nadir = ideal_and_nadir(a["F"])
        cost = np.stack([chebyshev(runs["F"], w, ideal, nadir, runs["L"], s) for w in W])  # (k, runs)
        cost = np.where(runs["ok"][None], cost, np.inf)
        return self.settle(a, self.solve_front(runs["u"][np.argmin(cost, 1)], W, ideal, nadir), W, ideal, nadir, F0)

    def solve_front(self, U, W, ideal, nadir) -> dict:
        """The front problems of W from the rows of U, then exchanged."""
        return self.exchange(self.solve(U, W, ideal, nadir, False), W, ideal, nadir)

    def settle(self, a, front, W, ideal, nadir, F0):
        """An anchor that a front point beats on the anchor's own problem (objective i alone,
        normalised by F0, with the limit penalty) is solved again from that point and kept where
        its J is lower; the ideal and nadir points then move, so the front is solved once more from
        its own points and exchanged. Repeated while an anchor improves, at most settings.exchanges
        times (0: never). Returns (anchors, front, ideal, nadir); `solves` (k,) in front and anchors
        counts the solves behind each kept result (its `steps` and `converged` are the last one's),
        and an anchor's `seed` is the front point its kept solve started from (-1: its own start)."""
        s, m = self.settings, len(self.settings.objectives)
        a = {k: np.array(v) for k, v in a.items()}
        a.setdefault("solves", np.ones(m, int))
        a.setdefault("seed", np.full(m, -1))
        for _ in range(s.exchanges):
            cost = front["F"] / F0 + np.asarray(penalty(front["L"], s))[..., None]  # (point, i)
            cost = np.where(front["ok"][:, None], cost, np.inf)
            j = np.argmin(cost, 0)
            beaten = np.flatnonzero(cost[j, np.arange(m)] < a["J"] - 1e-9 * np.abs(a["J"]))
            if not len(beaten):
                break
            again = self.solve(front["u"][j[beaten]], np.eye(m)[beaten], np.zeros(m), F0, True)
            keep = again["J"] < a["J"][beaten]
            if not keep.any():
                break
            for key, v in again.items():
                a[key][beaten[keep]] = v[keep]
            a["solves"][beaten[keep]] += 1
            a["seed"][beaten[keep]] = j[beaten[keep]]
            ideal, nadir = ideal_and_nadir(a["F"])
            seed, solves = front["seed"], front["solves"]
            front = self.solve_front(front["u"], W, ideal, nadir)
            front["seed"] = np.where(front["seed"] >= 0, front["seed"], seed)
            front["solves"] += solves
        return a, front, ideal, nadir

    def exchange(self, front: dict, W, ideal, nadir) -> dict:
        """Each point whose problem another point's optimum solves better (the objective in numpy at
        that point's F and L) solved again from that optimum, the result kept where its J is lower;
        repeated until no point gains or after settings.exchanges passes (0: none). A solve starts
        at its seed and returns its best iterate, so once no point gains, no point's objective is
        above that of another point's parameters for its weights. front: a solve() dict; returns
        one with `seed` (k,): the point whose optimum the kept solve started from (-1: none), and
        `solves` (k,): how many solves it took."""
        s = self.settings
        front = {k: np.array(v) for k, v in front.items()} | {"seed": np.full(len(W), -1), "solves": np.ones(len(W), int)}
        for _ in range(s.exchanges):
            C = np.stack([chebyshev(front["F"], w, ideal, nadir, front["L"], s) for w in W])  # (problem, point)
            C = np.where(front["ok"][None], C, np.inf)
            own, j = np.diag(C), np.argmin(C, 1)
            with np.errstate(invalid="ignore"):  # inf - inf where every point failed a problem: no gain
                gain = own - C[np.arange(len(W)), j]  # inf where the point failed and another did not
            todo = np.flatnonzero(gain > 1e-9 * np.where(np.isfinite(own), np.abs(own), 0.0))
            if not len(todo):
                break
            again = self.solve(front["u"][j[todo]], np.asarray(W)[todo], ideal, nadir, False)
            keep = again["J"] < front["J"][todo]
            for key, v in again.items():
                front[key][todo[keep]] = v[keep]
            front["seed"][todo[keep]] = j[todo][keep]
            front["solves"][todo[keep]] += 1
            if not keep.any():
                break
        return front

    def refine(self, anchors, U, W):
        """A front's points re-solved from where another front (the spectral one) left them:
        anchors (m, knobs), one per objective in order, then the problems of W from the rows of U;
        the ideal and nadir points come from the refined anchors; the front is exchanged and settled
        (each round solves again, so a refine can take several times its steps). Returns (anchors,
        front, ideal, nadir) as anchors_and_front."""
        m = len(self.settings.objectives)
        F0 = self.scale(anchors[:1])
        a = self.solve(anchors, np.eye(m), np.zeros(m), F0, True)
        ideal, nadir = ideal_and_nadir(a["F"])
        return self.settle(a, self.solve_front(U, W, ideal, nadir), W, ideal, nadir, F0)

    def gains(self, U) -> np.ndarray:
        """(k, knobs) parameter values at the rows of U."""
        return np.stack([np.asarray(k.from_unit(jnp.asarray(U)[:, i])) for i, k in enumerate(self.knobs)], 1)

    def on_bound(self, U) -> list:
        return [";".join(k.path.rpartition(".")[2] for i, k in enumerate(self.knobs)
                         if min(row[i], 1 - row[i]) <= BOUND_TOL) for row in np.asarray(U)]


def ideal_and_nadir(F) -> tuple[np.ndarray, np.ndarray]:
    """From the anchors' objectives F (m, m), row i the optimum of objective i: the ideal point (the
    diagonal) and the payoff table's nadir (the column maxima), kept above the ideal. A failed
    anchor (NaN) counts as 0 in the ideal and is left out of the nadir."""
    diag = np.diag(F)
    ideal = np.where(np.isfinite(diag), diag, 0.0)
    nadir = np.max(np.where(np.isfinite(F), F, -np.inf), 0)
    nadir = np.where(np.isfinite(nadir), nadir, ideal + 1.0)
    return ideal, np.where(nadir > ideal, nadir, ideal + np.maximum(1e-9, 1e-6 * np.abs(ideal)))  # a degenerate objective


def feasible(L, ok, limits) -> np.ndarray:
    """Rows whose every lane is ok and whose worst lanes keep every limit (no tolerance)."""
    bounds = np.array([b for _, b in limits], float)
    return np.asarray(ok) & (np.all(np.asarray(L) <= bounds, 1) if len(limits) else True)


def excess(L, bounds):
    """How far each limit is broken, as a share of its bound, from LIMIT_MARGIN inside it: 0 where
    it holds with that margin, so the penalty never pulls a feasible point away from an objective."""
    return jnp.maximum(L / (bounds * (1 - LIMIT_MARGIN)) - 1.0, 0.0)


def penalty(L, s: Settings):
    """The limits' exterior penalty in numpy for rows of L (k, limits): (k,), or 0 without limits."""
    if not s.limits:
        return 0.0
    bounds = np.array([b for _, b in s.limits], float)
    return s.penalty * (np.asarray(excess(L, bounds)) ** 2).sum(-1)


def chebyshev(F, w, ideal, nadir, L, s: Settings):
    """The objective in numpy for rows of F (k, m) and L (k, limits): to rank starts."""
    f = (F - ideal) / (nadir - ideal)
    z = w * f / s.temperature
    top = z.max(-1, keepdims=True)
    cheb = s.temperature * (top[..., 0] + np.log(np.exp(z - top).sum(-1))) + s.augmentation * (w * f).sum(-1)
    return cheb + penalty(L, s)


def nondominated(F: np.ndarray, feasible: np.ndarray) -> np.ndarray:
    """Feasible rows that no other feasible row dominates (minimise every column)."""
    keep = np.zeros(len(F), bool)
    for i in np.flatnonzero(feasible):
        others = F[feasible & (np.arange(len(F)) != i)]
        keep[i] = not np.any(np.all(others <= F[i], 1) & np.any(others < F[i], 1))
    return keep
