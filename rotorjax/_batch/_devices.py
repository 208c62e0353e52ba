"""Where a sweep runs: JAX's CPU devices, and member batches placed on a device mesh and
gathered back to the host.
"""

import os
import re

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from .._model._misc import check_int


def use_cpu_cores(count: int | None = None) -> int:
    """Give JAX one CPU device per core, so that a sweep on a CPU runs on every core.

    Sets JAX's `jax_num_cpu_devices` option to `count` (on a jax too old to have it, the
    environment variable `XLA_FLAGS=--xla_force_host_platform_device_count=count`). It
    must run before JAX's first computation (importing rotorjax is fine, computing is
    not); setting the variable in the shell does the same.

    **Arguments:**

    - `count`: devices wanted; default `os.cpu_count()`.

    **Returns:** the number of CPU devices JAX will have.

    **Raises:** `RuntimeError` when JAX has already started with a different count.
    """
    if count is None:
        count = os.cpu_count() or 1
    else:
        count = check_int("use_cpu_cores", "count", count)
    if hasattr(jax.config, "jax_num_cpu_devices"):
        try:
            jax.config.update("jax_num_cpu_devices", count)
        except RuntimeError:  # JAX's backends are already initialised
            have = len(jax.devices("cpu"))
            if have != count:
                raise RuntimeError(
                    f"rotorjax.use_cpu_cores: JAX already runs with {have} CPU device(s); "
                    "call this before the first JAX computation"
                ) from None
            return have
        return count
    # Older jax: the XLA flag, read when the CPU backend starts.
    flags = os.environ.get("XLA_FLAGS", "")
    match = re.search(r"--xla_force_host_platform_device_count=(\d+)", flags)
    if match:
        flags = flags.replace(match.group(0), "")
    os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={count}".strip()
    return count


def shard(tree, mesh: Mesh | None, spec: P):
    """Place numpy inputs on the mesh (works with several processes, each supplying its
    addressable shards)."""
    if mesh is None:
        return tree
    sharding = NamedSharding(mesh, spec)

    def place(a):
        a = np.asarray(a)
        return jax.make_array_from_callback(a.shape, sharding, lambda index: a[index])

    return jax.tree.map(place, tree)


def to_numpy(a) -> np.ndarray:
    if getattr(a, "is_fully_addressable", True):
        return np.asarray(a)
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.process_allgather(a, tiled=True))
