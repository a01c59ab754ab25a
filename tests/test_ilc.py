"""Iteration-domain learning (`mass: ilc-trial`, docs/MODEL.md 8.6) against independent references:
scipy's Butterworth design and filtfilt, scipy's cubic Hermite spline, a `mass: fixed` run, and
the worked example of MODEL.md 8.6."""
import numpy as np
import pandas as pd
import pytest
import scipy.interpolate as si
import scipy.signal as ss

from afcjax import ilc, simulate
from afcjax.physics import learning, params as P
from afcjax.physics.params import Params

DT = 1e-3
SHORT = dict(t_end=4.0)  # one compiled trial program for most tests: 4 s, 6 lanes


def single_pass_cutoff(f_q, dt):
    """The one-pass cutoff whose forward-backward response is -3 dB at f_q (bilinear, prewarped)."""
    return np.arctan(np.tan(np.pi * f_q * dt) / (np.sqrt(2) - 1) ** 0.25) / (np.pi * dt)


@pytest.mark.parametrize("f_q", [0.5, 5.0, 50.0])
def test_q_design_matches_scipy_butter(f_q):
    b, a = learning.butter2(np.float64(f_q), DT)
    sb, sa = ss.butter(2, single_pass_cutoff(f_q, DT) * 2 * DT)
    np.testing.assert_allclose(np.array([float(x) for x in b]), sb, rtol=1e-12)
    np.testing.assert_allclose(np.array([float(x) for x in a]), sa[1:], rtol=1e-12, atol=1e-15)
    # the combined response: -3 dB at f_q, unit DC gain (zero phase by construction of filtfilt)
    _, h = ss.freqz(sb, sa, worN=[0.0, f_q], fs=1 / DT)
    np.testing.assert_allclose(np.abs(h) ** 2, [1.0, 2 ** -0.5], rtol=1e-11)  # scipy rounds 3e-12 at 0.5 Hz


def test_q_equals_scipy_filtfilt_and_has_zero_phase():
    rng = np.random.default_rng(0)
    n = 3001
    t = np.arange(n) * DT
    x = np.cumsum(rng.normal(size=(2, n)), axis=1) + 300.0  # two lanes
    f_q = np.array([5.0, 20.0])
    y = np.asarray(learning.q_filter(x, f_q, DT))
    pad = min(n - 1, int(round(learning.PAD_S / DT)))
    for lane in range(2):
        sb, sa = ss.butter(2, single_pass_cutoff(f_q[lane], DT) * 2 * DT)
        ref = ss.filtfilt(sb, sa, x[lane], padtype="odd", padlen=pad)
        np.testing.assert_allclose(y[lane], ref, rtol=0, atol=1e-9)
    # a sine at f_Q comes through at 1/sqrt(2), with no delay: zero phase
    s = np.sin(2 * np.pi * 5.0 * t)
    out = np.asarray(learning.q_filter(s[None], np.array([5.0]), DT))[0]
    mid = slice(1000, 2000)  # away from the ends
    gain = np.dot(out[mid], s[mid]) / np.dot(s[mid], s[mid])
    quad = np.dot(out[mid], np.cos(2 * np.pi * 5.0 * t[mid])) / np.dot(s[mid], s[mid])
    assert abs(gain - 2 ** -0.5) < 1e-3 and abs(quad) < 1e-3
    const = np.asarray(learning.q_filter(np.full((1, n), 290.0), np.array([5.0]), DT))
    np.testing.assert_allclose(const, 290.0, rtol=1e-12)


def test_spline_matches_scipy_hermite_and_its_evaluation():
    rng = np.random.default_rng(1)
    k, stride = 21, 50
    v = 290 + rng.normal(size=(3, k)) * 10
    h = stride * DT
    tk = np.arange(k) * h
    grid = np.asarray(learning.on_grid(learning.coefficients(v), stride))
    tg = np.arange((k - 1) * stride + 1) * DT
    c = learning.coefficients(v)
    for lane in range(3):
        m = np.gradient(v[lane], h, edge_order=1)  # central inside, one-sided at the ends: Catmull-Rom
        ref = si.CubicHermiteSpline(tk, v[lane], m)(tg)
        np.testing.assert_allclose(grid[lane], ref, rtol=1e-13)
    t = rng.uniform(0, tk[-1], size=(4, 3))  # several points per lane, as the dense output asks
    at = np.asarray(learning.evaluate(c, tk[-1], t))
    for lane in range(3):
        m = np.gradient(v[lane], h, edge_order=1)
        np.testing.assert_allclose(at[:, lane], si.CubicHermiteSpline(tk, v[lane], m)(t[:, lane]), rtol=1e-13)


def _batch(**over):
    base = {"trial.A_T": 600.0, "trial.B_T": 550.0, "trial.f_Q": 5.0, "trial.t_l": 1.0, "trial.gamma": 0.1,
            "afc.mass0": 290.0, "afc.mass_min": -np.inf, "afc.mass_max": np.inf}
    base.update(over)
    n = max(np.size(v) for v in base.values())
    flat = {k: np.broadcast_to(np.asarray(v, float), (n,)) for k, v in base.items()}
    p = Params()
    for path, v in flat.items():
        p = P.set_path(p, path, v)
    return p, flat


def test_one_update_step_equals_the_formula_in_numpy():
    """Window, Q, forgetting and clamp applied to a recorded trajectory, in independent numpy/scipy."""
    rng = np.random.default_rng(2)
    stride, k = 25, 81  # 2 s at 1 ms, knots 25 ms apart
    n = (k - 1) * stride + 1
    p, v = _batch(**{"trial.f_Q": [5.0, 8.0, 10.0], "trial.t_l": [0.0, 0.7, 1.3], "trial.gamma": [0.0, 0.3, 1.0],
                     "afc.mass_min": [-np.inf, 285.0, 0.0], "afc.mass_max": [np.inf, 300.0, 1e4]})
    knots = 290 + rng.normal(size=(3, k))
    e = 1e-3 * np.cumsum(rng.normal(size=(3, n)), axis=1) * 0.05
    de = np.gradient(e, DT, axis=1)
    new, _ = learning.update(knots, e, de, p, DT, stride)
    tk = np.arange(k) * stride * DT
    tg = np.arange(n) * DT
    pad = min(n - 1, int(round(learning.PAD_S / DT)))
    for lane in range(3):
        m_j = si.CubicHermiteSpline(tk, knots[lane], np.gradient(knots[lane], stride * DT, edge_order=1))(tg)
        u = m_j + v["trial.A_T"][lane] * e[lane] + v["trial.B_T"][lane] * de[lane]
        sb, sa = ss.butter(2, single_pass_cutoff(v["trial.f_Q"][lane], DT) * 2 * DT)
        q = ss.filtfilt(sb, sa, u, padtype="odd", padlen=pad)[::stride]
        g = v["trial.gamma"][lane]
        ref = np.where(tk >= v["trial.t_l"][lane], (1 - g) * q + g * 290.0, knots[lane])
        ref = np.clip(ref, v["afc.mass_min"][lane], v["afc.mass_max"][lane])
        np.testing.assert_allclose(np.asarray(new)[lane], ref, rtol=1e-10)


def test_knot_stride_is_at_most_a_quarter_period_of_f_q():
    assert learning.knot_stride(20000, 1e-3, 5.0) == 50
    assert learning.knot_stride(20000, 1e-3, 50.0) == 5
    assert learning.knot_stride(20000, 1e-3, 3.0) == 80  # 83 ms allowed; 80 divides the grid
    assert learning.knot_stride(4000, 1e-3, 50.0) == 5


@pytest.fixture(scope="module")
def forgetting_batch():
    """6 lanes, 4 s, 4 trials: gamma 1 (no learning), moderate learning, and a runaway A_T."""
    over = {"trial.gamma": [1.0, 1.0, 0.1, 0.1, 0.1, 0.0], "trial.A_T": [600, 6e4, 600, 600, 600, 1e7],
            "trial.B_T": [550, 550, 550, 550, 550, 1e6], "trial.t_l": 1.0, "vehicle.payload": [0, 0, 0, 100, 200, 0]}
    return over, ilc.learn(4, overrides=over, **SHORT)


def test_gamma_one_repeats_trial_zero_and_trial_zero_is_a_fixed_run(forgetting_batch):
    over, df = forgetting_batch
    fixed = simulate("afc", mass="fixed", overrides={"vehicle.payload": [0, 0, 0, 100, 200, 0]}, **SHORT).metrics
    cols = ["e_rms", "e_max_after_2s", "e_ss", "fa_peak"]
    for s in range(5):  # every lane's trial 0 (the last one's learning runs away later)
        t0 = df[(df.scenario == s) & (df.trial == 0)].iloc[0]
        np.testing.assert_allclose(t0[cols].to_numpy(float), fixed.loc[s, cols].to_numpy(float), rtol=1e-12)
        assert t0.steps == fixed.loc[s, "steps"]
        assert t0.mhat_min == t0.mhat_max == 290.0
    for s in (0, 1):  # gamma = 1: every trial is trial 0, however large A_T
        g = df[df.scenario == s]
        np.testing.assert_allclose(g[cols].to_numpy(float), np.tile(g[cols].to_numpy(float)[:1], (4, 1)), rtol=1e-12)
        assert (g.mhat_min == 290.0).all() and (g.mhat_max == 290.0).all()
    learnt = df[(df.scenario == 3) & (df.trial == 3)].iloc[0]
    assert learnt.mhat_max > 290.0  # the others do learn


def test_runaway_learning_is_a_status_not_a_crash(forgetting_batch):
    _, df = forgetting_batch
    g = df[df.scenario == 5].sort_values("trial")
    assert g.status.iloc[0] == "ok"
    bad = g[g.status != "ok"]
    assert len(bad) >= 1 and bad.status.nunique() == 1  # the failing trial's status, kept after it
    assert bad[["e_rms", "e_max_after_2s", "mhat_min"]].isna().all().all()
    summary = ilc.summarise(df)
    row = summary[summary.scenario == 5].iloc[0]
    assert not row.converged and row.status == bad.status.iloc[0]
    assert summary[summary.scenario < 2].converged.all()  # gamma = 1: M^ never moves
    for s in (2, 3, 4):  # still learning after 4 trials: e_rms flat, but M^'s peak still moves by more than 1%
        g = df[df.scenario == s].sort_values("trial")
        drift = abs(g.mhat_max.iloc[-1] - g.mhat_max.iloc[-2]) / g.mhat_max.iloc[-1]
        assert drift > 0.01 and not summary[summary.scenario == s].converged.iloc[0], (s, drift)


def test_learning_curve_does_not_depend_on_chunking(forgetting_batch):
    over, df = forgetting_batch
    small = ilc.learn(4, overrides=over, chunk_size=2, **SHORT)
    cols = ["e_rms", "e_max_after_2s", "mhat_min", "mhat_max", "mhat_mean", "steps"]
    pd.testing.assert_frame_equal(small[cols + ["status"]], df[cols + ["status"]], rtol=1e-13)


def test_sampled_loop_trial_zero_is_a_fixed_run():
    df = ilc.learn(2, loop="sampled", overrides={"trial.gamma": [1.0, 1.0], "trial.t_l": 0.5}, t_end=1.0)
    fixed = simulate("afc", loop="sampled", mass="fixed", t_end=1.0).metrics.iloc[0]
    for j in range(2):
        row = df[(df.scenario == 0) & (df.trial == j)].iloc[0]
        np.testing.assert_allclose(row[["e_rms", "fa_peak"]].to_numpy(float),
                                   fixed[["e_rms", "fa_peak"]].to_numpy(float), rtol=1e-12)


def test_cli_run_and_the_worked_example_of_model_md(tmp_path):
    """The law read literally (gamma = 0, t_l = 0, f_Q = 5 Hz, the paper's A_T and B_T): min M^ falls
    by about 58 kg a trial and crosses zero at trial 5 (docs/MODEL.md 8.6); the 2 s window keeps it."""
    f = tmp_path / "ilc.yaml"
    f.write_text("name: lit\ntrials: 6\naxes:\n  trial.t_l: [0.0, 2.0]\n")
    assert ilc.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    df = pd.read_parquet(tmp_path / "out" / "learning.parquet")
    lit = df[df.scenario == 0].sort_values("trial").mhat_min.to_numpy()
    drops = -np.diff(lit)
    assert np.all((drops > 55) & (drops < 62)), drops
    assert lit[4] > 0 > lit[5]
    status = df[df.scenario == 0].sort_values("trial").status.to_list()
    assert status == ["ok"] * 5 + ["mhat_nonpositive"]  # the trial that ran with M^ < 0 says so
    window = df[df.scenario == 1].sort_values("trial").mhat_min.to_numpy()
    assert window.min() > 250
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert list(summary["trial.t_l"]) == [0.0, 2.0] and "converged" in summary
    assert (tmp_path / "out" / "learning_curves.png").stat().st_size > 10_000


def test_converged_needs_a_settled_estimate():
    """e_rms flat within 5% is not enough: an estimate still moving by 3% a trial has not converged."""
    from afcjax.analysis import trials as T

    e = np.array([[4.0e-3], [3.9e-3], [3.9e-3], [3.9e-3]])
    ok = np.zeros((4, 1), int)
    settled, drifting = np.array([[290.0], [250.0], [240.0], [239.0]]), np.array([[290.0], [200.0], [130.0], [126.0]])
    assert T.converged(e, ok, [settled])[0] and not T.converged(e, ok, [drifting])[0]
    assert not T.converged(e, ok, [settled, drifting])[0]  # min, mean, max: each must settle
    assert T.converged(e, ok)[0]  # without M^, the e_rms criterion alone
    assert not T.converged(e, ok + np.array([[0], [0], [2], [0]]), [settled])[0]  # a failed trial


def test_an_interrupted_run_keeps_its_finished_chunks_and_resumes(tmp_path, monkeypatch, capsys):
    """Ctrl-C during the second of two chunks: exit 130, the first chunk kept. The rerun computes only the
    second, and its learning rows equal those of an uninterrupted run."""
    from afcjax.analysis import trials as T

    f = tmp_path / "ilc.yaml"
    f.write_text("name: resume\ntrials: 2\nmodel: {t_end: 1.0}\nbase: {trial.t_l: 0.5}\nchunk_size: 2\naxes:\n"
                 "  trial.gamma: [0.0, 0.1, 0.2]\n")
    assert ilc.main([str(f), "--out", str(tmp_path / "whole"), "--quiet"]) == 0
    real, calls = T.run, []

    def interrupted(*a, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(T, "run", interrupted)
    assert ilc.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 130
    assert "1 finished chunk(s) kept" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "out" / "chunks").iterdir()] == ["0-0.parquet"]
    calls.clear()
    monkeypatch.setattr(T, "run", lambda *a, **kw: (calls.append(1), real(*a, **kw))[1])
    assert ilc.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert len(calls) == 1  # only the chunk the interruption lost
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "out" / "learning.parquet"),
                                  pd.read_parquet(tmp_path / "whole" / "learning.parquet"))
    f.write_text(f.read_text().replace("trials: 2", "trials: 3"))  # another version of the file: refused
    assert ilc.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "--overwrite" in capsys.readouterr().err and len(list((tmp_path / "out" / "chunks").iterdir())) == 2
