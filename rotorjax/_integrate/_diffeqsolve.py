r"""The one integration path: every solve of rotorjax goes through `integrate`.

A model (`rotorjax._model._interface.AbstractModel`) says what is integrated; an `Integration`
(`rotorjax._integrate._settings`) says how; a `Span` says over which interval of
$\tau = n t$ and with how many revolutions' step budget. `integrate` builds the step-size control
(`rotorjax._integrate._controller`), the divergence event and the diffrax call, and returns
the solution with a solve's result code (`SOLVE_OUTCOMES`: success, the step budget, an
integrator failure, the divergence event). Nothing in it knows the model's parameters: a
second rotor model supplies its vector field, state size and output map and passes through
unchanged.
"""

import math
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

from .._custom_types import Array, Float, IntScalar
from .._model._interface import AbstractModel
from .._results import RESULTS, code
from ._controller import landing_controller, switching_controller
from ._settings import Integration

TWO_PI = 2.0 * math.pi
SOLVE_OUTCOMES = (
    RESULTS.successful,
    RESULTS.max_steps_reached,
    RESULTS.integrator_failed,
    RESULTS.nonfinite,
    RESULTS.no_equilibrium,
    RESULTS.diverged,
    RESULTS.invalid_inputs,
)
"""A solve's outcomes in the order of their codes (`Response.result`, saved in files)."""


def _code(outcome) -> int:
    return code(SOLVE_OUTCOMES, outcome)


class Span(NamedTuple):
    """An interval of $\\tau$: from `t0` to `t1`, with a step budget of `revolutions`
    times `Integration.max_steps`; `opaque`: the times hidden from XLA (`opaque_times`)."""

    t0: object
    t1: object
    revolutions: int = 1
    opaque: bool = False


class _Beyond(eqx.Module):
    """diffrax event condition: the deflection at any node the model watches
    (`AbstractModel.divergence_outputs`: the rub node's, or each element's) is beyond its
    bound in `bounds` (the state's units)."""

    bounds: Float[Array, " k"]
    model: AbstractModel

    def __call__(self, t, y, args, **kwargs):
        u = self.model.divergence_outputs(y)
        return jnp.any(u[..., 0] * u[..., 0] + u[..., 2] * u[..., 2] > self.bounds * self.bounds)


def model_divergence_event(model: AbstractModel, scale=1.0) -> diffrax.Event:
    """A boolean diffrax `Event` that stops a solve once the deflection at any node the
    model watches exceeds its bound (`model.divergence_bounds()`: the rub node's
    `divergence_bound()`, or each element's); `scale`: the unit of the integrated state in
    metres. The bounds are computed once, outside the solve's loop."""
    return diffrax.Event(_Beyond(model.divergence_bounds() / scale, model))


def result_code(sol: diffrax.Solution) -> IntScalar:
    """The solve's code (`SOLVE_OUTCOMES`) of a diffrax solution: success, the step
    budget, the divergence event, or another integrator failure."""
    ok = sol.result == diffrax.RESULTS.successful
    steps = sol.result == diffrax.RESULTS.max_steps_reached
    diverged = sol.result == diffrax.RESULTS.event_occurred
    return jnp.where(
        ok,
        _code(RESULTS.successful),
        jnp.where(
            steps,
            _code(RESULTS.max_steps_reached),
            jnp.where(diverged, _code(RESULTS.diverged), _code(RESULTS.integrator_failed)),
        ),
    )


def opaque_times(t0, t1, opaque: bool = True):
    """A solve's start and end times, opaque to XLA (`optimization_barrier`) when `opaque`,
    for solves with `SwitchingController`: under `vmap`, times that XLA saw as constants
    made every step of its compiled loop costlier (sweep members; the cause inside XLA
    is not known). The PID controller
    alone, or with `LandingController`, costs the same either way, and keeps constant times
    (`opaque=False`: the times as given): opaque ones let XLA round the step arithmetic of
    two programs (a sweep with and without waveform samples) differently in the last bit."""
    if not opaque:
        return t0, t1
    return jax.lax.optimization_barrier(
        (jnp.asarray(t0, dtype=jnp.float64), jnp.asarray(t1, dtype=jnp.float64))
    )


def step_controller(settings: Integration, field, y0, step_ts=None):
    """The PID controller at the settings' tolerances, wrapped for `settings.control`
    around `field`'s switching function at states like `y0` (not wrapped where the field
    has none), and made to step to `step_ts` when given."""
    pid = diffrax.PIDController(rtol=settings.rtol, atol=settings.atol)
    if settings.control == "switching":
        pid = switching_controller(pid, field, y0)
    elif settings.control == "landing":
        pid = landing_controller(pid, field, y0)
    if step_ts is None:
        return pid
    return diffrax.ClipStepSizeController(pid, step_ts=step_ts)


def integrate(
    model: AbstractModel,
    settings: Integration,
    speed,
    y0,
    span: Span,
    saveat: diffrax.SaveAt = diffrax.SaveAt(t1=True),
    step_ts=None,
    scale=1.0,
) -> tuple[diffrax.Solution, IntScalar]:
    r"""Integrate `model` at shaft speed `speed` (rad/s) from `y0` over `span`, sampled at
    `saveat`, with the steps forced onto `step_ts` (an array of $\tau$) when given.
    `scale`: the unit of the integrated state in metres (the divergence event's).

    The solve never throws (`throw=False`) and stops at the divergence bound; failures are
    the returned result code (`result_code`). Traceable, not jitted itself.

    **Returns:** the `diffrax.Solution` and its result code."""
    field = model.vector_field(settings.contact, speed, settings.fast_forcing)
    t0, t1 = opaque_times(span.t0, span.t1, span.opaque)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        settings.solver,
        t0,
        t1,
        None,
        y0,
        saveat=saveat,
        stepsize_controller=step_controller(settings, field, y0, step_ts),
        max_steps=settings.max_steps * span.revolutions,
        throw=False,
        adjoint=settings.adjoint,
        event=model_divergence_event(model, scale),
    )
    return sol, result_code(sol)
