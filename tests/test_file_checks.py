"""What a file names is checked against what the run reads: no silent no-op (warnings), and
`afcjax linear FILE` analyses each controller with its own base (in-process, no simulation)."""
import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from afcjax import linear
from afcjax.reports import linear_report
from afcjax.files import sweepfile


def load(tmp_path, text):
    f = tmp_path / "s.yaml"
    f.write_text(textwrap.dedent(text))
    return sweepfile.load(f)


@pytest.mark.parametrize("body,needle", [
    ("base: {sensors: {accel_bias: 0.1}}\ncontrollers: [pd]\n", "base.sensors.accel_bias is set but no controller"),
    ("base: {disturbance: {road: {seed: 3}}}\nmodel: {road: step}\ncontrollers: [pd]\n",
     "base.disturbance.road.seed is set but no controller"),
    ("base: {ride: {delay: 1.0}}\ncontrollers: [pd]\n", "base.ride.delay is set but no controller"),
    ("controllers: [pd]\naxes:\n  stops.k: {values: [1.0e5, 2.0e5]}\n", "stops.k is swept but controller 'pd'"),
    ("controllers: [pd]\naxes:\n  sensors.seed: {values: [0, 1]}\n", "sensors.seed is swept but controller 'pd'"),
    ("controllers: [pd]\nmetrics: [max_real_pole]\naxes:\n  disturbance.constant.onset: {values: [0, 1]}\n",
     "disturbance.constant.onset is swept but the linear analysis does not read it"),
], ids=["accel-bias-under-pd", "seed-on-step-road", "ride-delay-ride-off", "stops-k-without-gap", "seed-without-noise",
        "linear-onset"])
def test_a_setting_nothing_reads_is_warned(tmp_path, body, needle):
    spec = load(tmp_path, "name: s\nmodel: {t_end: 1.0}\n" + body if "model:" not in body else "name: s\n" + body)
    assert any(needle in w for w in spec.warnings), spec.warnings


def test_settings_that_are_read_are_not_warned(tmp_path):
    spec = load(tmp_path, """\
        name: s
        model: {t_end: 1.0}
        base: {sensors: {accel_bias: 0.1, position_noise: 1.0e-4}, stops: {gap: 0.08}}
        controllers: [pd, afc]
        axes:
          stops.k: {values: [1.0e5, 2.0e5]}
          sensors.seed: {values: [0, 1]}
        """)
    assert spec.warnings == []


def test_linear_file_uses_each_controllers_own_base(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("name: s\nmodel: {t_end: 1.0}\ncontrollers:\n  - {controller: pd, label: stiff, base: {gains: {kp: 0.9}}}\n"
                 "  - {controller: pd, label: plain}\n")
    ctrls, over = linear_report._selection(SimpleNamespace(file=str(f), controller=None))
    _, _, models = linear_report.tables(ctrls, over)
    own = linear.modes(linear.analyse("pd", overrides={"gains.kp": 0.9})[0])["eig"][0]
    plain = linear.modes(linear.analyse("pd")[0])["eig"][0]
    np.testing.assert_allclose(np.sort_complex(models["stiff"][1]["eig"][0]), np.sort_complex(own), rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(models["plain"][1]["eig"][0]), np.sort_complex(plain), rtol=1e-12)
    assert not np.allclose(np.sort_complex(own), np.sort_complex(plain), rtol=1e-3)


def test_a_sweep_without_axes_runs_one_scenario_and_draws_no_map(tmp_path):
    from afcjax import sweep

    spec = load(tmp_path, "name: one\nmodel: {t_end: 0.5}\ncontrollers: [pd]\naxes: {}\nmetrics: [e_rms]\n")
    df = sweep.run(spec, tmp_path / "out", quiet=True)
    assert len(df) == 1 and df.status[0] == "ok" and (tmp_path / "out" / "summary.csv").exists()
    assert not list((tmp_path / "out").glob("heatmap_*"))


# each command's input file, where it takes one
INPUTS = {"sweep": ["sweeps/payload.yaml"], "tune": ["sweeps/tune_pd.yaml"], "ilc": ["sweeps/ilc_paper.yaml"],
          "compare": ["sweeps/tune_pd.yaml"]}


@pytest.mark.parametrize("command", ["sweep", "tune", "ilc", "ride", "paper", "fronts", "compare", "linear"])
def test_an_output_that_cannot_be_written_is_refused_before_work(tmp_path, capsys, command):
    """--out a dangling symbolic link: exit 2 and a message, before anything is computed."""
    from afcjax import cli

    link = tmp_path / "gone"
    link.symlink_to(tmp_path / "nowhere")
    assert cli.main([command, *INPUTS.get(command, []), "--out", str(link)]) == 2
    err = capsys.readouterr().err
    assert "symbolic link" in err and "does not exist" in err and "Traceback" not in err


@pytest.mark.parametrize("command", ["sweep", "tune", "ilc", "ride", "paper", "fronts", "compare", "linear"])
def test_a_folder_without_write_permission_is_refused_before_work(tmp_path, capsys, monkeypatch, command):
    """--out inside a folder the user may not write: exit 2 and a message naming it, before anything is
    computed. This VM and CI run as root, whom the kernel lets write anywhere, so the permission is
    denied through os.access, the call io.check_out asks."""
    import os

    from afcjax import cli

    locked = tmp_path / "locked"
    locked.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if os.fspath(p) == str(locked) else real(p, mode, **kw))
    assert cli.main([command, *INPUTS.get(command, []), "--out", str(locked / "out")]) == 2
    err = capsys.readouterr().err
    assert f"cannot write into {locked}" in err and "Traceback" not in err and not (locked / "out").exists()


@pytest.mark.parametrize("gains,needle", [("{kp: 1.0, kq: 2.0}", "unknown parameter 'gains.kq'"),
                                          ("{kp: 1.0, ki: 2.0}", "pd does not read gains.ki"),
                                          ("{kp: 1.0, ka: -3.0}", "'gains.ka' must be a number >= 0")])
def test_compare_checks_a_hand_edited_tuned_file(tmp_path, monkeypatch, capsys, gains, needle):
    from pathlib import Path

    from afcjax import compare

    tune = tmp_path / "t.yaml"
    tune.write_text((Path(__file__).parent.parent / "sweeps" / "tune_pd_common.yaml").read_text())
    (tmp_path / "results" / "tune-pd_common").mkdir(parents=True)
    (tmp_path / "results" / "tune-pd_common" / "tuned.yaml").write_text(f"base:\n  gains: {gains}\n")
    monkeypatch.chdir(tmp_path)
    assert compare.main([str(tune), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "tuned.yaml:2" in err and "Traceback" not in err


def test_compare_refuses_a_run_shorter_than_its_ride_window(tmp_path, capsys):
    from pathlib import Path

    from afcjax import compare

    tune = tmp_path / "t.yaml"
    tune.write_text((Path(__file__).parent.parent / "sweeps" / "tune_pd_common.yaml").read_text()
                    + "model: {t_end: 5.0}\n")
    assert compare.main([str(tune), "--out", str(tmp_path / "out")]) == 2
    assert "t_w = onset + fade + ride.delay = 6 s" in capsys.readouterr().err


def test_a_rerun_computes_nothing_says_so_and_keeps_meta(tmp_path, capsys):
    from afcjax import sweep

    f = tmp_path / "s.yaml"
    f.write_text("name: two\nmodel: {t_end: 0.5}\ncontrollers: [pd]\naxes:\n  vehicle.payload: {values: [0, 100]}\n")
    out = tmp_path / "out"
    assert sweep.main([str(f), "--out", str(out), "-q"]) == 0
    meta, run = (out / "meta.json").read_bytes(), (out / "run.json").read_bytes()
    capsys.readouterr()
    assert sweep.main([str(f), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "1 of 1 chunk(s) were computed by an earlier run" in said and "nothing to compute" in said
    assert "all computed by an earlier run" in said and (out / "meta.json").read_bytes() == meta
    assert (out / "run.json").read_bytes() == run  # the timing of the run that computed the chunk
    ran = sweep.run(sweep.sweepfile.load(f), out, quiet=True, load=False)  # the CLI's path: the table is not read back
    assert (ran.rows, ran.computed_chunks) == (2, 0)
    assert ran.summary.scenarios.tolist() == [2] and ran.summary.share_ok.tolist() == [1.0]


def test_compare_redraw_draws_from_the_csv_alone(tmp_path, capsys):
    import pandas as pd

    from afcjax import compare

    assert compare.main(["--redraw", "--out", str(tmp_path)]) == 2
    assert "tuned_vs_tuned.csv is missing: run `python -m afcjax.compare`" in capsys.readouterr().err
    t = pd.read_csv(Path(__file__).parent.parent / "results/compare/tuned_vs_tuned.csv")
    t.to_csv(tmp_path / "tuned_vs_tuned.csv", index=False)
    assert compare.main(["--redraw", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "tuned_vs_tuned.png").stat().st_size > 10_000


def test_ctrl_c_in_tune_keeps_the_finished_steps(tmp_path, monkeypatch, capsys):
    """A KeyboardInterrupt at the third update (as Ctrl-C would raise it) exits 130 with the best gains so far."""
    import optax
    import pandas as pd
    import yaml

    from afcjax import tune

    f = tmp_path / "t.yaml"
    f.write_text("name: t\ncontroller: pd\nmodel: {t_end: 1.0}\ntune:\n  kp: {init: 0.3, bounds: [0.1, 1.0]}\n"
                 "objective: {weights: {e_rms: 1.0}}\noptimizer: {name: adam, learning_rate: 0.1, steps: 10, tol: 0}\n")
    calls, real = [], optax.apply_updates

    def interrupt_third(x, u):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(x, u)

    monkeypatch.setattr(optax, "apply_updates", interrupt_third)
    assert tune.main([str(f), "--out", str(tmp_path / "out"), "-q"]) == 130
    assert "interrupted after 3 iteration(s)" in capsys.readouterr().err
    hist = pd.read_csv(tmp_path / "out" / "history.csv")
    tuned = yaml.safe_load((tmp_path / "out" / "tuned.yaml").read_text())["base"]["gains"]["kp"]
    assert len(hist) == 3 and tuned == pytest.approx(hist.kp[hist.objective.idxmin()], rel=1e-7)  # csv: 8 digits
