"""Trade-off fronts (afcjax.analysis.front, docs/MODEL.md 9.4) against independent references: the spectral
metrics of a fresh spectral.analyse call, a brute-force grid over the same two gains, the same
problems solved one at a time, and a hand-checked dominance rule."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from afcjax.simulation import core
from afcjax.analysis import front as Fr, spectral
from afcjax.physics import params as P

BASE = {"disturbance.road.gd0": float(P.class_gd0(2)), "disturbance.road.speed": 20.0,
        "disturbance.constant.on": 0.0, "disturbance.harmonic.on": 0.0}
PAYLOADS = [0.0, 300.0]
KNOBS = (Fr.Knob("gains.kp", 0.3, 1e-3, 30.0, True), Fr.Knob("gains.kd", 0.05, 1e-3, 5.0, True))
SETTINGS = Fr.Settings(objectives=("spectral_aw", "spectral_tyre_load_rms"),
                       limits=(("spectral_travel_rms", 0.0104), ("spectral_force_rms", 3300.0)), steps=60)


def _front(knobs=KNOBS, settings=SETTINGS, controller="pd"):
    static = P.Static(controller, "filtered", "fixed", "bump_hole", 20.0, 1e-3)
    p, _ = core.batch_params({**BASE, "vehicle.payload": PAYLOADS})
    return Fr.Front(core.finalize_static(static, p), p, knobs, settings, bucket=4)


@pytest.fixture(scope="module")
def pd_front():
    fr = _front()
    W = Fr.weight_vectors(2, 4)
    a, f, ideal, nadir = fr.anchors_and_front(W)
    return fr, W, a, f, ideal, nadir


def test_knob_maps_its_bounds_onto_the_unit_box():
    for k in (Fr.Knob("gains.kp", 0.3, 1e-3, 30.0, True), Fr.Knob("gains.c_gnd", 0.0, -2500.0, 2500.0, False)):
        x = np.array([k.lo, k.init, k.hi])
        u = k.to_unit(x)
        assert u[0] == pytest.approx(0.0, abs=1e-15) and u[2] == pytest.approx(1.0, rel=1e-14)
        np.testing.assert_allclose(np.asarray(k.from_unit(u)), x, rtol=1e-13, atol=1e-12)


def test_weight_vectors_are_the_simplex_lattice():
    W2 = Fr.weight_vectors(2, 5)
    np.testing.assert_allclose(W2, [[1, 0], [0.75, 0.25], [0.5, 0.5], [0.25, 0.75], [0, 1]], atol=1e-15)
    W3 = Fr.weight_vectors(3, 10)  # h = 3: C(5, 2) = 10 vectors
    assert W3.shape == (10, 3) and np.allclose(W3.sum(1), 1) and len({tuple(r) for r in W3}) == 10
    assert np.all(np.isin(np.round(3 * W3), [0, 1, 2, 3]))


def test_front_values_equal_a_fresh_spectral_call(pd_front):
    """A point's objectives and limits are those of spectral.analyse at its gains (mean and worst)."""
    fr, W, a, f, *_ = pd_front
    G = fr.gains(f["u"])
    for i in (0, len(W) - 1):
        m = spectral.analyse("pd", overrides={**BASE, "vehicle.payload": PAYLOADS, "gains.kp": G[i, 0],
                                              "gains.kd": G[i, 1]}, road="rational")
        np.testing.assert_allclose(f["F"][i], [m.spectral_aw.mean(), m.spectral_tyre_load_rms.mean()], rtol=1e-10)
        np.testing.assert_allclose(f["L"][i], [m.spectral_travel_rms.max(), m.spectral_force_rms.max()], rtol=1e-9)


def test_batched_problems_equal_the_same_problems_one_at_a_time(pd_front):
    """From the file's own (cold) start, the vmapped solve of every problem against each problem
    solved alone."""
    fr, W, a, f, ideal, nadir = pd_front
    cold = fr.solve(fr.starts()[0], W, ideal, nadir, False)
    one = jax.jit(fr.run_one)  # the same problem from the same start, unbatched
    for i in (1, 2):
        u, j, *_ = one(jnp.asarray(cold["start"][i]), jnp.asarray(W[i]), jnp.asarray(ideal), jnp.asarray(nadir), False,
                         jnp.full(2, jnp.inf))
        assert np.abs(cold["start"][i] - cold["u"][i]).max() > 0.05  # a solve that had to travel
        # J is flat at the optimum and noisy at about 1e-10 relative (the Lyapunov solves), so where
        # each solve stops on that noise, u agrees less closely than J (measured 2.8e-7 and 1.4e-7;
        # J 1e-10 and 2.5e-10)
        np.testing.assert_allclose(np.asarray(u), cold["u"][i], rtol=0, atol=5e-7)
        np.testing.assert_allclose(float(j), cold["J"][i], rtol=1e-8)


def test_weights_do_not_recompile(pd_front):
    """Weights, ideal and nadir points are arguments: a new set of the same shape reuses the program."""
    fr, W, a, f, ideal, nadir = pd_front
    before = fr.run._cache_size()
    fr.solve(np.full(2, 0.5), W[::-1] * 0.9 + 0.05, ideal * 0.99, nadir * 1.01, False)
    assert fr.run._cache_size() == before


def _cheb(F, w, ideal, nadir, L, s):
    """The file's objective in numpy, written from docs/MODEL.md 9.4 (independent of afcjax.analysis.front)."""
    f = (F - ideal) / (nadir - ideal)
    cheb = s.temperature * np.logaddexp.reduce(w * f / s.temperature, axis=-1)
    bounds = np.array([b for _, b in s.limits])
    broken = np.maximum(L / (bounds * (1 - 1e-3)) - 1.0, 0.0)
    return cheb + s.augmentation * (w * f).sum(-1) + s.penalty * (broken**2).sum(-1)


def test_front_point_beats_a_brute_force_grid(pd_front):
    """On PD's two gains, each front point's objective is no worse than the best of a 41 x 41 grid
    over the same unit box (the same ideal and nadir points)."""
    fr, W, a, f, ideal, nadir = pd_front
    g = np.linspace(0, 1, 41)
    U = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    F, L, ok = fr.metrics(U)
    assert ok.mean() > 0.9  # the stiffest corner's loops fail the stability check; they cost FAILED_COST
    for i in range(1, len(W) - 1):
        with np.errstate(invalid="ignore"):  # a failed loop's metrics are not numbers: masked out by ok
            grid = np.where(ok, _cheb(F, W[i], ideal, nadir, L, SETTINGS), np.inf)
        mine = _cheb(f["F"][i], W[i], ideal, nadir, f["L"][i], SETTINGS)
        assert mine == pytest.approx(f["J"][i], rel=1e-9)  # the numpy objective is the solver's
        assert mine <= grid.min() + 1e-9 * abs(grid.min()), (i, mine, grid.min())


def test_no_point_gains_from_another_points_gains(pd_front):
    """After the exchange, each point's objective (the independent numpy one) is no worse than that
    of any other point's parameters under its weights."""
    fr, W, a, f, ideal, nadir = pd_front
    for i in range(len(W)):
        others = _cheb(f["F"], W[i], ideal, nadir, f["L"], SETTINGS)
        assert others[i] <= others.min() * (1 + 1e-9), (i, others)


def test_exchange_frees_a_point_stuck_away_from_its_optimum(pd_front):
    """Point 1 put where the tyre-load anchor ended, as a solve stuck at a poor local optimum would
    leave it: the exchange solves it again from a neighbour's optimum, to the front's own J, and
    leaves no point worse."""
    fr, W, a, f, ideal, nadir = pd_front
    stuck = {k: np.array(v) for k, v in f.items() if k != "seed"}
    F, L, _ = fr.metrics(a["u"][1:2])
    stuck["u"][1], stuck["F"][1], stuck["L"][1] = a["u"][1], F[0], L[0]
    stuck["J"][1] = _cheb(F[0], W[1], ideal, nadir, L[0], SETTINGS)
    assert stuck["J"][1] > f["J"][1] * 1.05  # stuck well above the optimum
    out = fr.exchange(stuck, W, ideal, nadir)
    assert out["seed"][1] in (0, 2) and out["solves"][1] == 2
    assert out["J"][1] == pytest.approx(f["J"][1], rel=1e-9)
    untouched = out["seed"] < 0
    np.testing.assert_array_equal(out["u"][untouched], stuck["u"][untouched])
    # the exchange's own numpy ranking agrees with the independent objective
    assert _cheb(out["F"][1], W[1], ideal, nadir, out["L"][1], SETTINGS) == pytest.approx(out["J"][1], rel=1e-9)


def test_an_anchor_a_front_point_beats_is_solved_again_from_it(pd_front):
    """The comfort anchor put at the road-holding anchor's parameters, as a stuck solve would leave
    it, and the front solved under the ideal point that makes: settle solves the anchor again from
    the front point best on a_w, back to its own optimum, and the front, solved again under the
    restored ideal point, comes back to the points of the front solved under the right one."""
    fr, W, a, f, ideal, nadir = pd_front
    F0 = fr.scale(fr.starts()[:1])
    stuck = {k: np.array(v) for k, v in a.items()}
    for key in ("u", "F", "L", "J"):
        stuck[key][0] = stuck[key][1] if key != "J" else stuck["F"][1, 0] / F0[0]
    bad_ideal, bad_nadir = Fr.ideal_and_nadir(stuck["F"])
    bad = fr.exchange(fr.solve(f["u"], W, bad_ideal, bad_nadir, False), W, bad_ideal, bad_nadir)
    assert np.abs(bad["F"] / f["F"] - 1).max() > 1e-3  # the wrong ideal point puts the points elsewhere
    a2, f2, ideal2, nadir2 = fr.settle(stuck, bad, W, bad_ideal, bad_nadir, F0)
    assert a2["J"][0] == pytest.approx(a["J"][0], rel=1e-9)
    best_aw = np.where(bad["ok"], bad["F"][:, 0] / F0[0] + Fr.penalty(bad["L"], fr.settings), np.inf)
    assert a2["seed"][0] == np.argmin(best_aw) and a2["solves"][0] >= 2  # started from that point
    assert a2["seed"][1] == -1 and a2["solves"][1] == 1  # the road-holding anchor was not beaten
    np.testing.assert_allclose(ideal2, ideal, rtol=1e-9)
    np.testing.assert_allclose(nadir2, nadir, rtol=3e-8)  # the tyre load at the comfort optimum (measured 1.6e-8)
    # the same points as the front solved under the right ideal point (measured 8.2e-10 on one CPU,
    # 5.4e-9 on another, whose vector maths rounds differently: the comfort end's optimum is flat). J
    # normalises F by this front's narrow span (a_w within 2e-4, tyre load 0.4 %) from the ideal
    # point, so F's few 1e-9 become about 1e-7 in J (below 1e-7 on one CPU, 1.4e-7 on the other);
    # the wrong ideal point above moved F by more than 1e-3
    np.testing.assert_allclose(f2["F"], f["F"], rtol=2e-8)
    np.testing.assert_allclose(f2["J"], f["J"], rtol=0, atol=5e-7)


def test_started_from_names_the_point_numbers():
    """Seeds are front indices; front.csv numbers the anchors first, so front index j is point m + j."""
    from afcjax.reports.front_report import started_from

    got = started_from(np.array([2, -1]), np.array([-1, 0, 3, -1]))
    assert got.isna().tolist() == [False, True, True, False, False, True]
    assert got.dropna().tolist() == [4, 2, 5]


def test_ideal_point_bounds_the_front(pd_front):
    fr, W, a, f, ideal, nadir = pd_front
    assert np.all(f["F"][f["ok"]] >= ideal - 1e-6 * np.abs(ideal))
    assert np.all(nadir >= ideal)


def test_nondominated_by_hand():
    F = np.array([[1.0, 5.0], [2.0, 3.0], [2.5, 3.5], [4.0, 1.0], [0.5, 0.5], [3.0, 3.0]])
    feasible = np.array([True, True, True, True, False, True])
    # row 4 dominates everything but is infeasible; row 2 is dominated by row 1, row 5 by row 1 too
    np.testing.assert_array_equal(Fr.nondominated(F, feasible), [True, True, False, True, False, False])
    # ties: equal rows do not dominate each other
    np.testing.assert_array_equal(Fr.nondominated(np.ones((2, 2)), np.ones(2, bool)), [True, True])


def test_points_that_break_a_limit_are_infeasible_and_off_the_front(pd_front):
    """The stiffest corner of the box drives the force RMS far past 3.3 kN: infeasible, so never
    non-dominated, although its tyre load is the lowest of the set."""
    fr, *_ = pd_front
    U = np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 1.0], [0.0, 1.0]])
    F, L, ok = fr.metrics(U)
    feasible = Fr.feasible(L, ok, SETTINGS.limits)
    assert L[2, 1] > 3300 and not feasible[2] and feasible[0]
    nd = Fr.nondominated(F, feasible)
    assert not nd[~feasible].any() and nd.any()


def test_passive_damping_has_a_gradient_although_its_force_is_zero():
    """The passive car's force RMS is exactly 0: a force limit must not turn the gradient in c into
    NaN (sqrt at 0). The objective's derivative equals a central difference."""
    static = P.Static("passive", "filtered", "fixed", "bump_hole", 20.0, 1e-3)
    p, _ = core.batch_params({**BASE, "vehicle.payload": PAYLOADS})
    knobs = (Fr.Knob("vehicle.c", 3000.0, 300.0, 30000.0, True),)
    J = Fr.objective(Fr.evaluator(core.finalize_static(static, p), p, knobs), SETTINGS)
    args = (jnp.array([1.0, 0.0]), jnp.zeros(2), jnp.ones(2), False, jnp.full(2, jnp.inf))
    f = jax.jit(lambda u: J(u, *args)[0])
    g = jax.jit(jax.grad(f))(jnp.array([0.4]))
    h = 1e-5
    fd = (f(jnp.array([0.4 + h])) - f(jnp.array([0.4 - h]))) / (2 * h)
    assert np.isfinite(float(g[0])) and float(g[0]) == pytest.approx(float(fd), rel=1e-6)


FILE = """name: tiny_front
controller: hook
base:
  disturbance:
    constant: {on: 0}
    harmonic: {on: 0}
    road: {class: C, speed: 20}
tune:
  c_sky: {init: 2500, bounds: [100, 20000]}
  c_gnd: {init: 0, bounds: [-1000, 1000]}
batch:
  axes:
    vehicle.payload: [150]
front:
  objectives: [spectral_aw, spectral_tyre_load_rms]
  limits: {spectral_force_rms: 3300}
  weights: 3
  validate:
    base: {tyre: {unilateral: 1}}
    axes: {vehicle.payload: [0, 400]}
    t_end: 8
    road_lines: 4
optimizer: {steps: 8}
"""


def test_front_file_end_to_end(tmp_path, capsys):
    """`afcjax tune FILE` with front:: exit 0, the outputs, the points' metrics and one validation
    scenario equal to fresh calls (signed c_gnd in linear space)."""
    import pandas as pd

    from afcjax import tune

    (tmp_path / "f.yaml").write_text(FILE)
    rc = tune.main([str(tmp_path / "f.yaml"), "--out", str(tmp_path / "out"), "--quiet"])
    assert rc == 0, capsys.readouterr().err
    for name in ("front.csv", "nondominated.csv", "front.png", "history.csv"):
        assert (tmp_path / "out" / name).stat().st_size > 0
    f = pd.read_csv(tmp_path / "out" / "front.csv")
    assert list(f.kind) == ["anchor", "anchor", "front", "front", "front"]
    assert (f.solves >= 1).all() and set(f.started_from.dropna()) <= set(f.point[f.kind == "front"])
    assert (f.started_from.notna() <= (f.solves > 1)).all()  # a point started elsewhere was solved again
    assert (f.c_gnd.between(-1000, 1000)).all() and (f.c_gnd != 0).any()
    row = f.iloc[3]
    over = {**{k: v for k, v in (("disturbance.constant.on", 0.0), ("disturbance.harmonic.on", 0.0),
                                 ("disturbance.road.gd0", float(P.class_gd0(2))), ("disturbance.road.speed", 20.0))},
            "gains.c_sky": row.c_sky, "gains.c_gnd": row.c_gnd}
    m = spectral.analyse("hook", overrides={**over, "vehicle.payload": 150.0}, road="rational")
    assert row.spectral_aw == pytest.approx(m.spectral_aw[0], rel=1e-7)  # front.csv keeps 8 digits
    assert row.spectral_tyre_load_rms == pytest.approx(m.spectral_tyre_load_rms[0], rel=1e-7)
    r = core.simulate("hook", road="iso8608", t_end=8.0, ride=True, road_lines=4,
                      overrides={**over, "tyre.unilateral": 1.0, "vehicle.payload": [0.0, 400.0]})
    assert row.val_aw == pytest.approx(r.metrics.aw.mean(), rel=1e-7)
    assert row.val_failed == 0 and row.val_scenarios == 2


def test_epsilon_constraint_beats_the_grid_under_the_same_cap(pd_front):
    """best_under_caps: the least mean a_w with the mean tyre load capped (and the file's limits),
    against the best grid point of PD's two gains that keeps the same cap and limits; the cap is
    data, so the same program runs it."""
    fr = pd_front[0]
    g = np.linspace(0, 1, 41)
    U = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    F, L, ok = fr.metrics(U)
    cap = float(np.quantile(F[ok, 1], 0.3))  # a cap that binds: 70% of the grid breaks it
    keep = ok & Fr.feasible(L, ok, SETTINGS.limits) & (F[:, 1] <= cap * (1 - Fr.LIMIT_MARGIN))
    before = fr.run._cache_size()
    best = fr.best_under_caps("spectral_aw", {"spectral_tyre_load_rms": cap})
    assert fr.run._cache_size() == before
    assert best["feasible"][0] and best["F"][0, 1] <= cap
    assert best["F"][0, 0] <= F[keep, 0].min() * (1 + 1e-9)
    # seeded also from the grid's best feasible point: solved from it as well, and no worse than it
    seed = U[keep][np.argmin(F[keep, 0])][None]
    starts = []
    solve = fr.solve
    fr.solve = lambda u0, *args: starts.append(np.asarray(u0)) or solve(u0, *args)
    try:
        seeded = fr.best_under_caps("spectral_aw", {"spectral_tyre_load_rms": cap}, seed)
    finally:
        del fr.solve
    assert len(starts) == 1 and len(starts[0]) == len(fr.starts()) + 1 and np.array_equal(starts[0][-1], seed[0])
    assert seeded["feasible"][0] and seeded["F"][0, 0] <= F[keep, 0].min() * (1 + 1e-9)
