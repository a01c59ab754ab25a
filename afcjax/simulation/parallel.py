"""Split a batch across local devices, each running its own adaptive loop (shard_map)."""
from __future__ import annotations

import functools

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from . import core
from ..physics import params as P


def n_devices() -> int:
    return jax.local_device_count()


def over_lanes(fn):
    """jit(fn), or on several local devices jit(shard_map(fn)) with every argument and output split
    along its first (lane) axis: per-device while loops, no cross-device predicate. Nothing here
    assumes a kind of device; one device (a GPU, or a CPU without --xla_force_host_platform_device_count)
    runs plain jit."""
    devs = jax.local_devices()
    if len(devs) == 1:
        return core.jit(fn)
    mesh = Mesh(np.array(devs), ("lanes",))
    spec = PartitionSpec("lanes")
    return core.jit(jax.shard_map(fn, mesh=mesh, in_specs=spec, out_specs=spec, check_vma=False))


@functools.lru_cache(maxsize=64)
def sharded(static: P.Static):
    """The batched solver of one configuration over all local devices."""
    if jax.local_device_count() == 1:
        return core.compiled(static)
    return over_lanes(functools.partial(core.solve_batch, static))


def split_shapes(tree):
    """ShapeDtypeStructs for arguments that over_lanes splits along their first axis (to compile a
    program for the outputs of another before they exist)."""
    devs = jax.local_devices()
    if len(devs) == 1:
        return tree
    sharding = NamedSharding(Mesh(np.array(devs), ("lanes",)), PartitionSpec("lanes"))
    return jax.tree_util.tree_map(lambda a: jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sharding), tree)


@functools.lru_cache(maxsize=64)
def segmented(static: P.Static):
    """(start, advance, finish) of one configuration over all local devices: core.batch_start,
    batch_advance and batch_finish, for a caller that reports progress between segments."""
    return tuple(over_lanes(functools.partial(fn, static))
                 for fn in (core.batch_start, core.batch_advance, core.batch_finish))


# Lanes per device of a default chunk, by backend: 1 024 measured fastest on XLA CPU (768-1 024 within
# noise, benchmarks/NOTES.md); an accelerator needs tens of thousands of lanes to fill it (not measured here).
LANES_PER_DEVICE = {"cpu": 1024}
ACCELERATOR_LANES = 32768


def lanes_per_device() -> int:
    return LANES_PER_DEVICE.get(jax.default_backend(), ACCELERATOR_LANES)


def default_chunk() -> int:
    """Scenarios per batched call when neither the file nor --chunk-size says: lanes_per_device x devices."""
    return lanes_per_device() * n_devices()


def round_up(n: int, k: int) -> int:
    return -(-n // k) * k
