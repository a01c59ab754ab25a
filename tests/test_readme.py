"""The README quotes committed result files; these tests keep the quotes and the files in step."""
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("name,label", [("pd", "PD (kp, kd, ka)"), ("afc", "AFC (kp, kd, ka, A, B)")])
def test_tuning_table_matches_the_committed_csvs(name, label):
    """The row is rebuilt from results/tune-<name>/comparison.csv (afcjax tune) and nelder_mead.csv
    (benchmarks/tune_baseline.py) and must appear in the README as it is."""
    comp = pd.read_csv(ROOT / f"results/tune-{name}/comparison.csv").set_index("gains")
    nm = pd.read_csv(ROOT / f"results/tune-{name}/nelder_mead.csv")
    adam = nm[nm.method == "adam"].iloc[0]
    steps, n = int(adam.evaluations), int(adam.simulations // adam.evaluations)
    assert adam.best_objective == pytest.approx(comp.loc["tuned", "objective"], rel=1e-5)
    nms = nm[nm.method == "nelder-mead"]
    quoted = "; ".join(f"{r.best_objective:.3f} after {int(r.simulations)}" + (" sims" if i == 0 else "")
                       for i, r in enumerate(nms.itertuples()))
    row = (f"| {label} | {comp.loc['paper', 'objective']:.4g} | {comp.loc['tuned', 'objective']:.4g} | "
           f"{steps * n} ({steps} steps × {n}, {int(adam.tangents)} tangents) | {quoted} |")
    assert row in README, row
