"""Committed figures are current: each stamped PNG (afcjax.reports.stamp) was drawn by today's drawing code,
and every committed figure is stamped (sweep, ILC, paper, linear, tune, envelope, fronts and ride)."""
import importlib
import subprocess
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from afcjax.reports import plots, stamp

ROOT = Path(__file__).resolve().parent.parent


def committed_pngs():
    try:
        out = subprocess.run(["git", "ls-files", "results"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
        return [ROOT / p for p in out.split() if p.endswith(".png")]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: what is on disk
        return sorted((ROOT / "results").rglob("*.png"))


def drawer(qualified: str):
    module, _, name = qualified.rpartition(".")
    return getattr(importlib.import_module(module), name)


def test_the_stamp_round_trips(tmp_path):
    fig = plt.figure()
    stamp.save_png(fig, tmp_path / "f.png", plots.heatmap_figure, "python -m afcjax.sweep x.yaml")
    plt.close(fig)
    meta = stamp.read(tmp_path / "f.png")
    assert meta["afcjax-command"] == "python -m afcjax.sweep x.yaml"
    assert meta["afcjax-drawer"] == "afcjax.reports.plots.heatmap_figure"
    assert meta["afcjax-drawing"] == stamp.drawing_hash(plots.heatmap_figure)


def test_a_drawing_change_changes_the_hash(monkeypatch):
    """The hash sees the constants a drawing reads (here the log-scale threshold), not only its source."""
    before = stamp.drawing_hash(plots.heatmap_figure)
    monkeypatch.setattr(plots, "LOG_SPAN", plots.LOG_SPAN + 1)
    assert stamp.drawing_hash(plots.heatmap_figure) != before


def test_committed_figures_are_drawn_by_the_current_code():
    pngs = committed_pngs()
    assert pngs
    stale, unstamped = [], []
    for png in pngs:
        meta = stamp.read(png)
        rel = png.relative_to(ROOT).as_posix()
        if "afcjax-drawing" not in meta or "afcjax-data" not in meta:  # every command's figures are stamped
            unstamped.append(rel)
            continue
        if meta["afcjax-drawing"] != stamp.drawing_hash(drawer(meta["afcjax-drawer"])):
            stale.append(f"{rel} (rerun: {meta['afcjax-command']})")
    assert not unstamped, f"figures without a stamp: {unstamped}"
    assert not stale, "figures drawn by older code: " + "; ".join(stale)


@pytest.mark.parametrize("name", ["heatmap_e_max_after_2s.png"])
def test_a_sweep_figure_names_its_command(name):
    meta = stamp.read(ROOT / "results/payload_hw" / name)
    assert meta["afcjax-command"] == "python -m afcjax.sweep sweeps/payload_hw.yaml"


def test_the_hash_follows_names_imported_inside_a_drawing(monkeypatch):
    """heatmap_figure imports metrics.declared in its body: the metric declarations count."""
    from afcjax.simulation import metrics

    before = stamp.drawing_hash(plots.heatmap_figure)
    monkeypatch.setitem(metrics.DECLARED, "aw", metrics.DECLARED["aw"]._replace(words="comfort"))
    assert stamp.drawing_hash(plots.heatmap_figure) != before


def test_tune_redraw_needs_its_results(tmp_path, capsys):
    """`afcjax tune FILE --redraw` without results in --out: exit 2, what to run first, nothing written."""
    from afcjax import tune

    rc = tune.main([str(ROOT / "sweeps/front_pd.yaml"), "--out", str(tmp_path / "none"), "--redraw"])
    assert rc == 2 and "front.csv" in capsys.readouterr().err and not (tmp_path / "none").exists()


def test_a_front_figure_redraws_from_its_csv(tmp_path):
    """--redraw of a shipped front: the same pixels as the committed figure, and a stamp naming its command."""
    import shutil

    import matplotlib.image as mpimg
    import numpy as np

    from afcjax import tune

    src = ROOT / "results/tune-front_pd"
    shutil.copy(src / "front.csv", tmp_path / "front.csv")
    assert tune.main([str(ROOT / "sweeps/front_pd.yaml"), "--out", str(tmp_path), "--redraw"]) == 0
    assert np.array_equal(mpimg.imread(tmp_path / "front.png"), mpimg.imread(src / "front.png"))
    assert stamp.read(tmp_path / "front.png")["afcjax-command"].endswith("sweeps/front_pd.yaml")


def test_the_data_hash_sees_the_numbers_and_words_drawn():
    def fig_of(y, title="t"):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], y)
        ax.pcolormesh(np.arange(3), np.arange(2), np.array([[0.0, 1, 2], [3, 4, np.nan]]), shading="nearest")
        ax.set_title(title)
        h = stamp.data_hash(fig)
        plt.close(fig)
        return h

    assert fig_of([1.0, 2, 3]) == fig_of([1.0, 2, 3])
    assert fig_of([1.0, 2, 3]) != fig_of([1.0, 2, 3.000001]) and fig_of([1.0, 2, 3]) != fig_of([1.0, 2, 3], "u")
