import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

# XLA's compiled programs are kept on disk (JAX's persistent compilation cache) and shared
# by every process of a test run: both xdist workers, the CLI, notebook and experiment
# subprocesses (they inherit the environment), and the default, slow and ROSS stages of
# `.ci/run`, which run the same solves at the same shapes. The key is the program's HLO,
# the JAX version and the backend, so a changed program compiles anew. Every program is
# kept, however small, since most of a test's time is its compilations.
# ROTORJAX_TEST_JAX_CACHE names another folder; an empty value turns the cache off.
_jax_cache = os.environ.get(
    "ROTORJAX_TEST_JAX_CACHE", str(Path(__file__).resolve().parent.parent / ".pytest_cache" / "jax")
)
if _jax_cache:
    os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", _jax_cache)
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0")

import jax  # noqa: E402

import rotorjax  # noqa: E402,F401  (importing rotorjax enables float64)

jax.config.update("jax_enable_x64", True)
if _jax_cache:  # in case a plugin imported jax before the environment above was set
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
    jax.config.update(
        "jax_persistent_cache_min_compile_time_secs",
        float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]),
    )
    jax.config.update(
        "jax_persistent_cache_min_entry_size_bytes",
        int(os.environ["JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"]),
    )


import gc  # noqa: E402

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
