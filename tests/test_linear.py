"""Linear analysis (docs/MODEL.md 8.5) against the independent numpy model: its Jacobian by
central differences, the sampled loop's one-period map built from it with scipy's expm, the
frequency response against a simulated sine road, and MODEL.md section 4's account of wheel hop."""
import functools

import jax
import numpy as np
import pytest
import reference
from scipy.linalg import expm

import afcjax
from afcjax import linear

PAYLOADS = [0.0, 150.0, 400.0]


@functools.lru_cache(maxsize=None)
def analysed(controller, loop="filtered", outer="pd", **extra):
    over = {"vehicle.payload": PAYLOADS, **{k.replace("__", "."): v for k, v in extra.items()}}
    return linear.analyse(controller, loop=loop, mass="fixed", outer=outer, overrides=over)


def _reference_jacobian(controller, loop, outer, payload, hold=0.0, h=1e-2, **over):
    """d rhs / dx of tests/reference.py (affine in x: central differences are exact up to rounding, which a
    step of 1e-2 keeps near 1e-12),
    rows and columns zs vs zu vu q I, with M^ fixed at M0."""
    p = dict(reference.PAPER, payload=payload, outer=outer, Fh=0.0, **over)
    p["K"] = reference.lqi_gain(p)
    x0 = np.zeros(7)
    x0[5] = p["M0"]
    cols = []
    for i in (0, 1, 2, 3, 4, 6):
        d = np.zeros(7)
        d[i] = h
        fp = reference.rhs(1e3, x0 + d, p, controller, loop, "fixed", hold)
        fm = reference.rhs(1e3, x0 - d, p, controller, loop, "fixed", hold)
        cols.append((fp - fm)[[0, 1, 2, 3, 4, 6]] / (2 * h))
    return np.array(cols).T, p


CASES = [("passive", "filtered", "pd"), ("pd", "filtered", "pd"), ("afc", "filtered", "pd"), ("afc", "ideal", "pd"),
         ("pid", "filtered", "pd"), ("lqi", "filtered", "pd"), ("afc", "filtered", "pid")]


@pytest.mark.parametrize("controller,loop,outer", CASES)
def test_poles_match_the_reference_jacobian(controller, loop, outer):
    lin, _ = analysed(controller, loop, outer)
    assert (lin.status == "ok").all()
    got = linear.modes(lin)["eig"]
    for lane, m in enumerate(PAYLOADS):
        J, _ = _reference_jacobian(controller, loop, outer, m)
        keep = [i for i, n in enumerate(("zs", "vs", "zu", "vu", "q", "integ")) if n in lin.states]
        want = np.sort_complex(np.linalg.eigvals(J[np.ix_(keep, keep)]))
        np.testing.assert_allclose(np.sort_complex(got[lane]), want, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("controller,loop,outer", CASES)
def test_each_linear_metric_against_its_formula_on_the_reference_poles(controller, loop, outer):
    """max_real_pole = max Re s; min_damping = min -Re s / |s| over the complex poles; wheel_hop_damping
    = the damping of the complex pole nearest the wheel's own frequency sqrt((k_s + k_t) / m_u) (the body
    mode is 8x lower), all on the eigenvalues of the reference model's Jacobian."""
    lin, m = analysed(controller, loop, outer)
    v = afcjax.physics.params.Vehicle()
    for lane, payload in enumerate(PAYLOADS):
        J, _ = _reference_jacobian(controller, loop, outer, payload)
        keep = [i for i, n in enumerate(("zs", "vs", "zu", "vu", "q", "integ")) if n in lin.states]
        s = np.linalg.eigvals(J[np.ix_(keep, keep)])
        upper = s[s.imag > 1e-6 * np.abs(s)]
        zeta = -upper.real / np.abs(upper)
        wheel = np.argmin(np.abs(np.abs(upper) - np.sqrt((v.ks + v.kt) / v.mu)))
        assert m["max_real_pole"][lane] == pytest.approx(s.real.max(), rel=1e-7, abs=1e-7)
        assert m["min_damping"][lane] == pytest.approx(zeta.min(), rel=1e-7, abs=1e-9)
        assert m["wheel_hop_damping"][lane] == pytest.approx(zeta[wheel], rel=1e-7, abs=1e-9)


def test_passive_matrix_is_the_hand_written_one():
    lin, _ = analysed("passive")
    v = afcjax.physics.params.Vehicle()
    ms = v.ms0 + np.array(PAYLOADS)
    for lane in range(len(PAYLOADS)):
        A = np.array([[0, 1, 0, 0], [-v.ks / ms[lane], -v.c / ms[lane], v.ks / ms[lane], v.c / ms[lane]], [0, 0, 0, 1],
                      [v.ks / v.mu, v.c / v.mu, -(v.ks + v.kt) / v.mu, -v.c / v.mu]])
        np.testing.assert_allclose(lin.A[lane], A, rtol=1e-14, atol=1e-12)


def test_what_afc_does_to_wheel_hop():
    """MODEL.md section 4: `ideal` leaves the wheel hop undamped at sqrt(k_t/m_u) with zero body
    transmissibility; `filtered` leaves about 3% of damping; passive has about 40%."""
    v = afcjax.physics.params.Vehicle()
    ideal, m_ideal = analysed("afc", "ideal")
    wheel = linear.modes(ideal)["eig"][0]
    hop = wheel[np.argmax(np.abs(wheel.imag))]
    assert abs(hop.real) < 1e-9 and abs(hop.imag) == pytest.approx(np.sqrt(v.kt / v.mu), rel=1e-12)
    H = linear.frequency_response(ideal, [1.0, 5.0, 20.0])
    assert np.max(np.abs(H[:, :, linear.OUTPUTS.index("zs"), 0])) < 1e-12  # body does not see the road
    _, m = analysed("afc")
    assert 0.02 < m["wheel_hop_damping"][0] < 0.04  # 0.028 at the paper's M^ = m_s
    _, mp = analysed("passive")
    assert mp["wheel_hop_damping"][0] == pytest.approx(0.40, abs=0.01)


def test_frequency_response_matches_a_simulated_sine_road():
    """The steady state of afcjax's own integrator on a 3 Hz sine road against |H| and its phase."""
    f, a = 3.0, 0.01
    over = {"disturbance.road.height": a, "disturbance.road.freq": f, "disturbance.road.onset": 0.0,
            "disturbance.harmonic.on": 0.0, "solver.rtol": 1e-10, "solver.atol": 1e-13}
    r = afcjax.simulate("afc", mass="fixed", road="sine", overrides=over, trajectory_dt=1e-3)
    t, zs = r.t, r.traj["zs"][0]
    sel = t >= 14.0
    X = np.stack([np.sin(2 * np.pi * f * t[sel]), np.cos(2 * np.pi * f * t[sel]), np.ones(sel.sum())], 1)
    c = np.linalg.lstsq(X, zs[sel], rcond=None)[0]
    lin, _ = analysed("afc")
    H = linear.frequency_response(lin, [f])[0, 0, linear.OUTPUTS.index("zs"), 0]
    assert np.hypot(c[0], c[1]) / a == pytest.approx(abs(H), rel=1e-5)
    assert np.arctan2(c[1], c[0]) == pytest.approx(np.angle(H), abs=1e-5)


def test_sampled_one_period_map_matches_the_reference():
    """rho and sigma from afcjax against the same construction on the reference model: expm of its
    Jacobian (held force frozen) composed with MODEL.md's update F_a[k] = PD + F_a[k-1] - M^ zs''."""
    Ts = np.array([0.5e-3, 2e-3, 4e-3])
    over = {"afc.mass0_ratio": [0.2, 1.0, 2.05], "afc.Ts": Ts, "vehicle.payload": 0.0}
    lin, m = linear.analyse("afc", loop="sampled", mass="fixed", overrides=over)
    for lane, (ratio, ts) in enumerate(zip((0.2, 1.0, 2.05), Ts)):
        p = dict(reference.PAPER, M0=ratio * 290.0, Fh=0.0)
        x0 = np.zeros(7)
        x0[5] = p["M0"]
        h, rows = 1e-2, [0, 1, 2, 3]
        A = np.zeros((5, 5))
        for j in range(5):  # columns zs vs zu vu hold
            d, dh = np.zeros(7), 0.0
            if j < 4:
                d[rows[j]] = h
            else:
                dh = h
            fp = reference.rhs(1e3, x0 + d, p, "afc", "sampled", "fixed", dh)
            fm = reference.rhs(1e3, x0 - d, p, "afc", "sampled", "fixed", -dh)
            A[:4, j] = (fp - fm)[rows] / (2 * h)
        acc = A[1]  # zs'' as a linear function of (x, hold)
        U = np.eye(5)
        U[4] = [-p["ka"] * p["kp"], -p["ka"] * p["kd"], 0, 0, 1.0]
        U[4] -= p["M0"] * acc
        rho = np.max(np.abs(np.linalg.eigvals(U @ expm(A * ts))))
        assert m["spectral_radius"][lane] == pytest.approx(rho, rel=1e-9)
        assert m["growth_rate"][lane] == pytest.approx(np.log(rho) / ts, rel=1e-8, abs=1e-9)  # sigma = ln(rho) / T_s
    assert m["growth_rate"][2] > 0 > m["growth_rate"][1]  # 2.05 m_s is past the edge at 4 ms


def test_to_control_gives_the_same_system():
    control = pytest.importorskip("control")
    lin, _ = analysed("pd")
    sys = linear.to_control(lin, 1)
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(np.linalg.eigvals(lin.A[1])), rtol=1e-12)
    H = linear.frequency_response(lin, [2.0])[1, 0]
    np.testing.assert_allclose(sys(2j * np.pi * 2.0), H, rtol=1e-10)


def test_a_saturated_operating_point_is_reported():
    _, m = linear.analyse("pid", overrides={"actuator.f_max": [3000.0, 1e4]})
    lin, _ = linear.analyse("pid", overrides={"actuator.f_max": [3000.0, 1e4]})
    assert lin.status.tolist() == ["saturated", "ok"]  # F* = 4515 N
    assert np.isnan(m["max_real_pole"][0]) and np.isfinite(m["max_real_pole"][1])


def _sweep(tmp_path, metrics, extra=""):
    from afcjax import sweep

    f = tmp_path / "lin.yaml"
    f.write_text(f"name: lin\nmodel: {{t_end: 1.0}}\ncontrollers: [{{controller: afc, loop: sampled, mass: fixed}}]\n"
                 f"axes:\n  afc.mass0_ratio: {{values: [0.5, 1.0, 2.5]}}\n  afc.Ts: {{values: [0.001, 0.004]}}\n"
                 f"metrics: {metrics}\n{extra}")
    assert sweep.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    return sweep.load_results(tmp_path / "out")[0]


def test_a_linear_only_sweep_runs_no_integration(tmp_path):
    df = _sweep(tmp_path, "[growth_rate, spectral_radius]")
    assert (df.steps == 0).all() and (df.status == "ok").all()
    _, m = linear.analyse("afc", loop="sampled", mass="fixed",
                          overrides={"afc.mass0_ratio": df["afc.mass0_ratio"].to_numpy(), "afc.Ts": df["afc.Ts"].to_numpy()})
    np.testing.assert_allclose(df.growth_rate, m["growth_rate"], rtol=1e-12)
    assert (df.growth_rate[df["afc.mass0_ratio"] == 2.5] > 0).all()


def test_a_mixed_sweep_adds_linear_columns(tmp_path):
    df = _sweep(tmp_path, "[e_max_after_2s, growth_rate]")
    assert (df.steps > 0).all() and df.growth_rate.notna().all() and "e_max_after_2s" in df


def test_report_tables_and_the_ideal_loops_honest_bode():
    from afcjax.reports import linear_report

    modes, frf, _ = linear_report.tables({"afc (ideal)": dict(controller="afc", loop="ideal")})
    assert "mass estimate" in modes.label.iloc[-1]  # ilc's neutral M^ mode, reported apart
    fig = linear_report.bode_figure(frf)
    notes = [t.get_text() for a in fig.axes for t in a.texts]
    assert any("identically 0" in n for n in notes) and any("undamped wheel hop" in n for n in notes)


def test_bode_marks_each_vehicles_invariant_point():
    """The marker sits at sqrt(k_t/m_u)/2 pi and k_t/m_s, computed here from the defaults, one per
    distinct vehicle; passive's, PD's and filtered AFC's |z_s''/z_r| pass through it (to 1e-12)."""
    import math

    from afcjax.simulation import core
    from afcjax.reports import linear_report
    from afcjax.physics import params as P

    V = P.Params().vehicle
    _, frf, models = linear_report.tables({"passive": dict(controller="passive"), "pd": dict(controller="pd"),
                                           "afc": dict(controller="afc")})
    vehicles = [core.batch_params({"vehicle.payload": m})[0].vehicle for m in (0.0, 300.0, 0.0)]
    fig = linear_report.bode_figure(frf, [jax.tree_util.tree_map(lambda v: v[0], v) for v in vehicles])
    marks = sorted((float(x), float(y)) for line in fig.axes[0].lines if line.get_marker() == "D"
                   for x, y in zip(line.get_xdata(), line.get_ydata()))
    f1 = math.sqrt(V.kt / V.mu) / (2 * math.pi)
    np.testing.assert_allclose(marks, [(f1, V.kt / (V.ms0 + 300)), (f1, V.kt / V.ms0)], rtol=1e-14)
    for label in models:  # the marker sits on every loop drawn, not only passive
        h = linear.frequency_response(models[label][0], [f1])[0, 0, linear.OUTPUTS.index("accel"), linear.INPUTS.index("zr")]
        assert abs(h) == pytest.approx(V.kt / V.ms0, rel=1e-12), label


def test_a_linear_sweep_warns_for_what_the_linearisation_does_not_read(tmp_path):
    from afcjax.files import sweepfile

    f = tmp_path / "w.yaml"
    f.write_text("name: w\ncontrollers: [{controller: afc, loop: sampled}]\naxes:\n  gains.A: [100, 600]\n"
                 "  afc.Ts: [0.001, 0.002]\nmetrics: [growth_rate]\n")
    warnings = sweepfile.load(f).warnings
    assert any(w.startswith("gains.A is swept but the linear analysis does not read it") for w in warnings)
    assert not any(w.startswith("afc.Ts") for w in warnings)


def test_an_undamped_mode_reads_zero_not_unstable():
    """Ideal AFC (M^ fixed) leaves the wheel-hop pair undamped: its real part comes out of eig at ~1e-15, of
    either sign. Within eig's rounding (64 eps ||A||) it is reported as exactly 0, not as unstable."""
    from afcjax import linear

    lin, _ = linear.analyse("afc", loop="ideal", mass="fixed")
    m = linear.modes(lin)
    undamped = np.abs(m["eig"][0].real) == 0.0
    assert undamped.sum() == 2 and np.all(np.abs(m["eig"][0][undamped].imag) > 10)  # one complex pair, ~10 Hz
    assert linear.metrics(lin)["max_real_pole"][0] == 0.0 and not np.signbit(linear.metrics(lin)["max_real_pole"][0])
    lin_pd, _ = linear.analyse("pd")  # a damped loop keeps every real part
    assert np.all(linear.modes(lin_pd)["eig"][0].real < -0.1)


def test_z_plane_points_are_the_one_period_maps_eigenvalues():
    """The plotted eigenvalues are those of lin.M (numpy's eigvals, not linear.modes), and a lane
    diverges (growth_rate > 0) exactly when one lies outside the unit circle."""
    from afcjax.reports import linear_plots

    t = linear_plots.z_plane_table(ratios=(0.5, 2.2), periods=(0.001, 0.005))
    lin, _ = linear.analyse("afc", loop="sampled", mass="fixed",
                            overrides={"afc.mass0_ratio": [0.5, 2.2, 0.5, 2.2], "afc.Ts": [0.001, 0.001, 0.005, 0.005]})
    for (ts, r), g in t.groupby(["Ts", "mass0_ratio"], sort=True):
        lane = [0.5, 2.2].index(r) + 2 * [0.001, 0.005].index(ts)
        want = np.sort_complex(np.linalg.eigvals(lin.M[lane]))
        got = np.sort_complex(g.re.to_numpy() + 1j * g.im.to_numpy())
        np.testing.assert_allclose(got, want, atol=1e-10)
        assert (np.abs(got).max() > 1) == (g.growth_rate.iloc[0] > 0)
    assert (t.groupby(["Ts", "mass0_ratio"]).growth_rate.first() > 0).any()  # both sides are exercised
    fig = linear_plots.z_plane_figure(t)
    assert any(line.get_label() == "unit circle" for line in fig.axes[0].get_lines())


def test_root_locus_points_are_the_filtered_loops_poles():
    from afcjax.reports import linear_plots

    t = linear_plots.root_locus_table(ratios=(0.5, 1.5), taus=(0.005,))
    lin, _ = linear.analyse("afc", mass="fixed", overrides={"afc.mass0_ratio": [0.5, 1.5], "afc.tau_f": 0.005})
    for lane, r in enumerate((0.5, 1.5)):
        g = t[t.mass0_ratio == r]
        want = np.sort_complex(np.linalg.eigvals(lin.A[lane]))
        np.testing.assert_allclose(np.sort_complex(g.re.to_numpy() + 1j * g.im.to_numpy()), want, rtol=1e-9, atol=1e-9)
    fig = linear_plots.root_locus_figure(t)
    assert len(fig.axes) == 2  # one panel per tau_f and the colour bar


def test_travel_panel_marks_the_second_invariant_point():
    """(m_s + m_u)/m_s at sqrt(k_t/(m_s + m_u))/2 pi, from the defaults; passive's, PID's and ideal
    AFC's travel transmissibilities pass through it (1e-12)."""
    import math

    from afcjax.reports import linear_plots, linear_report
    from afcjax.physics import params as P

    V = P.Params().vehicle
    _, frf, models = linear_report.tables({"passive": dict(controller="passive"), "pid": dict(controller="pid"),
                                           "afc (ideal)": dict(controller="afc", loop="ideal")})
    fig = linear_plots.disturbance_figure(frf, [V])
    (mark,) = [line for line in fig.axes[1].get_lines() if line.get_marker() == "D"]
    f2 = math.sqrt(V.kt / (V.ms0 + V.mu)) / (2 * math.pi)
    np.testing.assert_allclose([mark.get_xdata()[0], mark.get_ydata()[0]], [f2, (V.ms0 + V.mu) / V.ms0], rtol=1e-14)
    for label in models:
        h = linear.frequency_response(models[label][0], [f2])[0, 0, linear.OUTPUTS.index("travel"), linear.INPUTS.index("zr")]
        assert abs(h) == pytest.approx((V.ms0 + V.mu) / V.ms0, rel=1e-12), label


def test_aw_psd_integrates_to_the_band_roads_spectral_aw():
    """The figure's accumulated a_w at the top of its frequency grid (a trapezoid in f over
    spectral.band_psd) equals spectral_aw on the band road (Simpson in ln n over band_variances):
    measured 2.4e-5 to 4.1e-5 relative (the trapezoid's error on 400 nodes) at class C, 20 m/s."""
    from afcjax.reports import linear_plots
    from afcjax.analysis import spectral

    loops = {k: linear_plots.PSD_LOOPS[k] for k in ("passive", "afc (filtered, M^ fixed)")}
    t = linear_plots.aw_psd_table(loops=loops)
    for label, kw in loops.items():
        ref = spectral.analyse(**kw, overrides={"disturbance.road.class": 2, "disturbance.road.speed": 20.0})
        got = t[t.controller == label].aw_rms_below.iloc[-1]
        assert got == pytest.approx(float(ref.spectral_aw.iloc[0]), rel=5e-5), label
    assert (t.groupby("controller").aw_rms_below.apply(lambda s: s.is_monotonic_increasing)).all()
