"""Sweep chunks as Dask tasks: a LocalCluster (`--dask N`) or an existing cluster (`--scheduler`).

Workers are spawned processes (Dask's default), never forks of a process that has started
JAX. Each worker compiles once per controller and block shape and keeps the executable. A
chunk is cut into the same per-device blocks as a local run, so every XLA program sees the
same shapes and the results match the local run. The client writes each finished chunk
through the sweep's own writer, so files, resume and progress bar are the same.
"""
from __future__ import annotations

import jax
import numpy as np

from ..simulation import core
from .chunks import chunk_frame, chunk_params, linear_chunk, linear_only, with_linear
from ..files.sweepfile import static_for

_EXES: dict = {}  # per worker process: (static, lanes) -> compiled executable


def compute_chunk(spec, ci, lo, hi, size, blocks, static, before=None):
    """On a worker: the chunk's scenarios [lo, hi) -> its results DataFrame (built there from their
    indices). before(ci, lo), if given, runs first (sweep.run's before_chunk)."""
    if before is not None:
        before(ci, lo)
    ctrl = spec.controllers[ci]
    cols = spec.columns(lo, hi)
    p = chunk_params(spec, ctrl, cols, size)
    if linear_only(spec):  # no time integration
        return chunk_frame(linear_chunk(static, p, spec.metrics), ctrl, cols, lo, hi)
    bs = size // blocks
    key = (static, bs)
    outs = []
    for b in range(blocks):
        pb = jax.tree_util.tree_map(lambda x: x[b * bs:(b + 1) * bs], p)
        if key not in _EXES:
            _EXES[key] = core.compiled(static).lower(pb).compile()
        outs.append(_EXES[key](pb))
    out = jax.tree_util.tree_map(lambda *x: np.concatenate([np.asarray(v) for v in x]), *outs)
    return chunk_frame(with_linear(spec, static, p, out), ctrl, cols, lo, hi)


def _set_cache(cache_dir):
    import jax

    jax.config.update("jax_compilation_cache_dir", cache_dir)


def run_chunks(spec, size, ndev, todo, done, *, n_workers=None, address=None, cache_dir=None, retries=2,
               before_chunk=None):
    """Submit the chunks, a bounded window at a time; write each as it completes.
    Returns (compile_s {}, failed chunks)."""
    from distributed import Client, LocalCluster, as_completed

    if address:
        client, cluster = Client(address), None
    else:
        env = {"AFCJAX_CPU_DEVICES": "1", "OMP_NUM_THREADS": "1"}
        if cache_dir:
            env["AFCJAX_CACHE_DIR"] = cache_dir
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, env=env)
        client = Client(cluster)
    failed = []
    try:
        if cache_dir and address:
            client.run(_set_cache, cache_dir)
        statics = {ci: static_for(spec, c) for ci, c in enumerate(spec.controllers)}
        spec_f = client.scatter(spec, broadcast=True)
        futures, todo = {}, iter(todo)
        window = 4 * max(len(client.scheduler_info()["workers"]), 1)  # chunks in flight: bounded memory

        def submit():
            job = next(todo, None)
            if job is None:
                return None
            ci, lo, hi = job
            fut = client.submit(compute_chunk, spec_f, ci, lo, hi, size, ndev, statics[ci], before_chunk,
                                retries=retries, pure=False, key=f"chunk-{spec.hash[:8]}-{ci}-{lo}")
            futures[fut] = job
            return fut

        queue = as_completed([f for f in (submit() for _ in range(window)) if f is not None])
        for fut in queue:
            job = futures.pop(fut)
            nxt = submit()
            if nxt is not None:
                queue.add(nxt)
            if fut.status == "error":
                failed.append({"controller": spec.controllers[job[0]].label, "first_scenario": job[1],
                               "last_scenario": job[2] - 1, "error": repr(fut.exception())})
                print(f"chunk {job} failed after {retries} retries: {fut.exception()!r}")
                continue
            done(job, fut.result())
        return {}, failed
    except KeyboardInterrupt:
        raise
    finally:
        if cluster is not None:  # a nanny still restarting a lost worker would race the close
            try:
                client.wait_for_workers(n_workers, timeout=60)
            except Exception:  # noqa: BLE001 (closing anyway)
                pass
        client.close()
        if cluster is not None:
            cluster.close()
