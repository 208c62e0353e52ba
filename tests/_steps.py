"""Step-by-step records of an adaptive solve, for the tests of the kink-aware step control
(`rotorjax._integrate._controller`) and for benchmarks/hard_derivatives.py.

`Recording` passes a step-size controller through and writes every step it decides on to a
`Log`; `recorded_steps` runs a Tsit5 solve of a vector field with it; `stage_gaps` recomputes the seven stage states of a Tsit5 step from diffrax's
tableau (independently of the solver that took it) and returns the contact gap
g = r - delta at each.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


class Log:
    """Where `Recording` writes (a static field of it: hashed by identity)."""

    def __init__(self):
        self.entries = []


class Recording(diffrax.AbstractAdaptiveStepSizeController):
    """`controller` passed through; every step it decides on is appended to `log.entries`
    as (t0, t1, y0, accepted, controller state before the step)."""

    controller: diffrax.AbstractAdaptiveStepSizeController
    log: Log = eqx.field(static=True)

    rtol = property(lambda self: self.controller.rtol)
    atol = property(lambda self: self.controller.atol)
    norm = property(lambda self: self.controller.norm)

    def wrap(self, direction):
        return self

    def init(self, *args):
        return self.controller.init(*args)

    def adapt_step_size(self, t0, t1, y0, y1, args, y_error, error_order, state):
        out = self.controller.adapt_step_size(t0, t1, y0, y1, args, y_error, error_order, state)

        def record(t0, t1, y0, accepted, state):
            values = (t0, t1, y0, accepted)
            self.log.entries.append(tuple(np.asarray(v) for v in values) + (state,))

        jax.debug.callback(record, t0, t1, y0, out[0], state)
        return out


def stage_gaps(field, delta: float, t0: float, t1: float, y0) -> np.ndarray:
    """g = r - delta at the seven stage states of the Tsit5 step [t0, t1] from y0 of
    `field` (a `rotorjax.VectorField`), from diffrax's tableau."""
    tableau = diffrax.Tsit5.tableau
    h = t1 - t0
    y0 = np.asarray(y0)
    ks = [np.asarray(field(t0, jnp.asarray(y0)))]
    states = [y0]
    for row, c in zip(tableau.a_lower, tableau.c):
        y = y0 + h * sum(a * k for a, k in zip(row, ks))
        states.append(y)
        ks.append(np.asarray(field(t0 + c * h, jnp.asarray(y))))
    return np.array([np.hypot(y[0], y[2]) - delta for y in states])


def recorded_steps(field, controller, x0, span: float) -> list:
    """Every step of a `diffrax.Tsit5` solve of `field` over [0, span] from `x0` with the
    step-size `controller`, as `Recording` writes them; the solve must succeed."""
    recording = Recording(controller, Log())
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        diffrax.Tsit5(),
        0.0,
        span,
        None,
        jnp.asarray(x0),
        stepsize_controller=recording,
        max_steps=20_000,
    )
    assert sol.result == diffrax.RESULTS.successful
    return recording.log.entries
