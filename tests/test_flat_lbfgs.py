"""The fronts' projected L-BFGS (afcjax/analysis/flat_lbfgs.py) on problems with known answers:
against scipy's L-BFGS-B on a bounded quadratic with active bounds and on Rosenbrock's valley, and
vmapped problems that do not depend on each other."""
import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import minimize

from afcjax.analysis import flat_lbfgs

A = np.array([[4.0, 1.2, 0.3], [1.2, 2.0, -0.4], [0.3, -0.4, 1.0]])  # positive definite


def quadratic(c):
    return lambda u: 0.5 * (u - c) @ jnp.asarray(A) @ (u - c)


def rosenbrock(u):  # minimum 0 at (0.6, 0.36), inside the unit box
    return (0.6 - u[0]) ** 2 + 100.0 * (u[1] - u[0] ** 2) ** 2


def solve(f, u0, steps=200, evals=1000):
    run = jax.jit(lambda u: flat_lbfgs.minimise(jax.value_and_grad(f), u, steps, 1e-10, evals))
    return [np.asarray(x) for x in run(jnp.asarray(u0, float))]


def test_a_bounded_quadratic_reaches_scipys_kkt_point():
    """The unconstrained minimum c lies outside the box in two coordinates: both bounds become
    active, and the free coordinate moves to its conditional optimum (scipy L-BFGS-B, tight)."""
    c = np.array([1.4, -0.3, 0.5])
    u, j, gnorm, history, evals = solve(quadratic(jnp.asarray(c)), [0.5, 0.5, 0.5])
    ref = minimize(lambda x: (0.5 * (x - c) @ A @ (x - c), A @ (x - c)), [0.5, 0.5, 0.5], jac=True,
                   method="L-BFGS-B", bounds=[(0, 1)] * 3, options={"ftol": 1e-15, "gtol": 1e-12})
    assert ref.x[0] == 1.0 and ref.x[1] == 0.0  # the bounds the test means are active
    np.testing.assert_allclose(u, ref.x, rtol=0, atol=1e-10)  # measured 2.8e-11
    assert abs(float(j) - ref.fun) <= 1e-12
    assert gnorm <= 1e-10 * max(1.0, abs(float(j)))  # stopped at its KKT point
    assert np.all(np.diff(history[np.isfinite(history)]) <= 0)  # Armijo: J never rises


def test_rosenbrocks_valley_to_its_minimum():
    u, j, gnorm, history, evals = solve(rosenbrock, [0.1, 0.9])
    np.testing.assert_allclose(u, [0.6, 0.36], rtol=0, atol=1e-10)  # measured 3.6e-13
    assert float(j) <= 1e-20 and evals < 40  # measured 2.8e-25 in 22
    # the history: J at the start, then after each accepted step, falling, held once stopped
    assert history[0] == float(rosenbrock(jnp.asarray([0.1, 0.9]))) and history[-1] == float(j)
    d = np.diff(history)
    assert np.all(d <= 0) and (d < 0).sum() >= 10


def test_vmapped_problems_are_each_solved_as_alone():
    """Problems of very different difficulty in one vmapped call: each as solved alone (its own
    evaluations, not the batch's), so none waits for another's line search."""
    cs = jnp.asarray([[1.4, -0.3, 0.5], [0.2, 0.7, 0.9], [3.0, 3.0, -2.0], [0.5, 0.5, 0.5]])
    u0 = jnp.asarray([[0.5, 0.5, 0.5], [0.0, 1.0, 0.0], [0.9, 0.1, 0.2], [0.5, 0.5, 0.5]])

    def one(c, u):
        return flat_lbfgs.minimise(jax.value_and_grad(quadratic(c)), u, 200, 1e-10, 1000)

    batched = jax.jit(jax.vmap(one))(cs, u0)
    for i in range(len(cs)):
        alone = jax.jit(one)(cs[i], u0[i])
        np.testing.assert_allclose(np.asarray(batched[0][i]), np.asarray(alone[0]), rtol=0, atol=1e-14)
        assert int(batched[4][i]) == int(alone[4])
    assert int(batched[4][3]) == 1  # started at its optimum: one evaluation, whatever the others took
    assert len(set(np.asarray(batched[4]).tolist())) > 2


def test_a_problem_cut_off_by_the_evaluation_budget_has_no_values_after_it():
    """History after the budget is NaN, so that a flat tail cannot make it look converged."""
    u, j, gnorm, history, evals = solve(rosenbrock, [0.1, 0.9], steps=200, evals=8)
    assert int(evals) == 8 and gnorm > 1e-3
    k = int(np.isfinite(history).sum())
    assert 1 < k <= 8 and np.all(np.isnan(history[k:]))  # the start and one value per accepted step


def test_a_step_found_on_the_last_trial_is_taken():
    """A wall 3e-6 past the start: bisecting from t = 1, the first step with sufficient decrease is
    the search's last trial, where the slope is still steep. It is taken, not discarded for a
    stall (measured: u_0 from 0 to 1.9e-6, J from 0 to -1.9e-6)."""
    f = lambda u: -u[0] + 1e12 * jnp.maximum(0.0, u[0] - 3e-6) ** 2 + 0.0 * u[1]
    u, j, gnorm, history, evals = solve(f, [0.0, 0.5])
    assert 1e-6 < u[0] < 3.1e-6 and float(j) < -1e-6


def test_a_non_finite_gradient_is_not_a_kkt_point():
    """-sqrt(u_0) has an infinite slope at u_0 = 0. Masked to 0 (so that the direction stays
    finite), that gradient would make the start a KKT point; it is not taken for one, no point with
    a non-finite gradient is accepted, and the problem reports a stall (a history of NaN after its
    start), which the fronts do not count as converged."""
    f = lambda u: -jnp.sqrt(u[0]) + (u[1] - 0.5) ** 2
    u, j, gnorm, history, evals = solve(f, [0.0, 0.3])
    assert gnorm > 0.1 and np.all(np.isnan(history[1:])) and int(evals) > 1
