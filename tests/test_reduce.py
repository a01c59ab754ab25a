"""Streaming reductions (afcjax.runs.reduce) against pandas on the whole table, the in-memory
reference they replace: exact selection, summaries, cells, status counts and worst picks, and
their independence of how the rows are split into chunk files."""
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from afcjax.simulation import metrics as M
from afcjax.runs import reduce as R


@pytest.fixture
def small(monkeypatch):
    """A tiny gather threshold, so that every counting pass of the radix selection runs."""
    monkeypatch.setattr(R, "SMALL", 40)


@pytest.mark.parametrize("kind", ["normal", "duplicates", "infinite", "constant", "tiny"])
def test_order_statistics_match_a_full_sort(small, kind):
    rng = np.random.default_rng(3)
    v = {"normal": rng.normal(size=2001), "duplicates": rng.integers(0, 4, 3000).astype(float),
         "infinite": np.r_[rng.exponential(size=500) * 1e-300, np.inf, -np.inf, 0.0, -0.0, 1e300],
         "constant": np.full(777, -2.5), "tiny": np.r_[5e-324, 0.0, 1e-320]}[kind]
    parts = np.array_split(rng.permutation(v), 9)
    scan = lambda: ({"v": p} for p in parts)
    ranks = [0, len(v) // 3, len(v) // 2, len(v) - 1]
    got = R.order_statistics(scan, {"v": (len(v), ranks)})
    s = np.sort(v)
    assert [got["v", r] for r in ranks] == [s[r] for r in ranks]
    med = R.exact_medians(scan, {"v": len(v), "empty": 0})
    assert med["v"] == np.median(v) and np.isnan(med["empty"])


def test_sort_keys_keep_the_order_and_invert():
    v = np.array([-np.inf, -1e300, -1.5, -5e-324, 0.0, 5e-324, 2.0, 1e300, np.inf])
    k = R.sort_keys(v)
    assert (np.diff(k.astype(object)) > 0).all() and (R.key_values(k) == v).all()


def _table(rng, n=600):
    """Scenario rows of two controllers on a 6 x 5 grid with a third axis, some failed, some NaN."""
    x = np.tile(np.repeat(np.arange(6) * 50.0, 5), n // 30 + 1)[:n]
    y = np.tile(np.arange(5) * 1e3, n // 5 + 1)[:n]
    frames = []
    for label in ("pd", "afc"):
        status = rng.choice(["ok"] * 8 + ["diverged", "max_steps"], n)
        e = rng.lognormal(-5, 1, n)
        e[rng.random(n) < 0.03] = np.nan  # a metric that is NaN in some ok rows
        frames.append(pd.DataFrame({"scenario": np.arange(n), "vehicle.payload": x, "disturbance.constant.force": y,
                                    "controller": label, "e_rms": e, "mhat_min": rng.normal(290, 20, n),
                                    "status": status, "steps": rng.integers(50, 900, n)}))
    return pd.concat(frames, ignore_index=True)


def _spec(reduce="max", worst=True, ratio_to=None, y="disturbance.constant.force"):
    return SimpleNamespace(
        metrics=["e_rms", "mhat_min"], axes={"vehicle.payload": 0, "disturbance.constant.force": 0, "seed": 0},
        samples=None, n_scenarios=lambda: 600, controllers=[SimpleNamespace(label="pd"), SimpleNamespace(label="afc")],
        plot={"x": "vehicle.payload", "y": y, "reduce": reduce, "threshold": ("e_rms", 0.01), "ratio_to": ratio_to},
        trajectories={"scenarios": [7], "worst": ("e_rms", 4) if worst else None})


def _write(tmp_path, df, size):
    """The table as chunk files of `size` scenarios per controller, in job order."""
    paths = []
    for ci, (label, g) in enumerate(df.groupby("controller", sort=False)):
        for lo in range(0, len(g), size):
            p = tmp_path / f"c{ci:02d}_{lo:09d}_{size}.parquet"
            g.iloc[lo:lo + size].to_parquet(p, index=False)
            paths.append(p)
    return lambda: iter(paths)


def _reference_summary(spec, df):
    """The in-memory summary: pandas over the whole table."""
    rows, thr = [], spec.plot["threshold"]
    for label, g in df.groupby("controller", sort=False):
        ok = g.status == "ok"
        row = {"controller": label, "scenarios": len(g), "share_ok": ok.mean(),
               f"share_{thr[0]}<={thr[1]:g}": (ok & (g[thr[0]] <= thr[1])).mean()}
        for m in spec.metrics:
            worst = g[m].min() if m in M.HIGHER_IS_BETTER else g[m].max()
            row[f"{m}_worst"] = worst if ok.all() else np.nan
            row[f"{m}_median"] = g.loc[ok, m].median()
        row["steps_mean"], row["steps_max"] = g.steps.mean(), g.steps.max()
        rows.append(row)
    return pd.DataFrame(rows)


def _reference_cells(spec, df):
    x, y, red = spec.plot["x"], spec.plot["y"], spec.plot["reduce"]
    keys = ["controller", x, y]
    g = df.assign(**{m: df[m].where(df.status == "ok") for m in spec.metrics}).groupby(keys, sort=False)
    return getattr(g[spec.metrics], red)().join((df.status != "ok").groupby(
        [df[k] for k in keys], sort=False).any().rename("failed")).reset_index()


@pytest.mark.parametrize("reduce", ["max", "mean", "min"])
def test_sweep_reduction_equals_pandas_on_the_whole_table(small, tmp_path, reduce):
    rng = np.random.default_rng(11)
    df = _table(rng)
    df.loc[(df.controller == "afc"), "status"] = np.where(rng.random(600) < 0.9, "ok", "diverged")
    spec = _spec(reduce)
    red = R.sweep(spec, _write(tmp_path, df, 37))
    pd.testing.assert_frame_equal(red.summary, _reference_summary(spec, df), check_exact=True)
    ref_cells = _reference_cells(spec, df)
    exact = reduce != "mean"  # a mean is summed chunk by chunk: the same to rounding
    pd.testing.assert_frame_equal(red.cells, ref_cells, check_exact=exact, rtol=1e-13)
    assert red.rows == len(df)
    want = df.groupby("controller")["status"].value_counts().unstack(fill_value=0).to_dict("index")
    assert red.status_counts == want
    for label, g in df.groupby("controller"):  # the worst 4 by e_rms, failed first, plus the listed 7
        g = g.assign(_bad=g.status != "ok").sort_values(["_bad", "e_rms"], ascending=False, na_position="first",
                                                         kind="stable")
        assert red.picks[label] == sorted({7, *g.scenario.head(4)})


def test_sweep_reduction_does_not_depend_on_the_chunking(small, tmp_path):
    df = _table(np.random.default_rng(5))
    spec = _spec("mean")
    a = R.sweep(spec, _write(tmp_path, df, 600))
    b = R.sweep(spec, _write(tmp_path, df, 11))
    pd.testing.assert_frame_equal(a.summary, b.summary, check_exact=True)
    pd.testing.assert_frame_equal(a.cells, b.cells, rtol=1e-13)
    assert a.picks == b.picks and a.status_counts == b.status_counts


def test_plot_frame_draws_the_same_cells_as_the_scenarios(tmp_path):
    """The heatmap's cell values, failed flags and ratio check read the same off the reduced frame
    as off every scenario row."""
    from afcjax.reports import plots

    df = _table(np.random.default_rng(8))
    spec = _spec("max", ratio_to="pd")
    red = R.sweep(spec, _write(tmp_path, df, 64))
    x, y = spec.plot["x"], spec.plot["y"]
    for label in ("pd", "afc"):
        for m in ("e_rms", "mhat_min"):
            full = plots.cell_table(df[df.controller == label], x, y, m, "max")
            part = plots.cell_table(red.plot_frame[red.plot_frame.controller == label], x, y, m, "max")
            for a, b in zip(full, part):
                np.testing.assert_array_equal(a, b)
    assert set(red.plot_frame.status) == set(df.status)
    ok_pd = df[(df.controller == "pd") & (df.status == "ok")]
    assert red.positive == {m: bool((ok_pd[m] > 0).all()) for m in ("e_rms", "mhat_min")}


def test_scatter_sample_is_bounded_and_keeps_every_failure(tmp_path, monkeypatch):
    """A scatter map draws about 1 in `stride` ok scenarios, by a hash of the index (on this grid,
    where x repeats every 30 scenarios, `index % 6` would draw one payload in five), and every
    failed one."""
    monkeypatch.setattr(R, "SCATTER_POINTS", 100)
    df = _table(np.random.default_rng(2))
    spec = _spec(y=None)
    red = R.sweep(spec, _write(tmp_path, df, 50))
    frame = red.plot_frame
    assert red.cells is None and frame.attrs["stride"] == 6
    for label, g in df.groupby("controller"):
        drawn = frame[frame.controller == label]
        assert (drawn.status != "ok").sum() == (g.status != "ok").sum()
        assert 0.6 * (g.status == "ok").sum() / 6 < (drawn.status == "ok").sum() < 1.4 * (g.status == "ok").sum() / 6
        assert drawn["vehicle.payload"].nunique() == 6  # every x value is drawn


def test_a_metric_named_lowest_is_worst_at_its_minimum():
    """A summary's worst follows the declared direction: a metric whose words say lowest or
    smallest (z_s is upward, so zs_min is the deepest sag) is worst at its minimum, and one that
    says largest or highest at its maximum."""
    words = {k: m.words.split()[0] for k, m in M.DECLARED.items()}
    low = {k for k, w in words.items() if w in ("lowest", "smallest")}
    high = {k for k, w in words.items() if w in ("largest", "highest", "peak")}
    assert {"zs_min", "mhat_min", "min_damping"} <= low and "zs_max" in high
    assert low <= set(M.HIGHER_IS_BETTER) and not high & set(M.HIGHER_IS_BETTER)


def test_summary_worst_and_picks_where_nothing_failed(small, tmp_path):
    """With every scenario ok the worst values are real numbers (max, or min where lower is worse),
    and the worst picks rank ok rows: the largest e_rms, the smallest mhat_min."""
    df = _table(np.random.default_rng(4)).assign(status="ok")
    df["e_rms"] = df.e_rms.fillna(0.0)  # a NaN metric would rank first (unknown counts as worst)
    spec = _spec("max")
    red = R.sweep(spec, _write(tmp_path, df, 50))
    pd.testing.assert_frame_equal(red.summary, _reference_summary(spec, df), check_exact=True)
    assert red.summary.e_rms_worst.notna().all() and "mhat_min" in M.HIGHER_IS_BETTER
    for label, g in df.groupby("controller"):
        assert red.picks[label] == sorted({7, *g.nlargest(4, "e_rms").scenario})
    spec.trajectories["worst"] = ("mhat_min", 3)
    red = R.sweep(spec, _write(tmp_path, df, 50))
    for label, g in df.groupby("controller"):
        assert red.picks[label] == sorted({7, *g.nsmallest(3, "mhat_min").scenario})


def test_plot_frame_of_a_mean_map(tmp_path):
    from afcjax.reports import plots

    df = _table(np.random.default_rng(9))
    spec = _spec("mean")
    red = R.sweep(spec, _write(tmp_path, df, 45))
    x, y = spec.plot["x"], spec.plot["y"]
    for label in ("pd", "afc"):
        full = plots.cell_table(df[df.controller == label], x, y, "e_rms", "mean")
        part = plots.cell_table(red.plot_frame[red.plot_frame.controller == label], x, y, "e_rms", "mean")
        np.testing.assert_allclose(part[2], full[2], rtol=1e-13)
        np.testing.assert_array_equal(part[3], full[3])
