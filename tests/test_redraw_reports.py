"""The report commands' figures redraw from the data committed beside them, with no simulation:
paper, linear, ride_report, envelope and front_study. Each redraw, from a copy of its committed
files only, writes the committed PNGs with the committed stamps; missing data is named."""
import shutil
from pathlib import Path

import pytest

from afcjax.reports import envelope_report, linear_report, stamp
from afcjax import front_study, paper, ride_report

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"

FAMILIES = {  # module: (folder under results/, the data files its redraw reads there)
    "paper": (paper, "paper", ["trajectories.csv", "trajectories_1ms.parquet"]),
    "linear": (linear_report, "linear", ["modes.csv", "frf.csv", "vehicles.csv", "z_plane.csv", "root_locus.csv",
                                         "aw_psd.csv", "wheel_hop_damping.csv", "band.csv", "band_failed.csv"]),
    "ride": (ride_report, "ride", ["road_psd.csv", "comfort_vs_holding.csv", "trace.parquet", "response_psd.csv"]),
    "envelope": (envelope_report, "envelope", ["envelope.csv", "points.csv"]),
    "fronts": (front_study, "fronts", ["envelope_curve.csv", "reference.yaml"]),
}
COMMANDS = {"paper": "python -m afcjax.paper", "linear": "python -m afcjax.linear",
            "ride": "python -m afcjax.ride_report", "envelope": "python -m afcjax.envelope",
            "fronts": "python -m afcjax.front_study"}


def copy_data(family: str, dst: Path) -> Path:
    """dst/<folder>/ with the family's committed data (front_study's fronts beside it, as under results/)."""
    _, folder, names = FAMILIES[family]
    out = dst / folder
    out.mkdir()
    for name in names:
        shutil.copy(RESULTS / folder / name, out / name)
    if family == "fronts":
        for name in front_study.STUDY:
            (dst / f"tune-{name}").mkdir()
            shutil.copy(RESULTS / f"tune-{name}" / "front.csv", dst / f"tune-{name}" / "front.csv")
    return out


def own_pngs(folder: str, command: str) -> set:
    """The committed PNGs of results/<folder> that `command` draws (results/ride also holds a sweep's)."""
    return {p.name for p in (RESULTS / folder).glob("*.png") if stamp.read(p).get("afcjax-command") == command}


@pytest.mark.parametrize("family", list(FAMILIES))
def test_a_report_redraws_its_committed_figures_from_its_committed_data(family, tmp_path):
    module, folder, _ = FAMILIES[family]
    out = copy_data(family, tmp_path)
    written = module.redraw(out)
    assert {p.name for p in written} == own_pngs(folder, COMMANDS[family])
    for png in written:
        assert png.parent == out and png.stat().st_size > 10_000, png
        new, old = stamp.read(png), stamp.read(RESULTS / folder / png.name)
        for key in ("afcjax-drawer", "afcjax-drawing", "afcjax-command", "afcjax-data"):
            assert new[key] == old[key], (png.name, key)


@pytest.mark.parametrize("family, missing", [("paper", "trajectories_1ms.parquet"), ("linear", "wheel_hop_damping.csv"),
                                             ("ride", "trace.parquet"), ("envelope", "points.csv"),
                                             ("fronts", "reference.yaml")])
def test_missing_data_is_named_with_the_command_that_writes_it(family, missing, tmp_path):
    module = FAMILIES[family][0]
    out = copy_data(family, tmp_path)
    (out / missing).unlink()
    with pytest.raises(FileNotFoundError, match=missing.replace(".", r"\.") + " is missing: run `python -m afcjax"):
        module.redraw(out)
    assert not list(out.glob("*.png"))


def test_an_optional_figure_committed_without_its_data_is_refused(tmp_path):
    """band.png and comfort_vs_holding.png come from sweeps a report may not have: a redraw skips
    them without their table, but not when the figure is there to be redrawn."""
    out = copy_data("ride", tmp_path)
    (out / "comfort_vs_holding.csv").unlink()
    assert {p.name for p in ride_report.redraw(out)} == {"road_psd.png", "trace_class_c.png", "response_psd.png"}
    shutil.copy(RESULTS / "ride/comfort_vs_holding.png", out)
    with pytest.raises(FileNotFoundError, match=r"comfort_vs_holding\.csv is missing: run `python -m afcjax\.sweep "
                                                r"sweeps/ride\.yaml` and `python -m afcjax\.ride_report`"):
        ride_report.redraw(out)
    out = copy_data("linear", tmp_path)
    for name in ("band.csv", "band_failed.csv"):
        (out / name).unlink()
    assert "band.png" not in {p.name for p in linear_report.redraw(out)}
    shutil.copy(RESULTS / "linear/band.png", out)
    with pytest.raises(FileNotFoundError, match=r"band\.csv is missing: run `python -m afcjax\.sweep "
                                                r"sweeps/afc_mass_linear\.yaml` and `python -m afcjax\.linear`"):
        linear_report.redraw(out)


def test_redraw_flag_reports_missing_data_without_a_traceback(tmp_path, capsys):
    assert ride_report.main(["--out", str(tmp_path), "--redraw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "road_psd.csv is missing" in err and "Traceback" not in err
    assert front_study.main(["--out", str(tmp_path / "fronts"), "--redraw"]) == 2
    assert "front.csv is missing: run `python -m afcjax.tune" in capsys.readouterr().err
