"""Sweeps on a Dask LocalCluster: the same table as the local run; a worker killed while it holds a
chunk, a chunk that fails once and one that always fails, each observed, not assumed."""
import os
import signal
import sys
import threading
import time
from pathlib import Path

import cloudpickle
import distributed  # noqa: F401  (the test extra requires it: a missing install fails, never skips)
import numpy as np
import pandas as pd
import pytest
from test_sweep import SMALL, write

from afcjax import sweep
from afcjax.files import sweepfile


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


class Fault:
    """Fault injection, passed to sweep.run as before_chunk and run on the worker: inert except
    on chunk 1:4 (AFC, scenarios 4-7). Each attempt at it leaves a file attempt-<n>-<pid> in
    `folder`. `fail` raises on every attempt, `fail_once` on the first only, `hold` makes the first
    attempt wait until a file `release` appears there, or 300 s (so a test can kill the worker
    that holds it, and one whose kill went wrong fails instead of hanging)."""

    def __init__(self, folder, mode):
        self.folder, self.mode = str(folder), mode

    def __call__(self, ci, lo):
        if (ci, lo) != (1, 4):
            return
        d = Path(self.folder)
        n = len(list(d.glob("attempt-*")))  # attempts at one chunk are sequential
        (d / f"attempt-{n}-{os.getpid()}").touch()
        if self.mode == "fail" or (self.mode == "fail_once" and n == 0):
            raise RuntimeError(f"injected failure in chunk {ci}:{lo} (attempt {n})")
        if self.mode == "hold" and n == 0:
            deadline = time.monotonic() + 300
            while not (d / "release").exists() and time.monotonic() < deadline:
                time.sleep(0.05)


cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module


@pytest.fixture
def hook(tmp_path):
    """A Fault of the given mode and its folder."""
    d = tmp_path / "hook"
    d.mkdir()
    return lambda mode: (d, Fault(d, mode))


def attempts(d):
    """[(attempt, worker pid)] in order."""
    out = [tuple(int(x) for x in p.name.split("-")[1:]) for p in d.glob("attempt-*")]
    return sorted(out)


def test_dask_matches_local(tmp_path, local):
    spec = sweepfile.load(write(tmp_path, SMALL))
    df = sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2)
    same(df, local)
    assert pd.read_json(tmp_path / "out" / "run.json", typ="series")["backend"].startswith("dask")


def test_worker_killed_while_holding_a_chunk_is_recovered(tmp_path, local, hook):
    """The chunk's first attempt waits; the test SIGKILLs the worker running it, checks that the
    process is gone, and the chunk is recomputed by another process with the same table."""
    d, fault = hook("hold")
    killed = {}

    def kill_when_held():
        deadline = time.monotonic() + 300
        while not attempts(d) and time.monotonic() < deadline:
            time.sleep(0.05)
        if attempts(d):
            pid = attempts(d)[0][1]
            os.kill(pid, signal.SIGKILL)
            while time.monotonic() < deadline:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    killed["pid"] = pid
                    break
                time.sleep(0.05)

    t = threading.Thread(target=kill_when_held, daemon=True)
    t.start()
    spec = sweepfile.load(write(tmp_path, SMALL))
    df = sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2, before_chunk=fault)
    t.join(timeout=5)
    (first, pid0), (second, pid1) = attempts(d)
    assert (first, second) == (0, 1) and killed.get("pid") == pid0 and pid1 != pid0
    same(df, local)


def test_chunk_that_fails_once_is_retried(tmp_path, local, hook):
    d, fault = hook("fail_once")
    spec = sweepfile.load(write(tmp_path, SMALL))
    df = sweep.run(spec, tmp_path / "out", quiet=True, dask_workers=2, before_chunk=fault)
    assert [a for a, _ in attempts(d)] == [0, 1]
    assert pd.read_json(tmp_path / "out" / "meta.json", typ="series")["failed_chunks"] == []
    same(df, local)


def test_chunk_that_always_fails_exits_1_and_is_listed(tmp_path, hook, capsys):
    d, fault = hook("fail")
    f = write(tmp_path, SMALL)
    out = tmp_path / "out"
    assert sweep.main([str(f), "--out", str(out), "--dask", "2", "--quiet"], hooks={"before_chunk": fault}) == 1
    assert [a for a, _ in attempts(d)] == [0, 1, 2]  # the first try and two retries
    assert "1 chunk(s) failed after retries" in capsys.readouterr().err
    meta = pd.read_json(out / "meta.json", typ="series")
    (failed,) = meta["failed_chunks"]
    assert failed["first_scenario"] == 4 and failed["controller"] == "afc" and "injected" in failed["error"]
    res = pd.read_parquet(out / "results.parquet")
    assert len(res) == 18 - 4 and not ((res.controller == "afc") & res.scenario.between(4, 7)).any()
