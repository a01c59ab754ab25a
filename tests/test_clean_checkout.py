"""The clean-checkout check that CI runs after the README's first command (tests/clean_checkout.py):
it accepts exactly the differences the README's reproducibility statement allows, and no others."""
import pathlib

import pandas as pd

import clean_checkout as cc

ROOT = pathlib.Path(__file__).resolve().parents[1]
SUMMARY = "results/payload/summary.csv"
HEAD = (ROOT / SUMMARY).read_text()


def _edit(column, factor, row=0):
    df = pd.read_csv(ROOT / SUMMARY)
    df.loc[row, column] = df.loc[row, column] * factor
    return df.to_csv(index=False)


def _judge(work, changes=(("M", SUMMARY),)):
    return cc.judge(list(changes), lambda p: HEAD, lambda p: work)


def test_the_first_command_is_the_main_job():
    command = cc.first_command((ROOT / "README.md").read_text())
    assert command.endswith("python -m afcjax.sweep sweeps/payload.yaml")


def test_a_table_rewritten_unchanged_passes():
    assert _judge(pd.read_csv(ROOT / SUMMARY).to_csv(index=False)) == []


def test_metrics_may_move_within_the_solver_tolerance_and_no_further():
    assert _judge(_edit("e_rms_median", 1 + 1e-6)) == []
    [problem] = _judge(_edit("e_rms_median", 1 + 1e-3, row=1))
    assert "'e_rms_median' row 1" in problem and "rtol 2e-05" in problem


def test_step_counts_may_move_by_a_few_per_cent():
    assert _judge(_edit("steps_mean", 1.02)) == []
    assert "'steps_mean'" in _judge(_edit("steps_mean", 1.10))[0]


def test_labels_counts_and_shares_must_not_move():
    assert "'share_ok'" in _judge(_edit("share_ok", 0))[0]
    df = pd.read_csv(ROOT / SUMMARY)
    df.loc[0, "controller"] = "pid"
    assert "'controller'" in _judge(df.to_csv(index=False))[0]
    assert "row count" in _judge(pd.read_csv(ROOT / SUMMARY).head(1).to_csv(index=False))[0]


def test_a_figure_may_change_only_with_its_table():
    png = "results/payload/heatmap_e_rms.png"
    assert _judge(HEAD, [("M", SUMMARY), ("M", png)]) == []
    assert _judge(HEAD, [("M", png)]) == [f"{png}: changed although no table did"]


def test_untracked_deleted_and_meta_changes_fail():
    problems = _judge(HEAD, [("??", "results/payload/cells_2.csv"), ("D", SUMMARY),
                             ("M", "results/payload/meta.json")])
    assert [p.split(":")[0] for p in problems] == ["results/payload/cells_2.csv", SUMMARY,
                                                   "results/payload/meta.json"]
    assert "untracked" in problems[0] and "status D" in problems[1]
