"""The clean-checkout check that CI runs after the README's first command (tests/clean_checkout.py):
it accepts exactly the differences the README's reproducibility statement allows, and no others."""
import io
import pathlib

import pandas as pd

import clean_checkout as cc

ROOT = pathlib.Path(__file__).resolve().parents[1]
SUMMARY = "results/payload/summary.csv"
HEATMAP = "results/payload/heatmap.parquet"
HEAD = (ROOT / SUMMARY).read_bytes()


def _edit(column, factor, row=0, path=SUMMARY):
    df = cc.read_table(path, (ROOT / path).read_bytes())
    value = df.loc[row, column] * factor
    df.loc[row, column] = round(value) if pd.api.types.is_integer_dtype(df[column]) else value
    if path.endswith(".parquet"):
        buf = io.BytesIO()
        df.to_parquet(buf)
        return buf.getvalue()
    return df.to_csv(index=False).encode()


def _judge(work, changes=(("M", SUMMARY),)):
    return cc.judge(list(changes), lambda p: (ROOT / p).read_bytes(), lambda p: work)


def test_the_first_command_is_the_main_job():
    command = cc.first_command((ROOT / "README.md").read_text())
    assert command.endswith("python -m afcjax.sweep sweeps/payload.yaml")


def test_a_table_rewritten_unchanged_passes():
    assert _judge(pd.read_csv(ROOT / SUMMARY).to_csv(index=False).encode()) == []


def test_metrics_may_move_within_the_solver_tolerance_and_no_further():
    assert _judge(_edit("e_rms_median", 1 + 2e-5)) == []
    [problem] = _judge(_edit("e_rms_median", 1 + 1e-3, row=1))
    assert "'e_rms_median' row 1" in problem and "rtol 0.0001" in problem


def test_step_counts_may_move_as_far_as_between_two_cpus():
    assert _judge(_edit("steps_mean", 1.11)) == [] and _judge(_edit("steps_max", 1.1)) == []  # an int column
    assert "'steps_mean'" in _judge(_edit("steps_mean", 1.25))[0]


def test_labels_counts_and_shares_must_not_move():
    assert "'share_ok'" in _judge(_edit("share_ok", 0))[0]
    df = pd.read_csv(ROOT / SUMMARY)
    df.loc[0, "controller"] = "pid"
    assert "'controller'" in _judge(df.to_csv(index=False).encode())[0]
    assert "row count" in _judge(pd.read_csv(ROOT / SUMMARY).head(1).to_csv(index=False).encode())[0]


def test_the_map_data_is_held_to_the_same_bounds():
    assert _judge(_edit("e_rms", 1 + 2e-5, row=7, path=HEATMAP), [("M", HEATMAP)]) == []
    [problem] = _judge(_edit("e_rms", 1.01, row=7, path=HEATMAP), [("M", HEATMAP)])
    assert problem.startswith(f"{HEATMAP}: column 'e_rms' row 7")


def test_a_figure_may_change_only_with_a_table_in_its_folder():
    png = "results/payload/heatmap_e_rms.png"
    assert _judge(HEAD, [("M", SUMMARY), ("M", png)]) == []
    assert _judge(HEAD, [("M", png)]) == [f"{png}: changed although no table in its folder did"]
    other = "results/ride/heatmap_aw.png"
    assert _judge(HEAD, [("M", SUMMARY), ("M", other)]) == [f"{other}: changed although no table in its folder did"]


def test_untracked_deleted_and_meta_changes_fail():
    problems = _judge(HEAD, [("??", "results/payload/cells_2.csv"), ("D", SUMMARY),
                             ("M", "results/payload/meta.json")])
    assert [p.split(":")[0] for p in problems] == ["results/payload/cells_2.csv", SUMMARY,
                                                   "results/payload/meta.json"]
    assert "untracked" in problems[0] and "status D" in problems[1]
