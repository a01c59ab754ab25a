"""Committed figures redraw from committed data, with no simulation (python -m afcjax.figures):
a redraw of a sweep, an ILC file, a tune file and the comparison gives the committed pixels, and
missing data is named with the command that writes it."""
import shutil
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from afcjax import compare, figures, ilc, sweep, tune
from afcjax.files import io, sweepfile, tunefile
from afcjax.reports import stamp

ROOT = Path(__file__).resolve().parent.parent


def same_pixels(a: Path, b: Path) -> bool:
    return np.array_equal(mpimg.imread(a), mpimg.imread(b))


def copied(src: Path, dst: Path, names) -> Path:
    for n in names:
        shutil.copy(src / n, dst / n)
    return dst


@pytest.mark.parametrize("name", ["payload", "afc_mass"])  # a grid and its ratio-free maps; maps and trajectories
def test_a_sweep_redraws_its_committed_pixels(name, tmp_path):
    src = ROOT / "results" / name
    spec = sweepfile.load(ROOT / "sweeps" / f"{name}.yaml")
    names = ["meta.json", "heatmap.parquet"] + ([sweep.TRAJECTORY_FIGURE] if (src / "trajectories.png").exists() else [])
    written = sweep.redraw(spec, copied(src, tmp_path, names))
    assert {p.name for p in written} == {p.name for p in src.glob("*.png")}
    for png in written:
        assert same_pixels(png, src / png.name), png.name
        for key in ("afcjax-drawing", "afcjax-data"):  # the same code, drawing the committed data
            assert stamp.read(png)[key] == stamp.read(src / png.name)[key], (png.name, key)


def test_ilc_learning_curves_redraw_from_the_committed_trials(tmp_path):
    src = ROOT / "results/ilc_paper"
    spec = sweepfile.load(ROOT / "sweeps/ilc_paper.yaml", kind="ilc")
    written = ilc.redraw(spec, copied(src, tmp_path, ["meta.json", "learning.parquet", "summary.csv"]))
    assert [p.name for p in written] == ["learning_curves.png"]
    assert same_pixels(written[0], src / "learning_curves.png")


def test_a_tune_file_redraws_without_simulating(tmp_path):
    src = ROOT / "results/tune-pd"
    spec = tunefile.load(ROOT / "sweeps/tune_pd.yaml")
    names = ["history.csv", "tuned.yaml", tune.TRACES, tune.COSTS]
    written = tune.redraw(spec, copied(src, tmp_path, names), simulate_missing=False)
    for png in written:
        assert same_pixels(png, src / png.name), png.name
        assert stamp.read(png)["afcjax-data"] == stamp.read(src / png.name)["afcjax-data"], png.name


def test_missing_data_names_the_file_and_its_command(tmp_path, capsys):
    spec = sweepfile.load(ROOT / "sweeps/payload.yaml")
    with pytest.raises(io.MissingData, match=r"meta.json is missing: run `python -m afcjax.sweep \S*sweeps/payload.yaml`"):
        sweep.redraw(spec, tmp_path)
    copied(ROOT / "results/payload", tmp_path, ["meta.json"])
    with pytest.raises(io.MissingData, match=r"heatmap.parquet is missing: run `python -m afcjax.sweep \S*sweeps/payload.yaml`"):
        sweep.redraw(spec, tmp_path)
    with pytest.raises(io.MissingData, match=r"comparison_traces.parquet is missing: run `python -m afcjax.tune \S*sweeps/tune_pd.yaml`"):
        tune.redraw(tunefile.load(ROOT / "sweeps/tune_pd.yaml"),
                    copied(ROOT / "results/tune-pd", tmp_path, ["history.csv", "tuned.yaml"]), simulate_missing=False)
    assert sweep.main([str(ROOT / "sweeps/payload.yaml"), "--out", str(tmp_path / "empty"), "--redraw"]) == 2
    assert "meta.json is missing" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))
    with pytest.raises(io.MissingData, match="tuned_vs_tuned.csv"):
        compare.redraw(tmp_path)


def test_every_committed_figure_has_a_redraw():
    """Each stamped command of the committed PNGs maps onto a module with a redraw."""
    import importlib

    todo = figures.plan(figures.committed_pngs(ROOT / "results"))
    assert None not in todo and len(todo) > 30
    modules = {c.split()[2] for c in todo}
    aliases = {"afcjax.envelope": "afcjax.reports.envelope_report", "afcjax.linear": "afcjax.reports.linear_report"}
    for m in modules:
        assert callable(getattr(importlib.import_module(aliases.get(m, m)), "redraw", None)), m


def test_a_redraw_refuses_data_of_another_version_of_the_file(tmp_path):
    """Committed data made by an older version of the file is not drawn under the new file's axes."""
    import json

    src = ROOT / "results/payload"
    copied(src, tmp_path, ["heatmap.parquet"])
    meta = json.loads((src / "meta.json").read_text())
    (tmp_path / "meta.json").write_text(json.dumps({**meta, "sweep_hash": "0" * 64}))
    with pytest.raises(io.MissingData, match="another version of the file"):
        sweep.redraw(sweepfile.load(ROOT / "sweeps/payload.yaml"), tmp_path)
    assert not list(tmp_path.glob("*.png"))
