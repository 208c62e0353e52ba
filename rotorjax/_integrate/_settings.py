"""The integration settings every solve of rotorjax runs with, in one module.

As diffrax hands `solver`, `stepsize_controller` and `saveat` to one `diffeqsolve`, rotorjax
hands an `Integration` to one function, `rotorjax._integrate._diffeqsolve.integrate`. It
holds what fixes how a trajectory is integrated but not what is integrated (the model, its
speed, its start) nor where it is sampled.

Traced or static: `contact`, `solver` and `adjoint` are pytrees (their arrays traced,
their structure static); `rtol` and `atol` are whatever the caller passes: arrays are
traced (`simulate`, `lyapunov`: new values do not recompile), Python floats are static
under `eqx.filter_jit` (a sweep's chunk kernels: the tolerances are compile-time constants,
as XLA folds them). `max_steps`, `control` and `fast_forcing` are static.
"""

from typing import Literal

import diffrax
import equinox as eqx
import jax.numpy as jnp

from .._model._contact import AbstractContact, HardContact
from .._model._misc import check_tolerances, resolve_max_steps
from .._model._rigid import as_model

Control = Literal["switching", "landing", "pid"]
CONTROLS = ("switching", "landing", "pid")


def default_solver() -> diffrax.AbstractAdaptiveSolver:
    """Tsit5 with the plain bounded stage loop (cheaper per step than the checkpointed)."""
    return diffrax.Tsit5(scan_kind="bounded")


class Integration(eqx.Module):
    """How a trajectory is integrated.

    **Fields:**

    - `contact`: the contact law (`HardContact()`, `SmoothContact(width)`, ...).
    - `solver`: a diffrax adaptive solver.
    - `rtol`, `atol`: the PID controller's tolerances (atol in metres).
    - `max_steps`: the step budget per revolution; a solve over k revolutions gets k times it.
    - `control`: the step-size control around the contact law's kink
      (`rotorjax._integrate._controller`): `"switching"` keeps steps off it, which derivatives need;
      `"landing"` retries a rejected step across it to end next to the crossing (solves
      that are not differentiated); `"pid"` the PID controller alone.
    - `fast_forcing`: the vector field's shared-reduction sin/cos of the imbalance
      forcing (`VectorField`; |tau| < 1.6e6) instead of XLA's.
    - `adjoint`: the diffrax adjoint; `diffrax.ForwardMode()` for forward-mode derivatives
      and derivative-free solves.
    """

    contact: AbstractContact
    solver: diffrax.AbstractAdaptiveSolver
    rtol: object
    atol: object
    max_steps: int = eqx.field(static=True)
    control: Control = eqx.field(static=True, default="switching")
    fast_forcing: bool = eqx.field(static=True, default=False)
    adjoint: diffrax.AbstractAdjoint = diffrax.ForwardMode()

    def __check_init__(self):
        if self.control not in CONTROLS:
            raise ValueError(
                f"Integration: control must be one of {CONTROLS}, got {self.control!r}"
            )


def integration(
    caller: str,
    *,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
    model=None,
    speeds=None,
    traced: bool = True,
    **options,
) -> Integration:
    """The `Integration` of a public function's arguments, checked before work starts:
    tolerances in range (`check_tolerances`; traced ones pass), the step budget per
    revolution (None: the default of `model`, a model or `RotorParams`, at the shaft
    `speeds`, `AbstractModel.default_max_steps`: 4000 unless the model is stiffer; 4000
    without a model), the solver (None: `default_solver()`). `traced`: the
    tolerances as arrays (new values do not recompile), else as Python floats (static
    under `eqx.filter_jit`). `options`: `control`, `fast_forcing`, `adjoint`
    (`Integration`'s fields)."""
    if max_steps is None and model is not None:
        max_steps = as_model(model).default_max_steps(speeds)
    max_steps = resolve_max_steps(caller, max_steps)
    check_tolerances(caller, rtol, atol)
    convert = jnp.asarray if traced else float
    return Integration(
        contact=contact,
        solver=default_solver() if solver is None else solver,
        rtol=convert(rtol),
        atol=convert(atol),
        max_steps=max_steps,
        **options,
    )
