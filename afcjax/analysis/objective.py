"""Tuning objective: gains (log space) -> batch of simulations -> weighted metrics -> aggregate. Pure JAX."""
from __future__ import annotations

import jax
import jax.numpy as jnp

from ..simulation import core, dopri
from ..physics import params as P

AGGREGATES = ("mean", "smoothmax", "cvar")
FAILED_COST = 1e3  # cost of a scenario that diverged or hit max_steps (constant: no gradient)


def soft_excess(x, limit, sharpness=20.0):
    """Smooth max(0, x/limit - 1): softplus, so the penalty has a gradient everywhere."""
    return jax.nn.softplus(sharpness * (x / limit - 1.0)) / sharpness


def scenario_costs(metrics, weights: dict, limits: dict, penalty: float):
    cost = sum(w * metrics[m] for m, w in weights.items())
    for m, lim in limits.items():
        cost = cost + penalty * soft_excess(metrics[m], lim) ** 2
    return cost


def aggregate(costs, how: str, param: float):
    if how == "mean":
        return jnp.mean(costs)
    if how == "smoothmax":  # temperature `param` (in cost units): -> max as param -> 0
        return param * jax.nn.logsumexp(costs / param, b=1.0 / costs.shape[0])
    k = max(1, int(round(param * costs.shape[0])))  # CVaR_alpha: mean of the worst alpha share
    return jnp.mean(jax.lax.top_k(costs, k)[0])


def make_objective(static: P.Static, batch: P.Params, names: tuple, weights: dict, limits: dict,
                   penalty: float, how: str, param: float):
    """f(log_gains) -> (objective, per-scenario costs); batch leaves are (lanes,)."""

    def f(log_gains):
        gains = jnp.exp(log_gains)
        p = batch
        for i, name in enumerate(names):
            p = P.set_path(p, f"gains.{name}", jnp.broadcast_to(gains[i], batch.gains.kp.shape))
        out = core.solve_batch(static, p)
        ok = out.status == dopri.OK
        safe = {k: jnp.where(ok, v, 0.0) for k, v in out.metrics.items()}
        costs = jnp.where(ok, scenario_costs(safe, weights, limits, penalty), FAILED_COST)
        return aggregate(costs, how, param), costs

    return f


def value_and_grad(f):
    """Forward mode through the adaptive loop: one tangent per gain (<= 5)."""

    def g(z):
        val, costs = f(z)
        return val, (val, costs)

    def vg(x):
        jac, (val, costs) = jax.jacfwd(g, has_aux=True)(x)
        return val, jac, costs

    return vg
