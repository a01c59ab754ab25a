"""The paper's stated results (MODEL.md section 7): afcjax's figures against the independent
reference model's values (tests/reference.py), and the paper's own, looser claims."""
import numpy as np
import reference


def test_pd_pushed_far_down(paper_runs):
    pd = paper_runs["pd"].metrics.iloc[0]
    ref, _ = reference.run_cached("pd")
    assert abs(pd.zs_min - ref["zs_min"]) < 1e-3  # the figure, to 1 mm
    assert abs(pd.e_max_after_2s - ref["e_max_after_2s"]) < 1e-4
    assert -0.20 <= pd.zs_min <= -0.12  # the paper: "about 17 cm" down during the hole
    assert pd.e_max_after_2s > 0.1  # the paper: never reaches the 0.04 m reference


def test_afc_tracks_reference(paper_runs):
    afc = paper_runs["afc"].metrics.iloc[0]
    ref, _ = reference.run_cached("afc")
    assert abs(afc.zs_min - ref["zs_min"]) < 1e-3
    assert abs(afc.e_max_after_2s - ref["e_max_after_2s"]) < 1e-4  # the figure, to 0.1 mm
    assert afc.e_max_after_2s < 0.005  # the paper: AFC follows the reference to the end
    assert abs(afc.zs_final - 0.04) < 0.005


def test_afc_needs_more_force(paper_runs):
    assert paper_runs["afc"].metrics.fa_peak[0] > paper_runs["pd"].metrics.fa_peak[0]


def test_paper_outputs(paper_runs, tmp_path):
    from afcjax import paper

    summary = paper.write(paper_runs, tmp_path)
    assert list(summary.controller) == ["passive", "pd", "afc"]
    assert np.isnan(summary.set_index("controller").loc["pd", "mhat_final"])
    for name in ("fig10_body_travel", "fig11_body_accel_closeup", "fig12_body_accel_road",
                 "fig13_actuator_force", "fig14_track_error"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    import pandas as pd

    tr = pd.read_csv(tmp_path / "trajectories.csv")
    assert list(tr.columns) == ["t", "controller", "zs", "zu", "zr", "e", "accel", "fa", "mhat"]
    assert np.allclose(np.diff(tr[tr.controller == "pd"].t), 0.01)
