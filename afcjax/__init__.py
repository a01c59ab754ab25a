"""afcjax: batched JAX simulation of active force control on a quarter-car suspension."""
import os as _os

import jax as _jax


def _cpu_count() -> int:
    """Cores this process may use: its affinity mask, capped by a cgroup CPU quota (a container
    limited to 2 CPUs on a 64-core host sees 64 in its affinity mask)."""
    try:
        n = len(_os.sched_getaffinity(0))
    except AttributeError:  # no affinity API (macOS)
        n = _os.cpu_count() or 1
    for path, parse in (("/sys/fs/cgroup/cpu.max", lambda s: s.split()),  # cgroup v2: "quota period"
                        ("/sys/fs/cgroup/cpu/cpu.cfs_quota_us", lambda s: [s.strip(), _period_v1()])):
        try:
            quota, period = parse(open(path).read())
            if quota not in ("max", "-1"):
                n = min(n, max(1, -(-int(quota) // int(period))))
            break
        except (OSError, ValueError):
            continue
    return n


def _period_v1() -> str:
    return open("/sys/fs/cgroup/cpu/cpu.cfs_period_us").read().strip()


# One XLA CPU device per core, so sweeps can give each device its own adaptive loop
# (a jit-sharded while_loop would wait for the slowest lane on any device).
# Must happen before the backend starts; AFCJAX_CPU_DEVICES overrides the count.
try:
    _n = int(_os.environ.get("AFCJAX_CPU_DEVICES", _cpu_count()))
    _jax.config.update("jax_num_cpu_devices", max(_n, 1))
except (RuntimeError, ValueError):  # backend already started
    pass

# float64 is the default (MODEL.md section 6); float32 is an explicit option.
_jax.config.update("jax_enable_x64", True)



def cache_dir() -> str | None:
    """The persistent XLA compilation cache: AFCJAX_CACHE_DIR, or by default the user's cache
    directory ($XDG_CACHE_HOME or ~/.cache)/afcjax/xla; AFCJAX_CACHE_DIR=off (or 0, none, empty)
    turns it off. A second run of the same sweep then loads its programs instead of compiling
    them (benchmarks/first_map.py)."""
    value = _os.environ.get("AFCJAX_CACHE_DIR")
    if value is None:
        base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
        return _os.path.join(base, "afcjax", "xla")
    return None if value.strip().lower() in ("", "0", "off", "none", "false") else value


if cache_dir() is not None:
    _jax.config.update("jax_compilation_cache_dir", cache_dir())
    _jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.05)

from importlib.metadata import PackageNotFoundError as _NF, version as _version  # noqa: E402

from .physics.params import PATHS as PATHS, Params as Params, Static as Static  # noqa: E402
from .simulation.core import Result as Result, simulate as simulate  # noqa: E402
from . import linear as linear  # noqa: E402  (a package: `python -m afcjax.linear` runs its __main__)

try:
    __version__ = _version("afcjax")
except _NF:  # running from a source tree
    __version__ = "0.0.0"

