"""Random roads and ride metrics (MODEL.md 8.1-8.2): road statistics, the Wk weighting, class
scaling, lift-off, and the passive response against the independent scipy reference."""
import functools

import jax.numpy as jnp
import numpy as np
import pytest
import reference
from scipy.signal import welch

import afcjax
from afcjax.simulation import dopri
from afcjax.physics import ride, roads
from afcjax.physics.params import Road, class_gd0

TIGHT = {"solver.rtol": 1e-9, "solver.atol": 1e-12}


def lines(seed=0, gd0=256e-6, waviness=2.0, m=16):
    n, a, ph = roads.iso_lines(Road(seed=jnp.float64(seed), gd0=jnp.float64(gd0), waviness=jnp.float64(waviness)), m)
    return tuple(np.asarray(v).ravel() for v in (n, a, ph))


def realise(seed, waviness=2.0, length=20_000.0, dx=0.05):
    """z(x) over `length` m in numpy: the sum of sines written out (not afcjax's Clenshaw form)."""
    n, a, ph = lines(seed, waviness=waviness)
    x = np.arange(0.0, length, dx)
    z = np.zeros_like(x)
    for ni, ai, pi in zip(n, a, ph):
        z += ai * np.sin(2 * np.pi * (ni * x + pi))
    return x, z


def psd_integral(gd0, w, lo=roads.N_MAX / 2**roads.BANDS, hi=roads.N_MAX):
    n0 = roads.N0
    if w == 1:
        return gd0 * n0 * np.log(hi / lo)
    return gd0 * n0**w * (hi ** (1 - w) - lo ** (1 - w)) / (1 - w)


@pytest.mark.parametrize("w", [2.0, 3.0])
def test_road_variance_and_slope_over_20_km(w):
    x, z = realise(seed=7, waviness=w)
    assert abs(z.var() / psd_integral(256e-6, w) - 1) < 0.02
    # one-third-octave band powers from a Welch PSD; their slope on log-log axes is -w
    f, pxx = welch(z, fs=1 / 0.05, nperseg=2**16)
    centres = 0.1 * 2 ** (np.arange(-9, 13) / 3)  # 0.0125 .. 1.6 cycles/m
    power = np.array([np.trapezoid(pxx[(f >= c * 2**-(1 / 6)) & (f < c * 2 ** (1 / 6))],
                                   f[(f >= c * 2**-(1 / 6)) & (f < c * 2 ** (1 / 6))]) for c in centres])
    slope = np.polyfit(np.log(centres), np.log(power / (centres * (2 ** (1 / 6) - 2 ** (-1 / 6)))), 1)[0]
    assert abs(slope + w) < 0.05, slope


def test_two_seeds_are_uncorrelated_over_20_km():
    _, a = realise(1)
    _, b = realise(2)
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.05


def test_afcjax_road_is_the_sum_of_its_lines_at_any_batch():
    """The Clenshaw evaluation equals the written-out sum, and a lane's road does not depend on
    the other lanes of its batch (chunking, devices) or on its speed (one seed, one spatial road)."""
    t = jnp.linspace(5.0, 60.0, 2001)[:, None]
    batch = Road(seed=jnp.array([3.0, 11.0, 3.0]), gd0=jnp.full(3, 256e-6), waviness=jnp.full(3, 2.0),
                 speed=jnp.array([20.0, 20.0, 10.0]), onset=jnp.full(3, 5.0), fade=jnp.zeros(3))
    zb = np.asarray(roads.iso_height(batch, roads.iso_coefficients(batch, 16), 16, t))
    alone = Road(seed=jnp.array([11.0]), gd0=jnp.full(1, 256e-6), waviness=jnp.full(1, 2.0),
                 speed=jnp.array([20.0]), onset=jnp.full(1, 5.0), fade=jnp.zeros(1))
    za = np.asarray(roads.iso_height(alone, roads.iso_coefficients(alone, 16), 16, t))
    assert np.array_equal(zb[:, 1], za[:, 0])
    x = 20.0 * (np.asarray(t[:, 0]) - 5.0)
    n, a, ph = lines(3)
    direct = np.sin(2 * np.pi * (np.outer(x, n) + ph)) @ a
    assert np.max(np.abs(zb[:, 0] - direct)) < 1e-14
    slow = np.asarray(roads.iso_height(batch, roads.iso_coefficients(batch, 16), 16, 5.0 + (t - 5.0) * 2))[:, 2]
    assert np.max(np.abs(slow - zb[:, 0])) < 1e-14  # seed 3 at 10 m/s over twice the time: the same road


def test_tabulated_road_is_the_line_sum_to_its_stated_bound():
    """The per-seed table (roads.iso_table) against the written-out sum of the lanes' lines over
    40 s at 5-30 m/s, for repeated and distinct seeds and two wavinesses, at classes C and H: the
    error stays under roads.table_error_bound, which is 1.7e-12 m on class C (5.6e-11 on H)."""
    seeds = np.array([0.0, 1.0, 0.0, 9.0, 2**24 - 1, 1.0])
    w = np.array([2.0, 2.0, 2.0, 3.0, 2.0, 3.0])
    speed = np.array([20.0, 5.0, 30.0, 20.0, 25.0, 12.0])
    t = np.linspace(4.0, 40.0, 50_001)[:, None]
    for gd0, bound in ((256e-6, 2e-12), (262144e-6, 6e-11)):
        road = Road(seed=jnp.asarray(seeds), gd0=jnp.full(6, gd0), waviness=jnp.asarray(w), speed=jnp.asarray(speed),
                    onset=jnp.full(6, 5.0), fade=jnp.zeros(6))
        shape = roads.table_shape(6, 30.0 * 40.0)
        table = roads.iso_table(road, 16, shape)
        assert shape[0] == 8 and len(set(np.asarray(table.key).tolist())) == 5  # seed 1 under two wavinesses: two roads
        z = np.asarray(roads.road_height("iso8608", road, t, table))
        err = []
        for lane in range(6):
            n, a, ph = lines(seeds[lane], gd0, w[lane])
            x = speed[lane] * np.maximum(t[:, 0] - 5.0, 0.0)
            direct = np.where(t[:, 0] >= 5.0, np.sin(2 * np.pi * (np.outer(x, n) + ph)) @ a, 0.0)
            err.append(np.max(np.abs(z[:, lane] - direct)))
        limit = np.asarray(roads.table_error_bound(road, 16))
        assert np.all(np.array(err) <= limit) and np.all(limit < bound), (err, limit)


def test_tabulated_and_summed_roads_give_the_same_ride():
    """One batch of 4 seeds over 8 lanes (AFC, ride metrics), with the table and forced to sum its
    lines: the same statuses and steps, and every ride metric within 1e-10 relative (measured
    2026-12-17: the same steps, ride metrics within 6.4e-12, e_ss and itae within 9e-10)."""
    from afcjax.simulation import core

    over = {"disturbance.road.seed": np.arange(8) % 4.0, "disturbance.road.speed": np.repeat([10.0, 30.0], 4),
            "vehicle.payload": np.linspace(0, 300, 8), "disturbance.harmonic.on": 0.0}
    static, p, _ = core.configure(afcjax.physics.params.Static("afc", road="iso8608", t_end=8.0, road_lines=4), over)
    assert static.branches.road_table == (4, 24576)  # 4 roads over 30 m/s x 8 s = 240 m, 32 cells per 0.35 m
    tab = core.compiled(static)(p)
    summed = core.compiled(static.with_branches(road_table=()))(p)
    assert np.array_equal(np.asarray(tab.status), np.asarray(summed.status))
    assert np.array_equal(np.asarray(tab.steps), np.asarray(summed.steps))
    for k in ("aw", "vdv", "ride_accel_rms", "ride_tyre_load_rms", "ride_travel_rms", "ride_travel_max", "zs_final"):
        np.testing.assert_allclose(np.asarray(tab.metrics[k]), np.asarray(summed.metrics[k]), rtol=1e-10, err_msg=k)


def test_table_shape_follows_the_batch():
    """A table for few roads; the line sum for a drawn seed, for more roads than TABLE_BYTES holds,
    or off the iso8608 road."""
    from afcjax.simulation import core

    static = afcjax.physics.params.Static("pd", road="iso8608")
    values = {"disturbance.road.seed": np.arange(8.0), "disturbance.road.waviness": [2.0],
              "disturbance.road.onset": [5.0], "disturbance.road.speed": [10.0, 20.0]}
    assert core.road_table(static, values.get, ()) == roads.table_shape(8, 400.0) == (8, 36864)
    assert core.road_table(static, values.get, ("disturbance.road.seed",)) == ()
    assert core.road_table(static, {**values, "disturbance.road.seed": np.arange(4096.0)}.get, ()) == ()
    assert core.road_table(afcjax.physics.params.Static("pd"), values.get, ()) == ()


@functools.lru_cache(maxsize=None)
def _wk_gains():
    """aw of the Wk states alone, fed a unit sine at each tabulated frequency, after 10 s settling."""
    freqs = jnp.asarray(list(ride.TABLE))

    def f(t, y, fr):
        u = jnp.sin(2 * jnp.pi * fr * t)
        d, aw = ride.derivatives(y[:8] / ride.SCALE, u)
        return jnp.stack([ride.SCALE * v for v in d] + [jnp.where(t >= 10.0, aw**2, 0.0)])

    y0 = jnp.zeros((9, freqs.size))
    sol = dopri.solve(f, y0, freqs, grid=dopri.Grid(30.0, 30000, 0, 5), observe=lambda t, y, dy, a: y[:1],
                      breakpoints=jnp.full((1, freqs.size), 10.0), rtol=1e-8, atol=1e-12,
                      error_mask=(True,) * 8 + (False,), max_steps=400_000)
    return np.sqrt(np.asarray(sol.y[8]) / 20.0) * np.sqrt(2)


def test_wk_weighting_matches_the_standard_table():
    gains = _wk_gains()
    table = np.array(list(ride.TABLE.values()))
    assert np.max(np.abs(gains / table - 1)) < 0.01, gains / table
    # and the exact cascade formula, closer than the table's 3 digits
    assert np.max(np.abs(gains / np.abs(ride.response(list(ride.TABLE))) - 1)) < 1e-4


@functools.lru_cache(maxsize=None)
def ride_run(controller, **over):
    return afcjax.simulate(controller, road="iso8608", t_end=float(over.pop("t_end", 16.0)),
                           overrides={"disturbance.harmonic.on": 0.0, **over}).metrics


def test_aw_doubles_per_class_for_a_linear_loop():
    m = ride_run("passive", **{"disturbance.road.gd0": (class_gd0(0), class_gd0(1))})
    for k in ("aw", "ride_accel_rms", "ride_tyre_load_rms"):
        assert abs(m[k][1] / m[k][0] - 2) < 1e-5, (k, m[k][1] / m[k][0])


def test_liftoff_share_from_smooth_to_rough_roads():
    gd0 = tuple(class_gd0(k) for k in (0, 3, 4, 7))  # A, D, E, H
    m = ride_run("passive", **{"disturbance.road.gd0": gd0, "disturbance.road.speed": (10.0, 30.0, 30.0, 30.0),
                               "tyre.unilateral": 1.0})
    assert m.liftoff_share[0] == 0.0 and m.status[0] == "ok"
    assert m.liftoff_share[1] > 0 and m.liftoff_share[2] > m.liftoff_share[1]
    assert m.status[3] == "diverged" and np.isnan(m.aw[3])


def _against_reference(controller, unilateral, gd0, speed, t_end=10.0):
    over = {**TIGHT, "disturbance.road.gd0": gd0, "disturbance.road.speed": speed, "tyre.unilateral": float(unilateral)}
    r = afcjax.simulate(controller, road="iso8608", t_end=t_end, overrides=over, trajectory_dt=0.01, max_steps=400_000)
    ref, g = reference.run(controller, t_end=t_end, rtol=1e-10, atol=1e-12, road="iso", lines=lines(gd0=gd0),
                           v=speed, unilateral=unilateral, ride=True)
    return r, ref, g


# Measured 2026-12-15 at rtol 1e-9 (the test allows 100x): max |dz_s| 9.8e-13 m (bilateral,
# class C, 20 m/s) and 4.1e-9 m (unilateral, class E, 30 m/s, 11.8% lift-off: afcjax steps over
# the kinks that the reference locates as events); ride metrics within 3.9e-10 and 1.9e-8 relative.
@pytest.mark.parametrize("unilateral,gd0,speed,zs_err,rel", [(False, 256e-6, 20.0, 1e-12, 3.9e-10),
                                                             (True, 4096e-6, 30.0, 4.1e-9, 1.9e-8)])
def test_passive_on_an_iso_road_matches_scipy(unilateral, gd0, speed, zs_err, rel):
    r, ref, g = _against_reference("passive", unilateral, gd0, speed)
    m = r.metrics.iloc[0]
    assert m.status == "ok"
    assert np.max(np.abs(r.traj["zs"][0] - g["zs"][::10])) <= 100 * zs_err
    assert (m.liftoff_share > 0) == unilateral
    for k in ("aw", "vdv", "ride_accel_rms", "ride_tyre_load_rms", "ride_travel_max", "tyre_load_rms"):
        assert abs(m[k] - ref[k]) <= 100 * rel * abs(ref[k]), (k, m[k], ref[k])
    # a time integral of a step function: afcjax's quadrature sees each switch within a step
    # (measured 2.5e-6 and, with earlier draws of the road, 9.0e-5 off the event-located reference)
    assert abs(m.liftoff_share - ref["liftoff_share"]) <= 3e-4


def test_bump_stops_limit_the_travel():
    """300 kg payload + 3500 N: the spring alone sags 0.34 m; with a 0.1 m gap and a 200 kN/m stop
    the static balance 18812 d + 2e5 (d - 0.1) = 6443 N gives d = 0.1208 m, which the bump exceeds."""
    over = {"vehicle.payload": 300.0, "stops.gap": (np.inf, 0.1)}
    m = afcjax.simulate("passive", overrides=over).metrics
    static = (300.0 * 9.81 + 3500.0 + 2e5 * 0.1) / (18812.0 + 2e5)
    assert m.travel_max[0] > 0.34 and static < m.travel_max[1] < m.travel_max[0] / 2


def test_road_parameters_unread_by_the_bump_road_are_warned(tmp_path):
    from afcjax.files import sweepfile

    f = tmp_path / "s.yaml"
    f.write_text("name: s\ncontrollers: [pd]\naxes:\n  disturbance.road.speed: [10, 20]\n  ride.delay: [0, 1]\n")
    w = sweepfile.load(f).warnings
    assert any("disturbance.road.speed is swept" in m for m in w) and any("ride.delay is swept" in m for m in w)
    f.write_text("name: s\nmodel: {road: iso8608}\ncontrollers: [pd]\naxes:\n  disturbance.road.class: [A, B]\n"
                 "  disturbance.road.duration: [1, 2]\n")
    w = sweepfile.load(f).warnings
    assert len(w) == 1 and "disturbance.road.duration is swept" in w[0]


def test_float32_keeps_the_largest_seed_exact():
    """Seeds up to 2**24 - 1 are exact in float32: the same phases as in float64."""
    big = float(2**24 - 1)
    p32 = roads.iso_lines(Road(seed=jnp.float32(big), gd0=jnp.float32(256e-6), waviness=jnp.float32(2.0)), 16)[2]
    p64 = roads.iso_lines(Road(seed=jnp.float64(big), gd0=jnp.float64(256e-6), waviness=jnp.float64(2.0)), 16)[2]
    other = roads.iso_lines(Road(seed=jnp.float64(big - 1), gd0=jnp.float64(256e-6), waviness=jnp.float64(2.0)), 16)[2]
    assert np.max(np.abs(np.asarray(p32, float) - np.asarray(p64))) < 1e-6
    assert np.max(np.abs(np.asarray(other) - np.asarray(p64))) > 0.1


def test_a_seeds_metrics_do_not_depend_on_its_batch():
    """Chunking: seeds 0-3 in one batch, or 2 and 3 in a batch of their own, give the same rows."""
    over = {"disturbance.harmonic.on": 0.0}
    whole = afcjax.simulate("afc", road="iso8608", t_end=8.0, overrides={**over, "disturbance.road.seed": [0, 1, 2, 3]})
    part = afcjax.simulate("afc", road="iso8608", t_end=8.0, overrides={**over, "disturbance.road.seed": [2, 3]})
    for k in ("aw", "ride_tyre_load_rms", "zs_final", "steps"):
        np.testing.assert_allclose(whole.metrics[k][2:].to_numpy(), part.metrics[k].to_numpy(), rtol=1e-12)


def test_one_third_octave_averages_of_a_known_psd():
    from afcjax.ride_report import third_octaves

    f = np.linspace(0.001, 100.0, 100_000)
    c, band = third_octaves(f, 3.0 * f**-2.0, 1.0, 50.0)  # G = 3 n^-2: band mean = 3 / (lo hi)
    lo, hi = c * 2 ** (-1 / 6), c * 2 ** (1 / 6)
    np.testing.assert_allclose(band, 3.0 / (lo * hi), rtol=1e-3)
