import matplotlib

matplotlib.use("Agg")

import jax  # noqa: E402

import rotorjax  # noqa: E402,F401  (importing rotorjax enables float64)

jax.config.update("jax_enable_x64", True)


import gc  # noqa: E402
import os  # noqa: E402

import pytest  # noqa: E402


def pytest_xdist_auto_num_workers(config):
    """`-n auto` (pyproject's addopts): one worker per core, at most 4, because each
    worker compiles and holds its own XLA programs."""
    return max(1, min(os.cpu_count() or 1, 4))


# A worker keeps its compiled programs from one test module to the next, so that modules
# calling the same solve (same shapes, same settings) compile it once: on four FE modules in
# one process this cut the compilations from 454 to 324 and the CPU time by a fifth. The
# programs are dropped once the worker's resident memory passes this many bytes
# (ROTORJAX_TEST_CACHE_GB), which bounds the memory a long run grows to.
CACHE_LIMIT_BYTES = float(os.environ.get("ROTORJAX_TEST_CACHE_GB", "4")) * 2**30


def _resident_bytes() -> int:
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):  # no /proc (macOS): always release, as before
        return int(CACHE_LIMIT_BYTES) + 1


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    """Drop JAX's compiled executables after a test module when the worker's memory has
    grown past `CACHE_LIMIT_BYTES`: one worker process runs many modules, and keeping every
    module's XLA programs (hundreds of vmapped solves) alive would grow its memory without
    bound."""
    yield
    if _resident_bytes() > CACHE_LIMIT_BYTES:
        jax.clear_caches()
        gc.collect()
