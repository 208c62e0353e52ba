import matplotlib

matplotlib.use("Agg")

import jax  # noqa: E402

import rotorjax  # noqa: E402,F401  (importing rotorjax enables float64)

jax.config.update("jax_enable_x64", True)


import gc  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    """Drop JAX's compiled executables after each test module: one process runs the whole
    suite, and keeping every module's XLA programs (hundreds of vmapped solves) alive grows
    the process by gigabytes; each module compiles what it needs anyway."""
    yield
    jax.clear_caches()
    gc.collect()
