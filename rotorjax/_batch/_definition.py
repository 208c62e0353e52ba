"""What a sweep store records of the sweep it holds: the sweep's definition (a store of
another definition is refused, `SweepStore`) and the names and shapes of a chunk's arrays.
"""

import dataclasses

import numpy as np

from .._model._interface import AbstractModel
from ._fingerprint import code_fingerprint
from ._members import Members

# Stored per member; `poincare` and `final_state` also carry the keep and state axes.
MEMBER_ARRAYS = (
    "poincare",
    "final_state",
    "success",
    "result",
    "num_steps",
    "num_rejected",
    "max_radius",
)
EXPONENT_ARRAYS = ("lyapunov", "lyapunov_stderr", "lyapunov_tolerance_error")


def describe(module) -> dict:
    out = {"type": type(module).__name__}
    for f in dataclasses.fields(module):
        value = getattr(module, f.name)
        try:
            out[f.name] = float(value)
        except (TypeError, ValueError):
            out[f.name] = repr(value)
    return out


def sweep_definition(
    model: AbstractModel, controls, choice, mode, x0, static: Members, chunk_size
) -> dict:
    """What a sweep store records of the sweep it holds (a store of another is refused)."""
    names, values, grid = controls
    speed_ratio, speed = choice
    settings = static.settings
    return {
        "control": list(names) if grid else names[0],
        "values": [v.tolist() for v in values] if grid else values.tolist(),
        "params": model.describe(),
        "speed_ratio": None if speed_ratio is None else float(speed_ratio),
        "speed": None if speed is None else float(speed),
        "revolutions": static.revolutions,
        "keep": static.keep,
        "mode": mode,
        "x0": x0 if x0 is None or isinstance(x0, str) else np.asarray(x0, float).tolist(),
        "contact": describe(settings.contact),
        "solver": repr(settings.solver),
        "rtol": float(settings.rtol),
        "atol": float(settings.atol),
        "max_steps": settings.max_steps,
        "chunk_size": chunk_size,
        "code": code_fingerprint(),
    }


def chunk_shapes(
    members: int, keep: int, lead=(), exponents: bool = False, spectra: int = 0, size: int = 4
) -> dict:
    """The arrays of a chunk of `members` and their shapes; `size`: the model's state size."""
    lead = tuple(lead) + (members,)
    shapes = dict(
        poincare=lead + (keep, 4),
        final_state=lead + (size,),
        success=lead,
        result=lead,
        num_steps=lead,
        num_rejected=lead,
        max_radius=lead,
    )
    if exponents:
        shapes.update({k: lead for k in EXPONENT_ARRAYS})
    if spectra:
        shapes["spectrum"] = lead + (keep * spectra,)
    return shapes


def member_arrays(spectra: int) -> tuple[str, ...]:
    return MEMBER_ARRAYS + (("spectrum",) if spectra else ())
