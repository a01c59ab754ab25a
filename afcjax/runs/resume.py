"""The chunk folder of a sweep: what its chunks were computed from, their names and sizes, so
that an interrupted sweep resumes from the chunks it finished and never mistakes one for another."""
from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from ..files import io
from ..simulation import parallel

STATE = ".sweep-state.json"  # what the chunks in this folder were computed from


class Refused(Exception):
    """The out dir holds another sweep's results."""


def prepare_out(spec, out: Path, overwrite: bool, size: int):
    """Check the out dir against what its chunks were computed from (file hash, chunk size), then
    record this run's. Chunk files are named by their first scenario, so a resume with another
    chunk size would take a finished chunk for a different one: that is refused."""
    state = {"hash": spec.hash, "file": spec.file, "chunk_size": size}
    f = out / STATE
    if overwrite:  # start afresh, whatever is there
        shutil.rmtree(out / "chunks", ignore_errors=True)
    elif f.exists():
        old = json.loads(f.read_text())
        if old.get("hash") != spec.hash:
            raise Refused(f"{out} holds results of another version of the sweep file ({old.get('file')}); "
                          f"pass --overwrite to replace them, or --out to write elsewhere")
        if old.get("chunk_size", size) != size:
            again = chunk_size_for(spec, old["chunk_size"]) == old["chunk_size"]  # not so for uneven chunks of old
            raise Refused(f"{out} holds chunks of {old['chunk_size']} scenarios, this run makes chunks of {size}; "
                          + (f"pass --chunk-size {old['chunk_size']} to resume, or " if again else "pass ")
                          + "--overwrite to start afresh")
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    io.atomic_json(f, state)


def chunk_path(out, ci, lo):
    return out / "chunks" / f"c{ci:02d}_{lo:09d}.parquet"


def job_scenarios(name, spec, size) -> int:
    """How many scenarios the chunk file `name` holds; 0 if it is not one of this sweep's chunks."""
    m = re.fullmatch(r"c(\d+)_(\d+)\.parquet", name)
    if not m:
        return 0
    ci, lo, n = int(m.group(1)), int(m.group(2)), spec.n_scenarios()
    return min(size, n - lo) if ci < len(spec.controllers) and lo % size == 0 and lo < n else 0


def is_job(name, spec, size) -> bool:
    """Is `name` the file of one of this sweep's chunks?"""
    return job_scenarios(name, spec, size) > 0


def chunk_size_for(spec, chunk_size=None):
    """Scenarios per chunk: at most the asked size (--chunk-size, the file's, else the default),
    with the scenarios shared evenly over the fewest chunks of that size. A chunk is padded to the
    size and every lane costs the same, so 2 500 scenarios in chunks of 2 048 computed 4 096 lanes;
    as two of 1 250 they compute 2 500 (the run half as long, NOTES.md)."""
    ndev, n = parallel.n_devices(), spec.n_scenarios()
    size = parallel.round_up(chunk_size or spec.chunk_size or parallel.default_chunk(), ndev)
    return parallel.round_up(-(-n // -(-n // size)), ndev)


def all_jobs(spec, size):
    """(controller index, first, end) of every chunk, lazily: a huge sweep never lists them all."""
    n = spec.n_scenarios()
    for ci in range(len(spec.controllers)):
        for lo in range(0, n, size):
            yield ci, lo, min(lo + size, n)


def n_jobs(spec, size):
    return len(spec.controllers) * -(-spec.n_scenarios() // size)
