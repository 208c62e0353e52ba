"""The checks every element's (and the FE rotor's) real inputs share: a `ParameterError`
naming the field and its range."""

import jax.numpy as jnp
import numpy as np

from ..._custom_types import Scalar
from .._params import ParameterError, concrete_value


def as_real(name: str, value, what: str = "a real number", owner: str = "FERotor"):
    """`value` as a float64 array, or a `ParameterError` naming `name` (`what` it must be)
    for None, a string, a complex value or anything else that is not real numbers; the
    message starts with `owner`, the class it is given to."""
    complex_array = hasattr(value, "dtype") and jnp.issubdtype(value.dtype, jnp.complexfloating)
    if value is None or isinstance(value, (str, bytes, complex)) or complex_array:
        raise ParameterError(name, f"{owner}: {name} must be {what}, got {value!r}")
    try:
        return jnp.asarray(value, dtype=jnp.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, f"{owner}: {name} must be {what}, got {value!r}") from None


def check_offset(value):
    """`stator_offset` as a finite float64 array of shape (2,), or a `ParameterError`."""
    a = as_real("stator_offset", value, "(o_x, o_y), two real numbers (m)")
    if a.shape != (2,):
        raise ParameterError(
            "stator_offset",
            f"FERotor: stator_offset must be (o_x, o_y) in m, shape (2,), got shape {a.shape}",
        )
    v = concrete_value(a)
    if v is not None and not np.all(np.isfinite(v)):
        raise ParameterError("stator_offset", f"FERotor: stator_offset must be finite, got {v}")
    return a


def check_scalar(name: str, value, strict: bool, owner: str = "FERotor") -> Scalar:
    """`value` as a float64 scalar, finite and > 0 (`strict`) or >= 0 where concrete, or a
    `ParameterError` naming `name`."""
    a = as_real(name, value, f"a real number {'> 0' if strict else '>= 0'}", owner)
    if a.ndim != 0:
        raise ParameterError(name, f"{owner}: {name} must be one number, got shape {a.shape}")
    v = concrete_value(a)
    bound = "> 0" if strict else ">= 0"
    if v is not None and not (np.isfinite(v) and (v > 0 if strict else v >= 0)):
        raise ParameterError(name, f"{owner}: {name} must be finite and {bound}, got {float(v)}")
    return a


def check_node(owner: str, node) -> int:
    """An element's `node` as an int, or a `ParameterError` naming it: an integer >= 0
    (checked against the rotor's nodes by `FERotor`)."""
    if isinstance(node, bool) or not isinstance(node, (int, np.integer)) or node < 0:
        raise ParameterError("node", f"{owner}: node must be an integer >= 0, got {node!r}")
    return int(node)


def check_name(owner: str, name, default: str, example: str) -> str:
    """An element's `name` (`default` where None), or a `ParameterError` naming it: an
    identifier such as `example`, since it prefixes the element's parameters."""
    name = default if name is None else name
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterError(
            "name", f"{owner}: name must be an identifier such as {example!r}, got {name!r}"
        )
    return name
