"""The integrator alone, on problems with exact solutions."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.linalg import expm

from afcjax.simulation import dopri

M = np.array([[0.0, 1.0], [-40.0, -0.8]])  # a lightly damped oscillator, y' = M y
Y0 = np.array([1.0, 0.0])
T = 2.0


def linear(t, y, args):
    return jnp.asarray(M) @ y


def run(rtol, atol, h_max=jnp.inf, n=200, breakpoints=(jnp.inf,), **kw):
    grid = dopri.Grid(T, n, 1, 8)
    f = jax.jit(lambda rt, at, hm: dopri.solve(
        linear, jnp.asarray(Y0), None, grid=grid, observe=lambda t, y, dy, a: y,
        breakpoints=jnp.asarray(breakpoints), rtol=rt, atol=at, h_max=hm, max_steps=100_000, **kw))
    return f(rtol, atol, h_max)


def exact(t):
    return np.stack([expm(M * ti) @ Y0 for ti in t])


def test_fixed_step_fifth_order():
    """Huge tolerances accept every step, so h_max fixes the step: the error falls as h^5."""
    hs = np.array([0.02, 0.01, 0.005, 0.0025])
    errs = []
    for h in hs:
        sol = run(1e10, 1e10, h_max=h, h0=h)
        assert int(sol.n_accepted) == int(round(T / h))
        # f calls: f(0), 6 new stages per step (FSAL), and f afresh after landing on t_end
        assert int(sol.n_rhs) == 6 * int(round(T / h)) + 2
        errs.append(np.max(np.abs(np.asarray(sol.y) - exact([T])[0])))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 4.6 < slope < 5.4, (slope, errs)


def test_dense_output_on_grid():
    sol = run(1e-10, 1e-12)
    t = np.linspace(0, T, 201)
    assert np.max(np.abs(np.asarray(sol.traj) - exact(t))) < 1e-8


@pytest.mark.parametrize("rtol", [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9])
def test_adaptive_error_within_tolerance(rtol):
    sol = run(rtol, rtol * 1e-3)
    t = np.linspace(0, T, 201)
    err = np.max(np.abs(np.asarray(sol.traj) - exact(t)))
    assert err <= 100 * rtol * np.max(np.abs(exact(t)))


def test_adaptive_error_monotone():
    t = np.linspace(0, T, 201)
    errs = [np.max(np.abs(np.asarray(run(r, r * 1e-3).traj) - exact(t))) for r in 10.0 ** -np.arange(4, 10)]
    assert all(a > b for a, b in zip(errs, errs[1:])), errs


def test_breakpoint_is_landed_on():
    """A step never crosses a breakpoint: a kink at t=0.777 in the forcing is resolved exactly."""
    tb = 0.777

    def kinked(t, y, args):
        return jnp.stack([jnp.where(t >= tb, 1.0, 0.0)])

    grid = dopri.Grid(T, 10, 0, 8)
    sol = dopri.solve(kinked, jnp.zeros(1), None, grid=grid, observe=lambda t, y, dy, a: y,
                      breakpoints=jnp.asarray([tb]), rtol=1e-6, atol=1e-9)
    assert abs(float(sol.y[0]) - (T - tb)) < 1e-12


def test_periodic_update_map():
    """Zero-order hold: y' = u, u held and reset to k at t_k = k*0.1; exact sum of k*0.1."""
    def f(t, y, args):
        return jnp.stack([y[1], 0.0 * y[1]])

    def update(t, y, args):
        return y.at[1].set(jnp.round(t / 0.1))

    grid = dopri.Grid(1.0, 10, 0, 4)
    sol = dopri.solve(f, jnp.zeros(2), None, grid=grid, observe=lambda t, y, dy, a: y,
                      breakpoints=jnp.asarray([jnp.inf]), rtol=1e-8, atol=1e-10, period=0.1, update=update)
    assert abs(float(sol.y[0]) - 0.1 * sum(range(10))) < 1e-10


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_step_controller_takes_scipy_rk45s_steps(rtol):
    """scipy's RK45 is the same Dormand-Prince pair with the same controller (RMS norm on
    max(|y0|, |y1|), safety 0.9, exponent -1/5, factors in [0.2, 10]). From the same first step
    it must accept and reject exactly the same steps (measured: 63/9, 159/10, 405/11)."""
    from scipy.integrate import RK45

    atol, h0 = rtol * 1e-3, 1e-3
    ref = RK45(lambda t, y: M @ y, 0.0, Y0, T, rtol=rtol, atol=atol, first_step=h0)
    steps = 0
    while ref.status == "running":
        ref.step()
        steps += 1
    rejected = (ref.nfev - 1) // 6 - steps  # 6 new stages per attempt after the first f
    sol = dopri.solve(linear, jnp.asarray(Y0), None, grid=dopri.Grid(T, 1, 0, 2), observe=lambda t, y, dy, a: y,
                      breakpoints=jnp.asarray([jnp.inf]), rtol=rtol, atol=atol, h0=h0)
    assert (int(sol.n_accepted), int(sol.n_rejected)) == (steps, rejected)
    assert np.max(np.abs(np.asarray(sol.y) - ref.y)) < 1e-9  # measured 8.5e-11 at rtol 1e-6


def test_rhs_counter_equals_the_calls_to_f():
    """n_rhs against a count kept by f itself (a host callback on every evaluation), on a run with
    rejected steps and two breakpoint landings, where the fresh evaluation after a landing counts."""
    from jax.experimental import io_callback

    calls = [0]

    def bump(t):
        calls[0] += 1
        return np.zeros((), np.float64)

    def counted(t, y, args):
        z = io_callback(bump, jax.ShapeDtypeStruct((), jnp.float64), t.sum(), ordered=True)
        return jnp.asarray(M) @ y + z

    grid = dopri.Grid(T, 10, 0, 8)
    sol = dopri.solve(counted, jnp.asarray(Y0), None, grid=grid, observe=lambda t, y, dy, a: y,
                      breakpoints=jnp.asarray([0.3, 1.1]), rtol=1e-8, atol=1e-10)
    assert int(sol.n_rejected) > 0 and int(sol.n_accepted) > 50
    assert int(sol.n_rhs) == calls[0]


def test_status_max_steps_and_diverged():
    grid = dopri.Grid(T, 10, 0, 8)
    kw = dict(grid=grid, observe=lambda t, y, dy, a: y, breakpoints=jnp.asarray([jnp.inf]), rtol=1e-9, atol=1e-12)
    assert int(dopri.solve(linear, jnp.asarray(Y0), None, max_steps=20, **kw).status) == dopri.MAX_STEPS
    blowup = lambda t, y, a: y**2
    sol = dopri.solve(blowup, jnp.ones(2), None, diverged=lambda t, y, dy, a: jnp.abs(y[0]) > 1e3, **kw)
    assert int(sol.status) == dopri.DIVERGED


def test_forward_mode_gradient_matches_finite_difference():
    """d y(T) / d k for y'' = -k y, through the adaptive while loop, against central differences."""
    def final(k):
        f = lambda t, y, a: jnp.stack([y[1], -a * y[0]])
        grid = dopri.Grid(T, 10, 0, 8)
        return dopri.solve(f, jnp.asarray(Y0), k, grid=grid, observe=lambda t, y, dy, a: y,
                           breakpoints=jnp.asarray([jnp.inf]), rtol=1e-11, atol=1e-13).y[0]

    k = 40.0
    g = jax.jacfwd(final)(k)
    exact_g = -T * np.sin(np.sqrt(k) * T) / (2 * np.sqrt(k))  # d/dk cos(sqrt(k) T)
    assert abs(float(g) - exact_g) < 1e-7


def test_error_mask_selects_rows_wherever_they_are():
    """A fast quadrature row left out of the error norm gives the same steps whether it sits
    between the dynamic rows (non-contiguous mask) or after them (contiguous), and fewer steps
    than when the norm covers it."""
    def run_with(order, masked=True):
        def f(t, y, args):
            x, v = y[order.index("x")], y[order.index("v")]
            d = {"x": v, "v": -40.0 * x - 0.8 * v, "q": x * x + 50.0 * jnp.sin(400.0 * t)}
            return jnp.stack([d[k] for k in order])
        y0 = jnp.asarray([{"x": 1.0, "v": 0.0, "q": 0.0}[k] for k in order])
        grid = dopri.Grid(T, 10, 0, 8)
        sol = dopri.solve(f, y0, None, grid=grid, observe=lambda t, y, dy, a: y[:1],
                          breakpoints=jnp.asarray([jnp.inf]), rtol=1e-8, atol=1e-11,
                          error_mask=tuple(k != "q" or not masked for k in order))
        return {k: float(sol.y[i]) for i, k in enumerate(order)}, int(sol.n_accepted), int(sol.n_rejected)

    a, b = run_with(("x", "q", "v")), run_with(("x", "v", "q"))
    assert a[1:] == b[1:]
    for k in "xvq":
        assert a[0][k] == pytest.approx(b[0][k], rel=1e-13, abs=1e-15)
    assert a[0]["x"] == pytest.approx(exact([T])[0][0], abs=1e-6)
    assert run_with(("x", "q", "v"), masked=False)[1] > 2 * a[1]
