"""What running a sweep chunk in segments (so that the bar moves within it) costs against one program.

Both sides run the same chunks of one sweep file, in one process, alternating round by round:
  one program   parallel.sharded(static): chunk k+1 dispatched before chunk k's rows are built
  segments      chunks.run_local: start, loop segments of ~chunks.SEGMENT_S each, finish
It prints each round's chunk time (compile excluded, programs compiled before the first round),
the ratio segments / one program per round and their median, and checks that the steps agree.

    python benchmarks/segments.py [sweeps/payload.yaml] [--rounds 3]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import afcjax  # noqa: F401  (one XLA CPU device per core, set before jax is imported)
from afcjax.runs import chunks
from afcjax.simulation import parallel
from afcjax.files import sweepfile
from afcjax.runs.resume import all_jobs, chunk_size_for


def one_program(spec, size, jobs):
    """The chunk loop as it ran before segments: each chunk one call, dispatched ahead."""
    steps, pending = {}, None
    for job in jobs + [None]:
        launched = None
        if job is not None:
            ci, lo, hi = job
            cols = spec.columns(lo, hi)
            ctrl = spec.controllers[ci]
            p = chunks.chunk_params(spec, ctrl, cols, size)
            launched = (job, cols, parallel.sharded(chunks.static_for(spec, ctrl))(p))
        if pending is not None:
            (ci, lo, hi), cols, out = pending
            steps[(ci, lo)] = chunks.chunk_frame(out, spec.controllers[ci], cols, lo, hi)["steps"].to_numpy()
        pending = launched
    return steps


def segmented(spec, size, jobs):
    steps = {}

    def done(job, df):
        steps[(job[0], job[1])] = df["steps"].to_numpy()

    chunks.run_local(spec, size, iter(jobs), done)
    return steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file", nargs="?", default="sweeps/payload.yaml")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    spec = sweepfile.load(a.file)
    size = chunk_size_for(spec, None)
    jobs = list(all_jobs(spec, size))
    print(f"{a.file}: {len(jobs)} chunks of {size} lanes on {parallel.n_devices()} device(s); "
          f"segments of ~{chunks.SEGMENT_S} s")
    ref, seg = one_program(spec, size, jobs), segmented(spec, size, jobs)  # compile (and warm) both
    same = all(np.array_equal(ref[k], seg[k]) for k in ref)
    print(f"steps identical in every chunk: {same}")
    ratios = []
    for r in range(a.rounds):
        t0 = time.perf_counter()
        one_program(spec, size, jobs)
        t1 = time.perf_counter()
        segmented(spec, size, jobs)
        t2 = time.perf_counter()
        ratios.append((t2 - t1) / (t1 - t0))
        print(f"round {r + 1}: one program {t1 - t0:.2f} s, segments {t2 - t1:.2f} s, ratio {ratios[-1]:.3f}")
    print(f"median ratio segments / one program: {np.median(ratios):.3f}")


if __name__ == "__main__":
    main()
