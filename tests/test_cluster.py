"""Sweeps on a Dask LocalCluster: same table as the local run, survives a killed worker, reports failures."""
import numpy as np
import pandas as pd
import pytest
from test_sweep import SMALL, write

from afcjax import sweep, sweepfile

pytest.importorskip("distributed")


def same(a, b):
    """Identical rows, statuses and step counts; metrics equal to 1e-12 relative."""
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for c in a.columns:
        if a[c].dtype.kind == "f":
            np.testing.assert_allclose(a[c], b[c], rtol=1e-12, atol=0)
        else:
            assert (a[c].to_numpy() == b[c].to_numpy()).all(), c


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    d = tmp_path_factory.mktemp("local")
    return sweep.run(sweepfile.load(write(d, SMALL)), d / "out", quiet=True)


def test_dask_matches_local(tmp_path, local):
    spec = sweepfile.load(write(tmp_path, SMALL))
    df = sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2)
    same(df, local)
    assert pd.read_json(tmp_path / "out" / "meta.json", typ="series")["backend"].startswith("dask")


def test_killed_worker_is_recovered(tmp_path, local, monkeypatch):
    monkeypatch.setenv("AFCJAX_KILL_WORKER_AFTER_CHUNKS", "1")  # SIGKILL one worker PID after the first chunk
    spec = sweepfile.load(write(tmp_path, SMALL))
    df = sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2)
    same(df, local)


def test_failing_chunk_is_reported_not_dropped(tmp_path, monkeypatch):
    monkeypatch.setenv("AFCJAX_FAIL_CHUNK", "1:4")
    spec = sweepfile.load(write(tmp_path, SMALL))
    with pytest.raises(sweep.ChunksFailed) as e:
        sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2)
    assert e.value.args[0][0]["first_scenario"] == 4 and "injected" in e.value.args[0][0]["error"]
    meta = pd.read_json(tmp_path / "out" / "meta.json", typ="series")
    assert len(meta["failed_chunks"]) == 1
    res = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert len(res) == 18 - 4 and not ((res.controller == "afc") & res.scenario.between(4, 7)).any()
