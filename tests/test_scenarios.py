"""Scenarios by index (afcjax.files.scenarios) and the checks that run on them without building the grid."""
import tracemalloc

import numpy as np
import pytest

from afcjax.files import checks, io, sweepfile
from afcjax.physics import params as P
from afcjax.files.scenarios import Space, permute_index


def test_grid_index_matches_meshgrid():
    axes = {"a": np.array([0.0, 1.0, 2.0]), "b": np.array([10.0, 20.0]), "c": np.array([5.0, 6.0, 7.0, 8.0])}
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    s = Space(axes, None)
    assert s.n == 24
    for lo, hi in ((0, 24), (5, 13), (23, 24)):
        cols = s.columns(lo, hi)
        for k, m in zip(axes, mesh):
            np.testing.assert_array_equal(cols[k], m.reshape(-1)[lo:hi])


@pytest.mark.parametrize("n", [1, 2, 3, 7, 64, 1000, 4097])
def test_permutation_is_a_bijection(n):
    p = permute_index(np.arange(n), n, (5, 2))
    np.testing.assert_array_equal(np.sort(p), np.arange(n))


def test_draws_do_not_depend_on_chunking():
    """Scenario i's values are a function of (seed, i): any split into chunks gives the same table."""
    for method in ("lhs", "random"):
        s = Space({}, dict(n=10_000, method=method, seed=7, ranges={"x": (0.0, 1.0), "y": (-2.0, 2.0)}))
        whole = s.all()
        cuts = [0, 1, 4095, 4097, 8191, 9999, 10_000]
        parts = [s.columns(lo, hi) for lo, hi in zip(cuts, cuts[1:])]
        for k in whole:
            np.testing.assert_array_equal(np.concatenate([p[k] for p in parts]), whole[k])
        np.testing.assert_array_equal(s.at([9000, 3])["y"], whole["y"][[9000, 3]])
        assert whole["x"].min() >= 0 and whole["x"].max() < 1 and whole["y"].min() >= -2


def test_lhs_fills_every_stratum_of_every_axis_and_axes_are_not_aligned():
    n = 1000
    s = Space({}, dict(n=n, method="lhs", seed=1, ranges={"x": (0.0, 1.0), "y": (0.0, 1.0)}))
    c = s.all()
    for k in c:
        np.testing.assert_array_equal(np.sort(np.floor(c[k] * n).astype(int)), np.arange(n))
    assert abs(np.corrcoef(c["x"], c["y"])[0, 1]) < 0.1  # independent permutations per axis


def test_huge_grid_loads_and_slices_in_bounded_memory(tmp_path):
    """10^10 scenarios: refused without --force; with it, loading, checking and the last chunk
    stay in a few MB (the mesh alone would be 149 GiB)."""
    f = tmp_path / "huge.yaml"
    f.write_text("name: huge\ncontrollers: [pd, {controller: afc, loop: ideal}]\naxes:\n"
                 "  vehicle.payload: {linspace: [0, 500, 100000]}\n  actuator.tau: {linspace: [0, 0, 100000]}\n")
    with pytest.raises(io.FileError, match="--force"):
        sweepfile.load(f)
    tracemalloc.start()
    spec = sweepfile.load(f, force=True)
    last = spec.columns(spec.n_scenarios() - 3, spec.n_scenarios())
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert spec.n_scenarios() == 10**10
    np.testing.assert_array_equal(last["vehicle.payload"], [500.0] * 3)
    assert peak < 50e6, peak


def test_first_broken_scenario_is_found_without_the_grid():
    """A two-axis constraint on a grid whose other axes are large: the first broken scenario is the
    same one a full expansion finds."""
    axes = {"vehicle.payload": np.arange(7.0), "afc.mass_min": np.array([100.0, 300.0, 500.0]),
            "gains.kp": np.linspace(0.1, 1, 5), "afc.mass_max": np.array([900.0, 400.0])}
    space = Space(axes, None)
    case = checks.Case("afc", P.Static("afc"), {}, "controllers[0]")
    broken = checks.first_broken(space, case)
    full = space.all()
    expected = int(np.argmax(full["afc.mass_min"] >= full["afc.mass_max"]))
    assert broken.scenario == expected == 21  # mass_min 500 (index 2), mass_max 400 (index 1)
    assert broken.key == "axes.afc.mass_min" and "afc.mass_max=400" in broken.message
    assert checks.first_broken(space, case._replace(static=P.Static("afc", mass="fixed"))) is None  # no clamp read


def test_unused_parameters_are_warned_per_controller():
    space = Space({"afc.Ts": np.array([0.001, 0.002]), "gains.A": np.array([100.0, 600.0])}, None)
    cases = [checks.Case("pd", P.Static("pd"), {}, "controllers[0]"),
             checks.Case("afc", P.Static("afc", loop="filtered", mass="ilc"), {}, "controllers[1]"),
             checks.Case("afc_s", P.Static("afc", loop="sampled", mass="fixed"), {}, "controllers[2]")]
    w = checks.unused(space, cases)
    said = {(m.split(" is swept")[0], m.split("controller ")[1].split(" ")[0]) for m in w}
    assert said == {("afc.Ts", "'pd'"), ("gains.A", "'pd'"), ("afc.Ts", "'afc'"), ("gains.A", "'afc_s'")}


def test_integer_parameters_draw_integers_evenly():
    """A seed drawn from [0, 9] by LHS takes each integer exactly n/10 times (each stratum maps into one)."""
    s = Space({}, dict(n=1000, method="lhs", seed=3, ranges={"disturbance.road.seed": (0.0, 9.0),
                                                             "vehicle.payload": (0.0, 1.0)}))
    seeds = s.all()["disturbance.road.seed"]
    assert np.array_equal(np.bincount(seeds.astype(int)), np.full(10, 100)) and np.all(seeds == np.round(seeds))
    assert len(np.unique(s.all()["vehicle.payload"])) == 1000  # a real parameter still draws reals
