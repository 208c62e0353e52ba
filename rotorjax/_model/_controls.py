r"""The controls a sweep or a branch can vary, and how one is applied to a parameter set.

`CONTROLS` (public, `rotorjax.CONTROLS`) names the speed, every `RotorParams` field (read
from the dataclass) and the stiffness ratios: the controls of the paper's rotor (a model's
own are `AbstractModel.controls`); `set_control` sets one of a model.
"""

import dataclasses

import jax.numpy as jnp

from ._params import RotorParams

PARAM_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RotorParams))
"""The `RotorParams` fields in declaration order (read from the dataclass)."""

RATIOS: dict[str, tuple[str, str]] = {"kxx/kyy": ("kxx", "kyy"), "kxy/kyy": ("kxy", "kyy")}
"""Ratio controls: name -> (field varied, field it is a ratio to, held fixed)."""

CONTROLS: tuple[str, ...] = ("speed_ratio", "speed") + PARAM_FIELDS + tuple(RATIOS)
r"""Parameter names a sweep or a branch can vary: the speed (as `speed_ratio`,
$n/\bar\omega_n$, or `speed` in rad/s), any `RotorParams` field, or a stiffness ratio
(`"kxx/kyy"` varies $k_{xx}$ = value $\cdot k_{yy}$ with $k_{yy}$ fixed, Figs. 19-20;
`"kxy/kyy"` varies $k_{xy}$, Fig. 18)."""


def set_control(model, speed, name: str | None, value):
    """(model, speed) with the control `name` set to `value`; traceable and batchable
    (`value` may be an array, then the varied leaf is too).

    `"speed_ratio"` sets $n = $ value $\\cdot\\,\\bar\\omega_n$ of `model`; `"speed"` sets
    $n$ (rad/s); any other of `model.controls` is `model.with_control(name, value)` (a
    parameter, or the paper's rotor's stiffness ratio `"a/b"`: a = value $\\cdot$ b).
    Varying a parameter leaves `speed` (rad/s) as given; a caller holding the speed ratio
    fixed recomputes it from the new model's $\\bar\\omega_n$. The model validates
    concrete values, naming the parameter."""
    if name is None:
        return model, speed
    if name == "speed_ratio":
        return model, model.omega_bar * value
    if name == "speed":
        return model, jnp.asarray(value, dtype=jnp.float64)
    return model.with_control(name, value), speed
