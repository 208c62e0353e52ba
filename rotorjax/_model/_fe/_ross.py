r"""A ROSS rotor's lateral matrices, for `FERotor.from_ross`.

ROSS (`ross-rotordynamics`, the optional extra `rotorjax[ross]`) assembles a rotor of
Timoshenko shaft elements, disks and bearings. ROSS 2.x numbers 6 DOFs a node,
$(x, y, z, \alpha, \beta, \theta)$, at rows $6k, \dots, 6k + 5$ of `Rotor.M()`, `Rotor.K()`,
`Rotor.C()` and `Rotor.G()` (ROSS 1.x: 4, $(x, y, \alpha, \beta)$), and writes the
equations of motion as ROSS's state matrix `Rotor.A` does,

$$M \ddot q + (C + \Omega G)\,\dot q + K q = f,$$

the form `FERotor` integrates, with the same direction of rotation: ROSS's unbalance force
is $m_e \Omega^2 (\cos(\Omega t + \varphi), \sin(\Omega t + \varphi))$, as `FERotor`'s.
The lateral DOFs $(x, y, \alpha, \beta)$ of every node are kept; the axial $z$ and the
torsional $\theta$ are dropped, which is exact only where the matrices do not couple them to
the lateral ones, and `ross_matrices` checks that they do not.

ROSS is imported inside `ross_matrices` and `ross_rotor` only: rotorjax runs without it.
"""

import json
import os
import tomllib
from pathlib import Path

import numpy as np

from .._params import ParameterError

LATERAL = {4: (0, 1, 2, 3), 6: (0, 1, 3, 4)}
"""ROSS's DOFs a node -> the positions of $(x, y, \\alpha, \\beta)$ among them."""

_MISSING = (
    "FERotor.from_ross needs ROSS (ross-rotordynamics 2.3, which runs on Python 3.11 with "
    "plotly < 6): pip install rotorjax[ross]"
)


def _import_ross():
    try:
        import ross
    except ImportError as error:
        raise ImportError(_MISSING) from error
    return ross


def ross_rotor(path):
    """The `ross.Rotor` of a ROSS rotor file (`.toml`, what `Rotor.save` writes, or ROSS's
    `.json`), read by `ross.Rotor.load` once the file is checked to be one: TOML (JSON) with the
    `[parameters]` table that `Rotor.save` writes (checks that need no ROSS); what ROSS's
    reader then refuses (an element's missing entry) is a `ValueError` naming the file.

    **Arguments:** `path`: the file (str or path).

    **Returns:** the `ross.Rotor`. **Raises:** `FileNotFoundError` for no such file; a
    `ValueError` naming the file and what is missing or unreadable; an `ImportError`
    saying `pip install rotorjax[ross]` without ROSS."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"FERotor.from_ross: no ROSS rotor file {path}")
    where = f"FERotor.from_ross: {path}"
    kind = "JSON" if path.suffix.lower() == ".json" else "TOML"  # as ROSS's reader decides
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if kind == "JSON" else tomllib.loads(text)
    except (UnicodeDecodeError, ValueError) as error:  # TOMLDecodeError is a ValueError
        raise ValueError(f"{where} is not a ROSS rotor file (not {kind}: {error})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{where} is not a ROSS rotor file (not a table of elements)")
    if not isinstance(data.get("parameters"), dict):
        tables = [key for key, value in data.items() if isinstance(value, dict)]
        raise ValueError(
            f"{where} lacks the table [parameters] that ROSS's Rotor.save writes (and "
            f"Rotor.load reads first); its tables are {', '.join(map(repr, tables)) or 'none'}"
        )
    ross = _import_ross()
    try:
        return ross.Rotor.load(os.fspath(path))
    except Exception as error:  # ROSS's reader raises what its toml and element code raise
        raise ValueError(
            f"{where}: ROSS cannot build the rotor ({_refusal(error, data)})"
        ) from None


def _refusal(error: Exception, data: dict) -> str:
    """What ROSS's `Rotor.load` refused, in words. Its reader looks an element's class up
    by the table's name and, failing that (a `KeyError`, also for an element's missing
    entry), in the `rossxl` package, whose absence then hides the first error."""
    first = error
    while first.__context__ is not None and not isinstance(first, KeyError):
        first = first.__context__
    if not isinstance(first, KeyError):
        return f"{type(error).__name__}: {error}"
    key = first.args[0] if first.args else None
    kinds = {name.split("_")[0] for name, value in data.items() if isinstance(value, dict)}
    if key in kinds:
        return f"the element type {key!r} (a table [{key}_<tag>]) is unknown to ROSS"
    return f"an element lacks the entry {key!r}"


def speed_dependent_bearings(rotor) -> list[str]:
    """The tags of a ROSS rotor's bearings whose coefficients depend on speed (given at
    more than one frequency); empty where none does."""
    return [
        str(getattr(b, "tag", i))
        for i, b in enumerate(rotor.bearing_elements)
        if getattr(b, "frequency", None) is not None and np.size(b.frequency) > 1
    ]


def _bearing_speed(rotor, speed):
    """The speed (rad/s) at which to evaluate the bearings: `speed`, or 0 where every
    bearing has one value (`speed` None); a `ParameterError` otherwise."""
    if speed is not None:
        try:
            value = np.asarray(speed, dtype=np.float64)
        except (TypeError, ValueError):
            value = np.array(np.nan)
        if value.ndim != 0 or not np.isfinite(value):
            raise ParameterError(
                "speed",
                f"FERotor.from_ross: speed must be one finite number (rad/s), got {speed!r}",
            )
        return float(value)
    varying = speed_dependent_bearings(rotor)
    if varying:
        raise ParameterError(
            "speed",
            "FERotor.from_ross: the bearings "
            f"{', '.join(map(str, varying))} depend on speed; give speed= (rad/s), the "
            "shaft speed at which to evaluate them",
        )
    return 0.0


def _lateral_indices(rotor) -> np.ndarray:
    per_node = int(rotor.number_dof)
    if per_node not in LATERAL:
        raise ValueError(
            f"FERotor.from_ross: the ROSS rotor has {per_node} DOFs a node; 4 "
            "(x, y, alpha, beta) or 6 (x, y, z, alpha, beta, theta) are understood"
        )
    nodes = len(rotor.nodes)
    if int(rotor.ndof) != per_node * nodes:
        raise ValueError(
            f"FERotor.from_ross: the ROSS rotor has {int(rotor.ndof)} DOFs, not {per_node} "
            f"a node at its {nodes} nodes: point masses (a bearing's support, n_link) are not "
            "supported; model the support as a bearing to ground"
        )
    return np.array([per_node * k + d for k in range(nodes) for d in LATERAL[per_node]])


def _check_decoupled(name: str, matrix: np.ndarray, lateral: np.ndarray) -> None:
    """A `ValueError` where `matrix` couples the lateral DOFs to the others."""
    others = np.setdiff1d(np.arange(matrix.shape[0]), lateral)
    if others.size == 0:
        return
    coupling = max(
        float(np.max(np.abs(matrix[np.ix_(lateral, others)]))),
        float(np.max(np.abs(matrix[np.ix_(others, lateral)]))),
    )
    scale = max(float(np.max(np.abs(matrix))), np.finfo(float).tiny)
    if coupling > 1e-12 * scale:
        raise ValueError(
            f"FERotor.from_ross: the ROSS rotor's {name} couples the lateral DOFs (x, y, "
            f"alpha, beta) to the axial and torsional ones ({coupling:.3g} against max|{name}| "
            f"= {scale:.3g}); a lateral FERotor would drop that coupling"
        )


def ross_matrices(rotor, speed=None) -> dict:
    r"""The lateral matrices of a ROSS `Rotor`, its bearings evaluated at `speed`.

    **Arguments:**

    - `rotor`: a `ross.Rotor` (ROSS 2.3; its DOFs a node in ROSS's order).
    - `speed`: the shaft speed (rad/s) at which the speed-dependent bearings' stiffness,
      damping and mass are evaluated (ROSS's `Rotor.K(speed)`, as `run_modal(speed)` does);
      None where every bearing has one value (a `ParameterError` naming `speed`
      otherwise).

    **Returns:** `{"M", "K", "C", "G"}`, NumPy arrays of shape (4 N, 4 N) for the N nodes,
    DOFs $(x, y, \alpha, \beta)$ a node: ROSS's matrices with the axial and torsional rows
    and columns removed. An `ImportError` saying `pip install rotorjax[ross]` without ROSS.
    """
    ross = _import_ross()
    if not isinstance(rotor, ross.Rotor):
        raise TypeError(
            f"FERotor.from_ross: rotor must be a ross.Rotor, got {type(rotor).__name__}"
        )
    frequency = _bearing_speed(rotor, speed)
    lateral = _lateral_indices(rotor)
    full = {
        "M": rotor.M(frequency),
        "K": rotor.K(frequency),
        "C": rotor.C(frequency),
        "G": rotor.G(),
    }
    out = {}
    for name, matrix in full.items():
        matrix = np.asarray(matrix, dtype=np.float64)
        _check_decoupled(name, matrix, lateral)
        out[name] = matrix[np.ix_(lateral, lateral)]
    return out
