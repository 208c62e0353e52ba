r"""The controls a sweep or a branch can vary, and how one is applied to a parameter set.

`CONTROLS` (public, `rotorjax.CONTROLS`) names the speed, every `RotorParams` field (read
from the dataclass) and the stiffness ratios; `apply_control` sets one.
"""

import dataclasses

import equinox as eqx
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


def check_control(caller: str, name, extra: tuple = ()) -> str:
    """`name` must be one of `CONTROLS` or of `extra` (a model's own scalar fields)."""
    if name not in CONTROLS + tuple(extra):
        known = ", ".join(dict.fromkeys(CONTROLS + tuple(extra)))
        raise ValueError(f"{caller}: name must be one of {known}; got {name!r}")
    return name


def apply_control(params: RotorParams, speed, name: str | None, value):
    """(params, speed) with the control `name` set to `value`; traceable and batchable
    (`value` may be an array, then the varied field is too).

    `"speed_ratio"` sets $n = $ value $\\cdot\\,\\bar\\omega_n$ of `params`; `"speed"` sets
    $n$ (rad/s); a field replaces that field; a ratio `"a/b"` sets a = value $\\cdot$ b.
    For a model (an `FERotor`) `name` is one of its named parameters (`parameters`: delta,
    kc, mu, g; `"seal_1.kc"` with several elements).
    Varying a parameter leaves `speed` (rad/s) as given; a caller holding the speed ratio
    fixed recomputes it from the new parameters' $\\bar\\omega_n$. `RotorParams` validates
    concrete values, naming the field."""
    if name is None:
        return params, speed
    if name == "speed_ratio":
        return params, params.omega_bar * value
    if name == "speed":
        return params, jnp.asarray(value, dtype=jnp.float64)
    if not isinstance(params, RotorParams):
        # A model (an `FERotor`): one of its named parameters (`"kc"`, `"seal_1.kc"`), set as
        # a leaf; its caller checks the name and a concrete value.
        value = jnp.asarray(value, dtype=jnp.float64)
        return eqx.tree_at(lambda m: m.parameter(name), params, value), speed
    if name in RATIOS:
        varied, fixed = RATIOS[name]
        return dataclasses.replace(params, **{varied: value * getattr(params, fixed)}), speed
    if name in PARAM_FIELDS:
        return dataclasses.replace(params, **{name: value}), speed
    raise ValueError(f"apply_control: name must be one of {', '.join(CONTROLS)}; got {name!r}")
