r"""Shared machinery of the entry points (private helpers only): argument validation,
speed and initial-state resolution.

It sits with the model, above the parameters and contact laws (it imports `_params`,
`_contact`, `_custom_types` and `_statics`), so that `simulate`, `sweep`, `periodic_orbit`,
`continuation`, `lyapunov`, `classify` and the command line check their arguments and name
their controls the same way. Every refusal names the caller, the argument, the allowed
range and the value received: ``"sweep: keep must be an integer in [1, 500], got 600"``.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Scalar
from ._contact import AbstractContact
from ._interface import DEFAULT_MAX_STEPS, AbstractModel
from ._params import concrete_value

VERSION = "0.1.0"
"""The package's version (`rotorjax.__version__`), recorded in every result file."""

SPEED_ERROR = "give exactly one of speed_ratio (n / omega_bar) and speed (rad/s)"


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
        concrete_value(value) is None and not hasattr(value, "dtype")
    ):
        raise TypeError(f"{caller}: {name} must be a real number in (0, {upper:g}), got {value!r}")
    v = concrete_value(value)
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
    v = concrete_value(value)
    if v is not None and not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ValueError(f"{caller}: {name} must be finite and > 0, got {value}")


def check_finite(caller: str, name: str, value) -> None:
    """A finite value (every element of an array); traced values pass unchecked."""
    v = concrete_value(value)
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


def resolve_speed(model: AbstractModel, speed_ratio, speed, caller: str) -> Scalar:
    r"""Shaft speed $n$ (rad/s) of `model` from exactly one of `speed_ratio`
    ($n/\bar\omega_n$) and `speed` (rad/s), validated (finite, > 0) when concrete."""
    check_speed_choice(caller, speed_ratio, speed)
    if speed is None:
        model.check_reference_frequency(caller)
    name, value = ("speed_ratio", speed_ratio) if speed is None else ("speed", speed)
    if np.ndim(value) != 0:
        raise ValueError(
            f"{caller}: {name} must be one number, got shape {np.shape(value)}; for many "
            "speeds use rotorjax.sweep(params, 'speed_ratio', values, ...)"
        )
    check_positive(caller, name, value)
    value = jnp.asarray(value, dtype=jnp.float64)
    return model.omega_bar * value if speed is None else value


def resolve_start(model: AbstractModel, x0, contact: AbstractContact, caller: str, speed=None):
    """The initial state for `x0` of `model`, and whether it has one: None (the model's
    default start, `initial_state`, the static deflection: refused where it is undefined,
    `undefined_start_message`, or where the model refuses its reference frequency),
    "equilibrium" (the static equilibrium with contact, `equilibrium_solve`; found False
    where none was found, the state then zeros) or a finite state of shape
    (`model.state_size`,). `speed`: the shaft speed (rad/s) of the equilibrium. Returns
    (state, found)."""
    size, text = model.state_size, model.state_text
    if x0 is None:
        state = model.initial_state()
        u = concrete_value(state)
        if u is not None and not np.all(np.isfinite(u)):
            raise ValueError(model.undefined_start_message(caller))
        # A K that the supports do not make positive definite has no stable static
        # deflection either (an indefinite K solves K q = f_g, to a point it falls from).
        model.check_reference_frequency(caller)
        return state, True
    if isinstance(x0, str):
        if x0 != "equilibrium":
            raise ValueError(
                f"{caller}: x0 must be None, 'equilibrium' or a state {text}, got {x0!r}"
            )
        state, found, _ = model.equilibrium_solve(contact, speed)
        return jnp.where(found, state, 0.0), found
    if np.shape(x0) != (size,):
        raise ValueError(
            f"{caller}: x0 must be a state {text} of shape ({size},), got shape "
            f"{np.shape(x0)} (metres, primes d/dtau; one state per call; for many states "
            "use rotorjax.sweep, which takes one per member, or jax.vmap)"
        )
    if not isinstance(x0, jax.Array) and concrete_value(x0) is None:
        raise TypeError(
            f"{caller}: x0 must be a state {text} of real numbers (m, primes d/dtau), got {x0!r}"
        )
    x0 = jnp.asarray(x0, dtype=jnp.float64)
    check_finite(caller, "x0", x0)
    return x0, True


def resolve_initial_state(
    model: AbstractModel, x0, contact: AbstractContact, caller: str, speed=None
):
    """`resolve_start` for an analysis that needs a start: "equilibrium" where none is
    found is a `RuntimeError` (as `rotorjax.equilibrium_state`)."""
    state, found = resolve_start(model, x0, contact, caller, speed)
    if found is not True and not bool(found):
        raise RuntimeError(
            f"rotorjax.{caller}: no static equilibrium found (Newton's method on the static "
            "force balance did not converge); pass x0 explicitly"
        )
    return state
