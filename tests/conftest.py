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


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    """Drop JAX's compiled executables after each test module: one worker process runs
    many modules, and keeping every module's XLA programs (hundreds of vmapped solves)
    alive would grow its memory without bound; each module compiles what it needs
    anyway."""
    yield
    jax.clear_caches()
    gc.collect()
