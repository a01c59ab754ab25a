"""Physical invariants of the quarter car and its controllers (MODEL.md sections 1-4)."""
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import afcjax
from afcjax.simulation import dopri
from afcjax.physics import model
from afcjax.physics.params import Params, Static

QUIET = {"disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0}
TIGHT = {"solver.rtol": 1e-10, "solver.atol": 1e-12}


def test_passive_energy_never_increases():
    """No inputs, body and wheel displaced: the stored + kinetic energy only decays."""
    static = Static("passive", road="flat", t_end=3.0)
    p = Params()
    y0 = model.initial_state(p, jnp.float64).at[model.ZS].set(0.05).at[model.VU].set(-0.3)
    grid = dopri.Grid(3.0, 3000, 1, 8)
    off = afcjax.physics.params.with_overrides(p, QUIET)
    sol = dopri.solve(model.vector_field(static), y0, off, grid=grid, observe=lambda t, y, dy, a: y,
                      breakpoints=jnp.asarray([jnp.inf]), rtol=1e-10, atol=1e-13, error_mask=model.ERROR_MASK)
    y = np.asarray(sol.traj)
    v = p.vehicle
    energy = (0.5 * v.ms0 * y[:, model.VS] ** 2 + 0.5 * v.mu * y[:, model.VU] ** 2
              + 0.5 * v.ks * (y[:, model.ZS] - y[:, model.ZU]) ** 2 + 0.5 * v.kt * y[:, model.ZU] ** 2)
    assert energy[0] > 1.0
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])
    assert energy[-1] < 0.01 * energy[0]


def test_pd_steady_sag_matches_closed_form():
    fc = 3500.0
    r = afcjax.simulate("pd", road="flat", overrides={**TIGHT, "disturbance.harmonic.on": 0.0})
    v, g = Params().vehicle, Params().gains
    kpd = g.ka * g.kp
    zu = -fc / v.kt
    zs = (v.ks * zu + kpd * 0.04 - fc) / (v.ks + kpd)
    assert abs(r.metrics.zs_final[0] - zs) < 1e-8


def test_ideal_loop_gives_analytic_closed_loop():
    """`ideal`: M^ zs'' = Ka (Kp e - Kd zs'), whatever the disturbances, payload and M^ (fixed)."""
    over = {**TIGHT, "vehicle.payload": 120.0, "afc.mass0": 200.0}
    r = afcjax.simulate("afc", loop="ideal", mass="fixed", overrides=over, trajectory_dt=0.01)
    g = Params().gains
    M = 200.0
    sol = solve_ivp(lambda t, x: [x[1], g.ka * (g.kp * (0.04 - x[0]) - g.kd * x[1]) / M], (0, 20), [0, 0],
                    t_eval=r.t, rtol=1e-12, atol=1e-14, method="DOP853")
    assert np.max(np.abs(r.traj["zs"][0] - sol.y[0])) < 1e-8


def test_afc_estimate_tracks_minus_S():
    """With M^ = m_s, the filtered estimate F^_d follows -S (every body force but F_a), taken from
    the independent reference model's states, and not F_d alone."""
    import reference

    over = {**TIGHT, "vehicle.payload": 100.0, "afc.mass0": 390.0, "disturbance.harmonic.freq": 0.5,
            "disturbance.road.height": 0.0}
    r = afcjax.simulate("afc", mass="fixed", overrides=over, trajectory_dt=0.001)
    _, g = reference.run_cached("afc", "filtered", "fixed", payload=100.0, M0=390.0, fh=0.5, a=0.0)
    u = -g["S"]  # F_a - m_s z_s'' = -S exactly when M^ = m_s; the filter should be its 5 ms low-pass
    a, h, tau = np.exp(-1e-3 / 0.005), 1e-3, 0.005
    q = np.zeros_like(u)  # the low-pass, exact for u linear between grid points
    for k in range(len(u) - 1):
        q[k + 1] = a * q[k] + (1 - a) * u[k] + (u[k + 1] - u[k]) * (1 - tau * (1 - a) / h)
    late = r.t > 4.0  # after the ~10 Hz wheel ring from the t = 0 steps has died out (3% damping)
    err = np.max(np.abs(r.traj["fhat"][0][late] - q[late]))
    assert err < 1e-3, err  # N: measured 6.9e-4 (the recursion's linear interpolation); the lag behind -S is 2.2 N
    assert np.max(np.abs(r.traj["fhat"][0][late] - u[late])) > 1.0
    fd = 3500.0 + 100.0 * np.sin(2 * np.pi * 0.5 * r.t[late])  # -S includes the payload's weight and the spring
    assert np.max(np.abs(r.traj["fhat"][0][late] - fd)) > 500.0


def test_payload_adds_inertia_and_weight_to_the_dynamics():
    """Passive car, step road at 0.5 s, 200 kg payload with and without its weight: z_s(t) against
    the exact solution of the linear 4-state system, x(t) = A^-1 (e^{A (t - t0)} - I) B u, built
    with m_s = 490 kg. The same formula with the payload's inertia left out misses by > 1 mm."""
    from scipy.linalg import expm

    v = Params().vehicle
    mp, h, t0 = 200.0, 0.02, 0.5
    base = {**TIGHT, **QUIET, "vehicle.payload": mp, "disturbance.road.height": h, "disturbance.road.onset": t0}
    r = afcjax.simulate("passive", road="step", t_end=3.0, trajectory_dt=0.001,
                        overrides={**base, "vehicle.payload_weight": [1.0, 0.0]})

    def exact(ms, w):
        A = np.array([[0, 1, 0, 0], [-v.ks / ms, -v.c / ms, v.ks / ms, v.c / ms], [0, 0, 0, 1],
                      [v.ks / v.mu, v.c / v.mu, -(v.ks + v.kt) / v.mu, -v.c / v.mu]])
        b_road = np.array([0, 0, 0, v.kt / v.mu]) * h
        b_weight = np.array([0, -w * mp * v.g / ms, 0, 0])
        step = lambda t, b: np.linalg.solve(A, (expm(A * t) - np.eye(4)) @ b) if t > 0 else np.zeros(4)
        return np.array([step(t, b_weight)[0] + step(t - t0, b_road)[0] for t in r.t])

    for row, w in ((0, 1.0), (1, 0.0)):
        err = np.max(np.abs(r.traj["zs"][row] - exact(v.ms0 + mp, w)))
        assert err < 1e-8, (w, err)
        assert np.max(np.abs(r.traj["zs"][row] - exact(v.ms0, w))) > 1e-3


def test_fast_sine_matches_numpy():
    """afcjax.physics.trig.sin2pi (fused polynomial) against numpy's sin, in cycles, over a sweep's range."""
    from afcjax.physics.trig import cos2pi, sin2pi

    s = np.concatenate([np.linspace(-3, 3, 20001), np.random.default_rng(1).uniform(0, 400, 20000),
                        [0.25, 0.5, 0.75, -0.25, 1e-9]])
    ref = np.sin(2 * np.pi * (s - np.round(s)))  # numpy reduced the same exact way
    assert np.max(np.abs(np.asarray(sin2pi(jnp.asarray(s))) - ref)) < 1e-15
    assert np.max(np.abs(np.asarray(cos2pi(jnp.asarray(s))) - np.cos(2 * np.pi * (s - np.round(s))))) < 1e-15
    s32 = s.astype(np.float32)
    f32 = sin2pi(jnp.asarray(s32))
    ref32 = np.sin(2 * np.pi * (s32.astype(float) - np.round(s32.astype(float))))  # same float32 inputs
    assert f32.dtype == jnp.float32 and np.max(np.abs(np.asarray(f32) - ref32)) < 1e-6


@pytest.mark.parametrize("controller", ["passive", "pd", "afc"])
def test_the_tyre_carries_f_st_whatever_the_controller(controller):
    """F_st (model.wheel_load, the normaliser of every tyre load) against a simulated run: once the car has
    settled on a flat road, the contact force (m_s0 + m_u) g + k_t (z_r - z_u) is the weight with the payload
    plus the constant force, whatever the actuator does (its force acts between body and wheel)."""
    over = {"vehicle.payload": 150.0, "disturbance.harmonic.on": 0.0, "disturbance.constant.force": 3500.0}
    r = afcjax.simulate(controller, road="flat", t_end=20.0, trajectory_dt=0.01, overrides=over)
    v = r.params.vehicle
    contact = (v.ms0 + v.mu) * v.g + v.kt * (np.asarray(r.traj["zr"])[0, -1] - np.asarray(r.traj["zu"])[0, -1])
    f_st = (290.0 + 150.0 + 59.0) * 9.81 + 3500.0
    assert float(np.squeeze(model.wheel_load(r.params))) == pytest.approx(f_st, rel=1e-15)
    assert float(np.squeeze(contact)) == pytest.approx(f_st, rel=1e-6)
