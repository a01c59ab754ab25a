"""Sweep files: grid expansion, validation, execution, resume, outputs."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import matplotlib.colors
import numpy as np
import pandas as pd
import pytest

import afcjax
from afcjax.files import io, sweepfile
from afcjax import sweep

SMALL = """\
name: tiny
model: {t_end: 2.5}
controllers: [pd, afc]
axes:
  vehicle.payload: {values: [0, 250, 500]}
  disturbance.constant.force: {linspace: [0, 5000, 3]}
metrics: [e_max_after_2s, e_rms]
plot: {x: vehicle.payload, y: disturbance.constant.force, threshold: {metric: e_max_after_2s, value: 0.005}}
chunk_size: 4
"""


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def stop_after(n):
    """sweep.run's after_chunk: a deterministic interruption once n chunks are on disk."""
    def hook(done):
        if done >= n:
            raise KeyboardInterrupt(f"stopped after {n} chunks")
    return hook


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    spec = sweepfile.load(write(d, SMALL))
    df = sweep.run(spec, d / "out", quiet=True)
    return spec, df, d / "out"


def test_grid_expansion(tmp_path):
    spec = sweepfile.load(write(tmp_path, SMALL.replace("{linspace: [0, 5000, 3]}", "{logspace: [10, 1000, 3]}")))
    sc = spec.scenarios()
    assert spec.n_scenarios() == 9
    assert list(sc["vehicle.payload"]) == [0, 0, 0, 250, 250, 250, 500, 500, 500]
    assert np.allclose(sc["disturbance.constant.force"][:3], [10, 100, 1000])


def test_actuator_branches_follow_the_sweep_values(tmp_path):
    """A sweep compiles the lag / saturation branches exactly when some scenario needs them."""
    def static(text):
        spec = sweepfile.load(write(tmp_path, text))
        return sweep.static_for(spec, spec.controllers[0])

    plain = static(SMALL)
    assert plain.branches.lag is False and plain.branches.saturation is False
    lagged = static(SMALL.replace("disturbance.constant.force: {linspace: [0, 5000, 3]}", "actuator.tau: {values: [0, 0.01]}")
                    .replace("y: disturbance.constant.force", "y: actuator.tau"))
    assert lagged.branches.lag is True and lagged.branches.saturation is False
    capped = static(SMALL.replace("name: tiny", "name: tiny\nbase: {actuator: {f_max: 3000}}"))
    assert capped.branches.lag is False and capped.branches.saturation is True


def test_lhs_samples_cover_each_stratum(tmp_path):
    text = SMALL.split("axes:")[0] + "samples: {n: 20, method: lhs, seed: 3, ranges: {vehicle.payload: [0, 500]}}\n"
    sc = sweepfile.load(write(tmp_path, text)).scenarios()["vehicle.payload"]
    assert sorted(np.floor(sc / 25).astype(int)) == list(range(20))


BAD = [
    ("nmae: x\n", "nmae", "did you mean 'name'"),
    (SMALL.replace("vehicle.payload: {values", "vehicle.paylod: {values"), "axes.vehicle.paylod", "vehicle.payload"),
    (SMALL.replace("chunk_size: 4", "chunk_size: four"), "chunk_size", "integer"),
    (SMALL.replace("{values: [0, 250, 500]}", "{values: []}"), "axes.vehicle.payload", "empty"),
    (SMALL.replace("{values: [0, 250, 500]}", "{values: [0, -5]}"), "axes.vehicle.payload", ">= 0"),
    (SMALL.replace("controllers: [pd, afc]", "controllers: [pd, lqr]"), "controllers[1].controller", "one of"),
    (SMALL.replace("t_end: 2.5", "t_end: -1"), "model.t_end", "(0, 3600]"),
    (SMALL.replace("model: {t_end: 2.5}", "base: {vehicle: {kt: 0}}"), "base.vehicle.kt", "> 0"),
    (SMALL.replace("metrics: [e_max_after_2s, e_rms]", "metrics: [e_max]"), "metrics[0]", "one of"),
    (SMALL.replace("name: tiny", "name: tiny\n  bad: [1"), "", "YAML syntax"),
]


@pytest.mark.parametrize("text,key,needle", BAD)
def test_validation_errors_name_file_key_and_line(tmp_path, text, key, needle):
    f = write(tmp_path, text)
    with pytest.raises(io.FileError) as e:
        sweepfile.load(f)
    msg = str(e.value)
    assert str(f) in msg and needle in msg and key in msg
    assert e.value.line is not None or "no such file" in msg


def test_missing_file(tmp_path):
    with pytest.raises(io.FileError, match="no such file"):
        sweepfile.load(tmp_path / "nope.yaml")


def test_error_line_number(tmp_path):
    f = write(tmp_path, SMALL.replace("chunk_size: 4", "chunk_size: -3"))
    with pytest.raises(io.FileError) as e:
        sweepfile.load(f)
    assert e.value.line == SMALL.splitlines().index("chunk_size: 4") + 1


def test_mangled_files_always_give_a_clear_error(tmp_path):
    """Property: any mangling of a valid file loads or raises FileError with a message; never anything else."""
    from hypothesis import HealthCheck, given, settings, strategies as st

    lines = SMALL.splitlines()

    @settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(st.integers(0, len(lines) - 1), st.sampled_from(["drop", "dup", "junk", "indent", "value"]),
           st.text(alphabet="abc:[]{}-, 0.9#'\"", max_size=12))
    def check(i, how, junk):
        mangled = list(lines)
        if how == "drop":
            del mangled[i]
        elif how == "dup":
            mangled.insert(i, mangled[i])
        elif how == "junk":
            mangled[i] = mangled[i] + junk
        elif how == "indent":
            mangled[i] = "   " + mangled[i]
        else:
            head = mangled[i].split(":")[0]
            mangled[i] = f"{head}: {junk}"
        f = tmp_path / "m.yaml"
        f.write_text("\n".join(mangled) + "\n")
        try:
            sweepfile.load(f)
        except io.FileError as e:
            assert str(f) in str(e) and len(str(e)) > len(str(f)) + 5

    check()


def test_cli_bad_file_exit_2_no_traceback_nothing_written(tmp_path):
    f = write(tmp_path, SMALL.replace("vehicle.payload: {values", "vehicle.payloda: {values"))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "afcjax.sweep", str(f), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "vehicle.payloda" in r.stderr and str(f) in r.stderr
    assert not out.exists()


def test_rows_equal_single_scenario_api_calls(tiny_run):
    spec, df, _ = tiny_run
    assert len(df) == 18 and set(df.controller) == {"pd", "afc"}
    for _, row in df[df.scenario.isin([1, 8])].iterrows():
        one = afcjax.simulate(row.controller, t_end=2.5, overrides={
            "vehicle.payload": row["vehicle.payload"],
            "disturbance.constant.force": row["disturbance.constant.force"]}).metrics.iloc[0]
        assert row.steps == one.steps and row.status == one.status
        for m in ("e_rms", "zs_min", "fa_peak", "itae"):
            assert row[m] == pytest.approx(one[m], rel=1e-10)


def test_outputs_and_meta(tiny_run):
    spec, df, out = tiny_run
    for f in ("results.parquet", "results.csv", "summary.csv", "meta.json",
              "heatmap_e_max_after_2s.png", "heatmap_e_rms.svg"):
        assert (out / f).exists(), f
    res, meta = sweep.load_results(out)
    assert meta["sweep_hash"] == spec.hash and meta["device_count"] >= 1
    assert meta["units"]["vehicle.payload"] == "kg" and meta["units"]["e_rms"] == "m"
    assert set(res.columns) >= {"vehicle.payload", "disturbance.constant.force", "controller", "status", "steps"}
    csv = pd.read_csv(out / "results.csv")
    assert len(csv) == len(res)
    num = res.select_dtypes("number").columns  # the CSV keeps every bit (NaN as an empty field)
    np.testing.assert_array_equal(csv[num].to_numpy(), res[num].to_numpy())
    assert (csv.status == res.status).all()
    summ = pd.read_csv(out / "summary.csv")
    assert list(summ.controller) == ["pd", "afc"]
    assert summ.set_index("controller").loc["afc", "share_e_max_after_2s<=0.005"] == 1.0


def test_heatmap_figure_objects(tiny_run):
    from afcjax.reports import plots

    spec, df, _ = tiny_run
    fig = plots.heatmap_figure(spec, df, "e_max_after_2s")
    panels = [a for a in fig.axes if a.get_title() in ("pd", "afc")]
    assert [a.get_title() for a in panels] == ["pd", "afc"]
    assert panels[0].get_xlabel() == "payload (kg)"
    assert panels[0].get_ylabel() == "constant force (N)"
    title = fig.legends[0].get_title().get_text()
    assert "x: vehicle.payload, y: disturbance.constant.force" in title and "colour: e_max_after_2s" in title
    cbar = [a for a in fig.axes if a not in panels]
    assert len(cbar) == 1 and cbar[0].get_ylabel().startswith("largest track error after 2 s (m), ")
    failed = (df.status != "ok").any()  # the failed entry is there exactly when some cell failed
    assert any("failed" in t.get_text() for t in fig.legends[0].get_texts()) == failed
    # the scale follows the data: log where the panels together span more than 30x, and says so
    v = df.e_max_after_2s[df.status == "ok"]
    log = v.max() / v.min() > 30
    assert isinstance(panels[0].collections[0].norm, matplotlib.colors.LogNorm) == log
    assert cbar[0].get_ylabel().endswith("log scale" if log else "linear scale")


def test_failed_cells_are_marked(tmp_path):
    """A diverging cell is hatched, never coloured as a number."""
    from afcjax.reports import plots

    text = """\
    name: unstable
    model: {t_end: 1.0}
    controllers: [{controller: afc, loop: sampled, mass: fixed}]
    axes:
      afc.mass0_ratio: {values: [1.0, 2.5]}
      afc.Ts: {values: [0.002, 0.004]}
    chunk_size: 4
    trajectories: {scenarios: [0, 2]}
    """
    spec = sweepfile.load(write(tmp_path, text))
    df = sweep.run(spec, tmp_path / "o", quiet=True)
    assert set(df.status[df["afc.mass0_ratio"] == 2.5]) == {"diverged"}
    tr = pd.read_parquet(tmp_path / "o" / "trajectories.parquet")
    assert sorted(set(tr.scenario)) == [0, 2]
    assert tr[tr.scenario == 0].zs.notna().all()
    assert np.isnan(tr[tr.scenario == 2].zs.iloc[-1])  # after divergence: NaN, not a number
    assert (tmp_path / "o" / "trajectories.png").exists()
    assert df.e_rms[df.status != "ok"].isna().all()
    fig = plots.heatmap_figure(spec, df, "e_rms")
    hatched = [c for a in fig.axes for c in a.collections if c.get_hatch()]
    assert hatched


def chunk_files(out):
    """{name: (inode, mtime_ns)} of the finished chunks: a recomputed chunk gets a new file."""
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "chunks").glob("*.parquet")}


def test_resume_recomputes_only_the_missing_chunks(tmp_path, tiny_run):
    _, full, _ = tiny_run
    spec = sweepfile.load(write(tmp_path, SMALL))
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep.run(spec, out, quiet=True, after_chunk=stop_after(2))
    before = chunk_files(out)
    assert len(before) == 2 and not (out / "results.parquet").exists()
    resumed = sweep.run(spec, out, quiet=True)
    pd.testing.assert_frame_equal(resumed, full, check_exact=True)
    after = chunk_files(out)
    assert len(after) == 6 and {k: after[k] for k in before} == before  # the finished two untouched
    _, meta = sweep.load_results(out)
    assert (meta["resumed_chunks"], meta["computed_chunks"]) == (2, 4)  # 2 controllers x 3 chunks of 4


def test_changed_file_refused_without_overwrite_and_replaced_with_it(tmp_path, tiny_run):
    _, full, done = tiny_run
    out = tmp_path / "out"
    shutil.copytree(done, out)  # a copy: the fixture's folder stays as it was
    before = chunk_files(out)
    spec = sweepfile.load(write(tmp_path, SMALL.replace("name: tiny", "name: tiny  # edited")))
    with pytest.raises(sweep.Refused, match="--overwrite"):
        sweep.run(spec, out, quiet=True)
    assert chunk_files(out) == before
    df = sweep.run(spec, out, quiet=True, overwrite=True)
    pd.testing.assert_frame_equal(df, full, check_exact=True)
    after = chunk_files(out)
    assert after.keys() == before.keys() and all(after[k] != before[k] for k in before)  # all recomputed
    _, meta = sweep.load_results(out)
    assert (meta["resumed_chunks"], meta["computed_chunks"], meta["sweep_hash"]) == (0, 6, spec.hash)


def test_real_kill_then_resume(tmp_path, tiny_run):
    """SIGKILL a sweep subprocess while it pauses after its first chunk (so exactly one is on disk);
    the rerun recomputes the other five and finishes identically."""
    _, full, _ = tiny_run
    f = write(tmp_path, SMALL)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "afcjax.sweep", str(f), "--out", str(out), "--quiet"]
    paused = ("import sys, time; from afcjax import sweep; "  # pause after each chunk: the kill lands in it
              "sys.exit(sweep.main(sys.argv[1:], hooks={'after_chunk': lambda n: time.sleep(600)}))")
    with open(tmp_path / "stderr.txt", "w") as err:
        proc = subprocess.Popen([sys.executable, "-c", paused, *cmd[3:]], stdout=subprocess.DEVNULL, stderr=err)
        deadline = time.monotonic() + 300
        while not list(out.glob("chunks/*.parquet")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        alive = proc.poll() is None
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert alive, (tmp_path / "stderr.txt").read_text()
    assert len(chunk_files(out)) == 1 and not (out / "results.parquet").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    res = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(res, full, check_exact=True)
    _, meta = sweep.load_results(out)
    assert (meta["resumed_chunks"], meta["computed_chunks"]) == (1, 5)


def test_sigint_exits_130_with_a_message_and_resumes(tmp_path, tiny_run):
    """Ctrl-C as a terminal sends it (SIGINT to the process, here while it pauses after its first
    chunk): exit 130, a one-line message that says how to resume, no traceback; the finished
    chunk stays on disk and the rerun computes only the other five."""
    _, full, _ = tiny_run
    f = write(tmp_path, SMALL)
    out = tmp_path / "out"
    paused = ("import sys, time; from afcjax import sweep; "
              "sys.exit(sweep.main(sys.argv[1:], hooks={'after_chunk': lambda n: time.sleep(600)}))")
    proc = subprocess.Popen([sys.executable, "-c", paused, str(f), "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not list(out.glob("chunks/*.parquet")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "rerun the same command to resume" in err and "Traceback" not in err
    assert len(chunk_files(out)) == 1 and not (out / "results.parquet").exists()
    assert sweep.main([str(f), "--out", str(out), "--quiet"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), full, check_exact=True)
    _, meta = sweep.load_results(out)
    assert (meta["resumed_chunks"], meta["computed_chunks"]) == (1, 5)


def test_one_device_without_sharding_gives_the_same_rows(tmp_path, tiny_run):
    """The path a GPU takes: one device, plain jit (no shard_map), the backend's default chunk (no
    chunk_size in the file). Same rows, statuses and steps as two CPU devices in chunks of 4."""
    _, full, _ = tiny_run
    f = write(tmp_path, SMALL.replace("chunk_size: 4\n", ""))
    env = dict(os.environ, AFCJAX_CPU_DEVICES="1")
    code = ("import sys, afcjax, jax; from afcjax.simulation import parallel, core; "
            "from afcjax.physics import params as P; "
            "assert jax.local_device_count() == 1 and parallel.sharded(P.Static()) is core.compiled(P.Static()); "
            "from afcjax.sweep import main; sys.exit(main(sys.argv[1:]))")
    r = subprocess.run([sys.executable, "-c", code, str(f), "--out", str(tmp_path / "out"), "--quiet"],
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    res, meta = sweep.load_results(tmp_path / "out")
    assert meta["device_count"] == 1 and meta["chunk_size"] == 9  # 1 024 lanes a CPU device, capped at the sweep
    cols = ["steps", "rejected", "status", "controller", "scenario"]
    pd.testing.assert_frame_equal(res[cols], full[cols])
    pd.testing.assert_frame_equal(res[["e_max_after_2s", "e_rms"]], full[["e_max_after_2s", "e_rms"]], rtol=1e-12)


def test_unused_swept_parameter_is_warned_and_its_rows_repeat(tmp_path, capsys):
    """gains.A is read only by AFC with ILC: PD's rows along it are identical, and the sweep says so
    on screen and in meta.json."""
    f = write(tmp_path, """\
    name: unused
    model: {t_end: 0.5}
    controllers: [pd]
    axes: {gains.A: [100, 600]}
    """)
    spec = sweepfile.load(f)
    df = sweep.run(spec, tmp_path / "o", quiet=True)
    assert df.e_rms[0] == df.e_rms[1] and df.steps[0] == df.steps[1]
    _, meta = sweep.load_results(tmp_path / "o")
    assert len(meta["warnings"]) == 1 and "gains.A" in meta["warnings"][0] and "'pd'" in meta["warnings"][0]
    assert "warning:" in capsys.readouterr().err


def test_dry_run_describes_and_writes_nothing(tmp_path, capsys):
    f = write(tmp_path, SMALL.replace("controllers: [pd, afc]",
                                      "controllers: [pd, {controller: afc, loop: sampled, outer: pid}]"))
    out = tmp_path / "out"
    assert sweep.main([str(f), "--out", str(out), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "controller pd: pd\n" in text and ": afc, loop sampled, mass ilc, outer pid\n" in text  # the outer law too
    from afcjax.simulation import parallel

    size = parallel.round_up(4, parallel.n_devices())
    assert f"9 scenarios x 2 controller(s) = 18 rows, {2 * -(-9 // size)} chunk(s) of {size}" in text
    assert "vehicle.payload: 3 values, 0 to 500 kg" in text
    assert "afc.Ts" not in text  # not swept: no warning
    assert "no wall-time estimate: 9 scenarios" in text and "calibration" not in text.replace("calibration batch", "")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_dry_run_calibrates_a_large_sweep(tmp_path, capsys):
    """A sweep of more than dryrun.SMALL calibration batches: one compile and an evenly spread batch per
    controller, and an estimate; nothing written."""
    from afcjax.runs import dryrun
    from afcjax.simulation import parallel

    n = dryrun.SMALL * dryrun.LANES_PER_DEVICE * parallel.n_devices() + 1
    f = write(tmp_path, f"name: big\nmodel: {{t_end: 0.2}}\ncontrollers: [pd]\naxes:\n"
                        f"  vehicle.payload: {{linspace: [0, 500, {n}]}}\n")
    out = tmp_path / "out"
    assert sweep.main([str(f), "--out", str(out), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert f"calibration pd: {dryrun.LANES_PER_DEVICE * parallel.n_devices()} scenarios" in text and "estimated wall time" in text
    assert not out.exists()


def test_forced_huge_grid_starts_at_once(tmp_path):
    """10^10 scenarios with --force: the first chunk is built from its indices and written
    (nothing is expanded up front), then the run is stopped by the test hook."""
    f = write(tmp_path, """\
    name: huge
    model: {t_end: 0.1}
    controllers: [pd]
    axes:
      vehicle.payload: {linspace: [0, 500, 100000]}
      disturbance.constant.force: {linspace: [0, 5000, 100000]}
    chunk_size: 4
    """)
    spec = sweepfile.load(f, force=True)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        sweep.run(spec, tmp_path / "out", quiet=True, after_chunk=stop_after(1))
    assert time.perf_counter() - t0 < 60
    (chunk,) = (tmp_path / "out" / "chunks").glob("*.parquet")
    df = pd.read_parquet(chunk)
    assert list(df.scenario) == [0, 1, 2, 3] and (df.status == "ok").all()
    np.testing.assert_allclose(df["disturbance.constant.force"], np.arange(4) * 5000 / 99999, rtol=1e-12)
    assert (df["vehicle.payload"] == 0).all()


def test_base_file_supplies_gains_and_counts_in_the_hash(tmp_path):
    (tmp_path / "tuned.yaml").write_text("base:\n  gains: {kp: 4.0, kd: 0.07}\n")
    text = ("name: t\ncontrollers: [{controller: pd, label: tuned, base_file: tuned.yaml, base: {gains: {kd: 0.09}}}]\n"
            "axes: {vehicle.payload: [0, 100]}\n")
    f = write(tmp_path, text)
    spec = sweepfile.load(f)
    assert spec.controllers[0].base == {"gains.kp": 4.0, "gains.kd": 0.09}  # its own base: wins
    (tmp_path / "tuned.yaml").write_text("base:\n  gains: {kp: 4.5, kd: 0.07}\n")
    again = sweepfile.load(f)
    assert again.controllers[0].base["gains.kp"] == 4.5 and again.hash != spec.hash


def test_resume_with_another_chunk_size_is_refused(tmp_path, tiny_run):
    """Chunk files are named by their first scenario: resuming with chunks of 2 would take the
    finished chunk 4-7 for the chunk 4-5 and leave 6-7 out."""
    spec = sweepfile.load(write(tmp_path, SMALL))
    with pytest.raises(KeyboardInterrupt):
        sweep.run(spec, tmp_path / "out", quiet=True, after_chunk=stop_after(2))
    with pytest.raises(sweep.Refused, match="--chunk-size 4"):
        sweep.run(spec, tmp_path / "out", quiet=True, chunk_size=2)


def test_heatmap_scale_options_and_capacity_line(tiny_run):
    """Per-panel colour scales and percentile clipping are options the colour bars name; the
    capacity line sits where the steady force F* of docs/MODEL.md 8.4 equals F_max."""
    import dataclasses

    from afcjax.reports import plots

    spec, df, _ = tiny_run
    spec = dataclasses.replace(spec, plot={**spec.plot, "scale": "panel", "clip": 90.0, "capacity": True},
                               base={**spec.base, "actuator.f_max": 6000.0})
    fig = plots.heatmap_figure(spec, df, "e_max_after_2s")
    panels = [a for a in fig.axes if a.get_title() in ("pd", "afc")]
    cbars = [a for a in fig.axes if a not in panels]
    assert len(cbars) == 2  # one per panel
    assert "own scale per panel, clipped at the 90th percentile" in fig.legends[0].get_title().get_text()
    from matplotlib.contour import ContourSet

    line = [c for c in panels[0].collections if isinstance(c, ContourSet) and list(c.levels) == [0.0]]
    assert len(line) == 1  # the capacity line; the threshold's level is 0.005
    mp, fc = np.concatenate([p.vertices for p in line[0].get_paths()]).T
    v = afcjax.physics.params.Vehicle()
    f_star = (fc + mp * v.g) * (1 + v.ks / v.kt) + v.ks * 0.04
    np.testing.assert_allclose(f_star, 6000.0, rtol=1e-12)
    np.testing.assert_allclose(fc, plots.capacity_force(spec.base, mp), rtol=0, atol=1e-9)


def test_a_derived_axis_turns_on_what_its_target_needs(tmp_path):
    """actuator.bandwidth sets actuator.tau: the lag must be compiled in (it was silently left out)."""
    f = tmp_path / "bw.yaml"
    f.write_text("name: bw\ncontrollers: [pid]\naxes:\n  actuator.bandwidth: {values: [5, 50]}\n")
    spec = sweepfile.load(f)
    static = sweepfile.static_for(spec, spec.controllers[0])
    assert static.branches.lag is True
    np.testing.assert_allclose(sweepfile.possible_values(spec, spec.controllers[0], "actuator.tau"),
                               1 / (2 * np.pi * np.array([5.0, 50.0])))


def test_the_bar_says_when_it_is_compiling(tmp_path, capsys):
    """run_local reports each controller's compile as it starts and ends, and the bar's postfix names it."""
    spec = sweepfile.load(write(tmp_path, SMALL))
    calls = []
    jobs = list(sweep.all_jobs(spec, 4))
    compile_s, _ = sweep.run_local(spec, 4, iter(jobs), lambda job, df: None,
                                   lambda label, seconds=None: calls.append((label, seconds)))
    assert [c[0] for c in calls] == ["pd", "pd", "afc", "afc"] and calls[0][1] is None and calls[2][1] is None
    assert calls[1][1] == compile_s["pd"] > 0 and calls[3][1] == compile_s["afc"] > 0
    sweep.run(spec, tmp_path / "o")
    err = capsys.readouterr().err
    assert "compiling pd ..." in err and "afc compiled in" in err
    assert "18/18" in err and "6 of 6 chunks" in err  # the bar counts rows: 9 scenarios x 2 controllers


def test_a_chunk_in_segments_takes_the_steps_of_one_program(tmp_path):
    """run_local runs a chunk a segment at a time (chunks.run_segments) so that the bar moves within
    it; the steps are those of the single program (parallel.sharded) and the metrics agree to a few
    ulps (XLA contracts the metrics' arithmetic differently in the separate finishing program:
    2.7e-16 relative measured on the payload sweep)."""
    from afcjax.runs import chunks
    from afcjax.simulation import parallel

    spec = sweepfile.load(write(tmp_path, SMALL))
    for ctrl in spec.controllers:
        p = chunks.chunk_params(spec, ctrl, spec.columns(0, 9), 10)  # 10 lanes: a multiple of the devices
        static = chunks.static_for(spec, ctrl)
        one = parallel.sharded(static)(p)
        shares = []
        seg = chunks.run_segments(chunks.compile_segmented(static, p), static, p, shares.append)
        for k in ("status", "steps", "rejected", "n_rhs"):
            np.testing.assert_array_equal(getattr(seg, k), getattr(one, k))
        for k, v in one.metrics.items():
            np.testing.assert_allclose(seg.metrics[k], v, rtol=2e-15, atol=0, err_msg=k)
        assert len(shares) >= 2 and shares == sorted(shares) and shares[0] < 1 and shares[-1] == 1.0


def test_the_bar_moves_within_a_chunk(tmp_path, monkeypatch, capsys):
    """Short segments: each chunk reports a rising share of its run before it is written, and the bar
    still ends on exactly the sweep's scenario count (nothing credited twice)."""
    from afcjax.runs import chunks

    monkeypatch.setattr(chunks, "SEGMENT_S", 1e-4)  # budgets shrink to their floor of 8 iterations
    spec = sweepfile.load(write(tmp_path, SMALL))
    seen = []
    jobs = list(sweep.all_jobs(spec, 10))
    sweep.run_local(spec, 10, iter(jobs), lambda job, df: seen.append((job, "written")),
                    progress=lambda job, share: seen.append((job, share)))
    for job in jobs:
        shares = [s for j, s in seen if j == job]
        assert shares[-1] == "written" and len(shares) > 3
        assert shares[:-1] == sorted(shares[:-1]) and 0 < shares[0] < 1 and shares[-2] == 1.0
    sweep.run(spec, tmp_path / "o", chunk_size=10)
    err = capsys.readouterr().err
    counts = {int(m) for m in re.findall(r"(\d+)/18 \[", err)}
    assert max(counts) == 18  # the chunks' shares and their remainders add up to the sweep


def test_a_resumed_bar_starts_at_the_scenarios_already_computed(tmp_path, capsys):
    spec = sweepfile.load(write(tmp_path, SMALL))
    with pytest.raises(KeyboardInterrupt):
        sweep.run(spec, tmp_path / "out", after_chunk=stop_after(2))
    capsys.readouterr()
    sweep.run(spec, tmp_path / "out")
    err = capsys.readouterr().err
    assert " 8/18 [" in err and "18/18" in err  # chunks 0-3 and 4-7 of pd were on disk


def test_the_ticker_redraws_the_bar_until_stopped():
    """While a chunk computes nothing updates the bar; the ticker redraws it (its clock and ETA)."""
    class Bar:
        disable, redraws = False, 0

        def refresh(self):
            Bar.redraws += 1

    stop = sweep._tick(Bar(), every=0.02)
    time.sleep(0.3)
    stop.set()
    time.sleep(0.05)
    seen = Bar.redraws
    time.sleep(0.1)
    assert 5 <= seen == Bar.redraws  # it ran, and it stopped
    quiet = Bar()
    quiet.disable = True
    Bar.redraws = 0
    sweep._tick(quiet, every=0.01)
    time.sleep(0.05)
    assert Bar.redraws == 0  # --quiet: no thread


def test_what_git_tracks_is_the_same_bits_from_a_second_fresh_run(tiny_run, tmp_path):
    """The checkout stays clean: a fresh run of the same file writes byte-identical committed
    outputs (tables, figures, the maps' data, meta.json); the timing goes to the ignored run.json."""
    spec, _, out = tiny_run
    sweep.run(spec, tmp_path / "again", quiet=True, load=False)
    tracked = ["summary.csv", "cells.csv", "meta.json", "heatmap.parquet", "heatmap_e_max_after_2s.png",
               "heatmap_e_rms.png"]
    for name in tracked:
        assert (tmp_path / "again" / name).read_bytes() == (out / name).read_bytes(), name
    assert "wall_time_s" not in json.loads((out / "meta.json").read_text())
    assert json.loads((out / "run.json").read_text())["computed_chunks"] == 6


def test_chunks_share_the_scenarios_evenly(monkeypatch):
    """A chunk is padded to its size and every lane costs alike, so the sweep takes the fewest
    chunks of at most the asked size and shares the scenarios evenly over them: no chunk larger
    than asked (rounded to the devices), no more chunks than ceil(n / asked), and less than one
    lane per device of padding in each."""
    from types import SimpleNamespace
    for ndev in (1, 2, 3):
        monkeypatch.setattr(sweep.parallel, "n_devices", lambda ndev=ndev: ndev)
        for n in (1, 2, 9, 63, 1024, 2047, 2048, 2049, 2500, 40000):
            for asked in (1, 4, 1000, 2048, 8000):
                spec = SimpleNamespace(n_scenarios=lambda n=n: n, chunk_size=0)
                size = sweep.chunk_size_for(spec, asked)
                asked_dev = -(-asked // ndev) * ndev
                chunks = -(-n // size)
                assert size % ndev == 0 and size <= asked_dev, (ndev, n, asked, size)
                assert chunks == -(-n // asked_dev), (ndev, n, asked, size)
                assert chunks * size - n < chunks * ndev, (ndev, n, asked, size)
                assert sweep.chunk_size_for(spec, size) == size  # a resume with the recorded size
    monkeypatch.setattr(sweep.parallel, "n_devices", lambda: 2)
    assert sweep.chunk_size_for(SimpleNamespace(n_scenarios=lambda: 2500, chunk_size=0), 2048) == 1250


def test_verbose_logs_programs_chunks_and_files_and_quiet_prints_nothing(tmp_path, capsys):
    """-v logs each controller's compiled programs, each chunk with its status counts and every file
    written, above the bar; -q prints no bar and no log; the outputs are the same either way."""
    f = write(tmp_path, SMALL)
    assert sweep.main([str(f), "--out", str(tmp_path / "v"), "-v"]) == 0
    err = capsys.readouterr().err
    for c in ("pd", "afc"):
        assert re.search(rf"afcjax: {c}: start, advance and finish for \d+ lanes compiled or loaded in [\d.]+ s", err)
        assert re.search(rf"afcjax: {c}, scenarios 0-\d+: [\d.]+ s, \d+ ok", err)
    written = set(re.findall(r"afcjax: wrote (\S+)", err))
    assert {str(tmp_path / "v" / n) for n in ("summary.csv", "meta.json", "cells.csv")} <= written
    assert sweep.main([str(f), "--out", str(tmp_path / "q"), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert (tmp_path / "v" / "summary.csv").read_bytes() == (tmp_path / "q" / "summary.csv").read_bytes()
