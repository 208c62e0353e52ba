r"""The rotor at rest: the static deflection of the linear support and the static
equilibrium with the stator contact (Eqs. 10-11 with no motion and no imbalance).

`static_state` is the paper's initial condition; `equilibrium_state` the start
`x0="equilibrium"` of every entry point.
"""

import equinox as eqx
import jax.numpy as jnp
import optimistix as optx

from ._contact import AbstractContact, HardContact
from ._custom_types import State
from ._params import RotorParams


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
