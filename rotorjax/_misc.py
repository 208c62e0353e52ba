r"""Shared machinery of the entry points: argument validation, speed and initial-state
resolution, the list of `RotorParams` fields and the control table.

This is the ground floor above the parameters and contact laws (it imports only
`_params`, `_contact` and `_custom_types`), so that `simulate`, `sweep`, `periodic_orbit`,
`continuation`, `lyapunov`, `classify` and the command line check their arguments and name
their controls the same way. Every refusal names the caller, the argument, the allowed
range and the value received: ``"sweep: keep must be an integer in [1, 500], got 600"``.
"""

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ._contact import AbstractContact, HardContact
from ._custom_types import Scalar, State
from ._params import RotorParams, _concrete

PARAM_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RotorParams))
"""The `RotorParams` fields in declaration order (read from the dataclass)."""

RATIOS: dict[str, tuple[str, str]] = {"kxx/kyy": ("kxx", "kyy"), "kxy/kyy": ("kxy", "kyy")}
"""Ratio controls: name -> (field varied, field it is a ratio to, held fixed)."""

CONTROLS: tuple[str, ...] = ("speed_ratio", "speed") + PARAM_FIELDS + tuple(RATIOS)
r"""Parameter names a sweep or a branch can vary: the speed (as `speed_ratio`,
$n/\bar\omega_n$, or `speed` in rad/s), any `RotorParams` field, or a stiffness ratio
(`"kxx/kyy"` varies $k_{xx}$ = value $\cdot k_{yy}$ with $k_{yy}$ fixed, Figs. 19-20;
`"kxy/kyy"` varies $k_{xy}$, Fig. 18)."""

SPEED_ERROR = "give exactly one of speed_ratio (n / omega_bar) and speed (rad/s)"

DEFAULT_MAX_STEPS = 4000
"""The integrator's default step budget per revolution (a leg of k revolutions gets k
times as many)."""


def check_int(caller: str, name: str, value, minimum: int = 1, maximum: int | None = None) -> int:
    """`value` as an int in [`minimum`, `maximum`]; `TypeError` for a non-integer (bools
    included), `ValueError` outside the range."""
    allowed = (
        f"an integer >= {minimum}" if maximum is None else f"an integer in [{minimum}, {maximum}]"
    )
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{caller}: {name} must be {allowed}, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        raise ValueError(f"{caller}: {name} must be {allowed}, got {value}")
    return int(value)


def check_real(caller: str, name: str, value, low: float, high: float = math.inf) -> float:
    """A real number in the open interval (low, high)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"{caller}: {name} must be a real number in ({low:g}, {high:g}), got {value!r} "
            f"({type(value).__name__})"
        )
    if not (math.isfinite(value) and low < value < high):
        raise ValueError(f"{caller}: {name} must be in ({low:g}, {high:g}), got {value}")
    return float(value)


def check_tolerance(caller: str, name: str, value, upper: float = math.inf) -> None:
    """A tolerance must be finite and in (0, `upper`); traced values pass unchecked."""
    if isinstance(value, (str, bytes, bool)) or (
        _concrete(value) is None and not hasattr(value, "dtype")
    ):
        raise TypeError(f"{caller}: {name} must be a real number in (0, {upper:g}), got {value!r}")
    v = _concrete(value)
    if v is None:
        return
    if not (np.all(np.isfinite(v)) and np.all(v > 0) and np.all(v < upper)):
        raise ValueError(f"{caller}: {name} must be in (0, {upper:g}), got {value}")


def check_tolerances(caller: str, rtol, atol) -> None:
    """The integrator's tolerances: rtol in (0, 1), atol (m) in (0, inf)."""
    check_tolerance(caller, "rtol", rtol, 1.0)
    check_tolerance(caller, "atol", atol, math.inf)


def check_positive(caller: str, name: str, value) -> None:
    """A finite value > 0 (every element of an array); traced values pass unchecked."""
    v = _concrete(value)
    if v is not None and not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ValueError(f"{caller}: {name} must be finite and > 0, got {value}")


def check_finite(caller: str, name: str, value) -> None:
    """A finite value (every element of an array); traced values pass unchecked."""
    v = _concrete(value)
    if v is not None and not np.all(np.isfinite(v)):
        raise ValueError(f"{caller}: {name} must be finite, got {value}")


def resolve_max_steps(caller: str, max_steps: int | None) -> int:
    """The step budget per revolution: `DEFAULT_MAX_STEPS` for None, else an int >= 1."""
    if max_steps is None:
        return DEFAULT_MAX_STEPS
    return check_int(caller, "max_steps", max_steps)


def check_speed_choice(caller: str, speed_ratio, speed) -> None:
    """Exactly one of `speed_ratio` and `speed`; `TypeError` otherwise."""
    if (speed_ratio is None) == (speed is None):
        raise TypeError(f"{caller}: {SPEED_ERROR}")


def resolve_speed(params: RotorParams, speed_ratio, speed, caller: str) -> Scalar:
    r"""Shaft speed $n$ (rad/s) from exactly one of `speed_ratio` ($n/\bar\omega_n$) and
    `speed` (rad/s), validated (finite, > 0) when concrete."""
    check_speed_choice(caller, speed_ratio, speed)
    name, value = ("speed_ratio", speed_ratio) if speed is None else ("speed", speed)
    if np.ndim(value) != 0:
        raise ValueError(
            f"{caller}: {name} must be one number, got shape {np.shape(value)}; for many "
            "speeds use rotorjax.sweep(params, 'speed_ratio', values, ...)"
        )
    check_positive(caller, name, value)
    value = jnp.asarray(value, dtype=jnp.float64)
    return params.omega_bar * value if speed is None else value


def static_state(params: RotorParams) -> State:
    """The paper's initial condition: static deflection of the linear support under
    gravity (the stator ignored), zero velocity. Traceable."""
    ux, uy = params.static_deflection
    zero = jnp.zeros_like(ux)
    return jnp.stack([ux, zero, uy, zero])


def _equilibrium_residual(u_scaled, args):
    params, contact = args
    u = u_scaled * params.delta
    fx, fy = contact.force(u[0], u[1], params.kc, params.mu, params.delta)
    rx = -(params.kxx * u[0] + params.kxy * u[1]) + fx
    ry = -(params.kxy * u[0] + params.kyy * u[1]) + fy - params.m * params.g
    # Scale forces by the support force at one clearance so that tolerances are relative.
    scale = (jnp.abs(params.kxx) + jnp.abs(params.kyy) + params.kc) * params.delta
    return jnp.stack([rx, ry]) / scale


@eqx.filter_jit
def equilibrium_solve(params: RotorParams, contact: AbstractContact):
    """Newton's method on the static force balance: (u (m), ok, relative residual).
    Traceable (sweeps vmap it)."""
    ux, uy = params.static_deflection
    guess = jnp.stack([ux, uy]) / params.delta
    guess = jnp.where(jnp.all(jnp.isfinite(guess)), guess, jnp.zeros(2))
    sol = optx.root_find(
        _equilibrium_residual,
        optx.Newton(rtol=1e-12, atol=1e-14),
        guess,
        args=(params, contact),
        max_steps=100,
        throw=False,
    )
    residual = jnp.max(jnp.abs(_equilibrium_residual(sol.value, (params, contact))))
    ok = (sol.result == optx.RESULTS.successful) & (residual < 1e-9)
    return sol.value * params.delta, ok, residual


def equilibrium_state(params: RotorParams, contact: AbstractContact = HardContact()) -> State:
    r"""Static equilibrium of the rotor under gravity, the stator contact included.

    Solves $K u = F_C(u) - m g\,\hat y$ (Eqs. 10-11 with $\ddot u = \dot u = 0$ and no
    imbalance) by Newton's method from the static deflection of the linear support.

    **Arguments:**

    - `params`: the `RotorParams`; `contact`: the contact law (default `HardContact()`).

    **Returns:** the state $(u_x, 0, u_y, 0)$.

    **Raises:** `RuntimeError` when Newton's method finds no equilibrium.
    """
    u, ok, residual = equilibrium_solve(params, contact)
    if not bool(ok):
        raise RuntimeError(
            "rotorjax: no static equilibrium found (Newton's method on the static "
            f"force balance did not converge; relative residual {float(residual):.3g}). "
            "Check the support stiffnesses kxx, kyy, kxy, or pass x0 explicitly."
        )
    return jnp.stack([u[0], 0.0, u[1], 0.0])


def resolve_initial_state(params: RotorParams, x0, contact: AbstractContact, caller: str) -> State:
    """The initial state for `x0`: None (static deflection), "equilibrium" (the static
    equilibrium with contact, `rotorjax.equilibrium_state`) or a finite state of shape
    (4,)."""
    if x0 is None:
        state = static_state(params)
        u = _concrete(state)
        if u is not None and not np.all(np.isfinite(u)):
            raise ValueError(
                f"{caller}: the default start, the static deflection of the linear support "
                "K u = (0, -m g), is undefined: the stiffness matrix [[kxx, kxy], [kxy, kyy]] "
                f"is singular (kxx={_concrete(params.kxx)}, kyy={_concrete(params.kyy)}, "
                f"kxy={_concrete(params.kxy)}); pass x0 (a state [ux, ux', uy, uy'] in "
                "metres), or x0='equilibrium' where the stator holds the rotor"
            )
        return state
    if isinstance(x0, str):
        if x0 != "equilibrium":
            raise ValueError(
                f"{caller}: x0 must be None, 'equilibrium' or a state [ux, ux', uy, uy'], "
                f"got {x0!r}"
            )
        return equilibrium_state(params, contact)
    if np.shape(x0) != (4,):
        raise ValueError(
            f"{caller}: x0 must be a state [ux, ux', uy, uy'] of shape (4,), got shape "
            f"{np.shape(x0)} (one state per call; for many states use rotorjax.sweep, "
            "which takes one per member, or jax.vmap)"
        )
    if not isinstance(x0, jax.Array) and _concrete(x0) is None:
        raise TypeError(
            f"{caller}: x0 must be a state [ux, ux', uy, uy'] of real numbers (m, primes "
            f"d/dtau), got {x0!r}"
        )
    x0 = jnp.asarray(x0, dtype=jnp.float64)
    check_finite(caller, "x0", x0)
    return x0


def check_control(caller: str, name) -> str:
    """`name` must be one of `CONTROLS`."""
    if name not in CONTROLS:
        raise ValueError(f"{caller}: name must be one of {', '.join(CONTROLS)}; got {name!r}")
    return name


def apply_control(params: RotorParams, speed, name: str | None, value):
    """(params, speed) with the control `name` set to `value`; traceable and batchable
    (`value` may be an array, then the varied field is too).

    `"speed_ratio"` sets $n = $ value $\\cdot\\,\\bar\\omega_n$ of `params`; `"speed"` sets
    $n$ (rad/s); a field replaces that field; a ratio `"a/b"` sets a = value $\\cdot$ b.
    Varying a parameter leaves `speed` (rad/s) as given; a caller holding the speed ratio
    fixed recomputes it from the new parameters' $\\bar\\omega_n$. `RotorParams` validates
    concrete values, naming the field."""
    if name is None:
        return params, speed
    if name == "speed_ratio":
        return params, params.omega_bar * value
    if name == "speed":
        return params, jnp.asarray(value, dtype=jnp.float64)
    if name in RATIOS:
        varied, fixed = RATIOS[name]
        return dataclasses.replace(params, **{varied: value * getattr(params, fixed)}), speed
    if name in PARAM_FIELDS:
        return dataclasses.replace(params, **{name: value}), speed
    raise ValueError(f"apply_control: name must be one of {', '.join(CONTROLS)}; got {name!r}")
