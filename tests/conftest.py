import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

import afcjax  # noqa: E402,F401  (turns on x64 before any test builds arrays)


def pytest_xdist_auto_num_workers(config):
    """`-n auto`: the cores afcjax itself would use (cgroup quotas honoured), not the host's count."""
    return max(1, afcjax._cpu_count())


# Files whose tests share something costly to build (a module fixture, an lru_cache of solves, a
# Dask cluster, the session's paper runs): under `--dist loadgroup` each runs on one worker, so it is
# built once and not once per worker; every other test is shared out one by one to fill the gaps.
SHARED_STATE = ("test_cluster", "test_envelope", "test_front", "test_front_simulated", "test_ilc", "test_paper",
                "test_reference", "test_ride", "test_spectral", "test_sweep")


def pytest_collection_modifyitems(items):
    for item in items:
        name = item.module.__name__.rpartition(".")[2]
        if name in SHARED_STATE:
            item.add_marker(pytest.mark.xdist_group(name))


@pytest.fixture(autouse=True)
def _close_figures():
    """A test that draws leaves no figure open for the next test on its worker (matplotlib warns
    past 20 open figures); the commands close their own."""
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.fixture(scope="session")
def paper_runs():
    """Passive, PD and AFC on the paper's scenario (tight tolerance, 1 ms trajectory), shared."""
    from afcjax import paper

    return paper.run()


# Hypothesis is derandomized (the same examples on every run: a red CI run can be reproduced)
# and keeps no example database in the tree.
from hypothesis import settings as _settings  # noqa: E402

_settings.register_profile("afcjax", derandomize=True, database=None)
_settings.load_profile("afcjax")
