"""The fingerprint of the code that computes a sweep's numbers, which a sweep store records
so that chunks computed by other code are never mixed with its own.
"""

import hashlib
from pathlib import Path

from .._model import _misc

# The code that decides a member's numbers, relative to the package: the integration layer
# (the solve, its step control, the solvers), the model layer (vector fields, elements,
# contact laws, parameters, initial states), the exponents and spectra, and the batch
# runner (every module of `_batch` but the maps and the result type). A store's chunks are
# only comparable when all were computed by the same code: a fix in any of them (a changed
# step rule, a different rounding of the forcing) changes results in the last bits or
# beyond, while the version number may not have moved (an editable install, a development
# checkout).
ARITHMETIC = (
    "_integrate",
    "_model",
    "_results.py",
    "_analysis/_lyapunov.py",
    "_analysis/_spectrum.py",
    "_batch/_sweep.py",
    "_batch/_members.py",
    "_batch/_definition.py",
    "_batch/_store.py",
    "_batch/_fingerprint.py",
    "_batch/_devices.py",
    "_batch/_progress.py",
)


def code_fingerprint() -> dict:
    """What a sweep store records of the code that computed its chunks: the rotorjax
    version, the SHA-256 of the sources of `ARITHMETIC`, and the versions of JAX, jaxlib,
    diffrax and equinox (whose compiled kernels and solvers round too)."""
    from importlib import metadata

    here = Path(__file__).parent.parent
    digest = hashlib.sha256()
    for name in ARITHMETIC:
        files = sorted((here / name).rglob("*.py")) if (here / name).is_dir() else [here / name]
        for file in files:
            digest.update(file.relative_to(here).as_posix().encode() + b"\0")
            digest.update(file.read_bytes())
    versions = {}
    for package in ("jax", "jaxlib", "diffrax", "equinox"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    # Read at call time (a test stands in another version by patching it).
    return {"rotorjax": _misc.VERSION, "source": digest.hexdigest(), **versions}
