r"""The rotor at rest: the static deflection of the linear support and the static
equilibrium with the stator contact (Eqs. 10-11 with no motion and no imbalance).

`static_state` is the paper's initial condition; `equilibrium_state` the start
`x0="equilibrium"` of every entry point.
"""

import equinox as eqx
import jax.numpy as jnp
import optimistix as optx

from .._custom_types import State
from ._contact import AbstractContact, HardContact
from ._fe._stator import stator_compliance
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


def _condensed_residual(u_scaled, args):
    """The rub node's static balance after condensing the other DOFs out, in clearances:
    $u - u_s - F f_c(u)$, $u_s$ the rub node's linear static deflection and $F$ its 2x2
    compliance block."""
    rotor, contact, static, compliance = args
    u = u_scaled * rotor.delta
    fx, fy = contact.force(u[0], u[1], rotor.kc, rotor.mu, rotor.delta)
    return (u - static - compliance @ jnp.stack([fx, fy])) / rotor.delta


@eqx.filter_jit
def condensed_equilibrium_solve(rotor, contact: AbstractContact):
    r"""The static equilibrium with contact of a linear rotor with a rub at one node (an
    `FERotor`): $K q = f_g + P f_c(w)$ with $w = P^T q - u_s - o$ the rub displacement
    relative to the stator's centre, $P$ placing the rub node's $(x, y)$ force, $o$ the
    stator's offset and $u_s$ a flexible stator's displacement, $k_s u_s = -f_c$ (zero for
    a rigid stator).

    Static condensation: $q = K^{-1}(f_g + P f_c)$ and $u_s = -k_s^{-1} f_c$, so $w$ solves
    the two equations $w = w_s + F f_c(w)$ with $w_s = P^T K^{-1} f_g - o$ and the compliance
    $F = P^T K^{-1} P + k_s^{-1}$ (`stator_compliance`); Newton's method (optimistix) from
    $w_s$, then $q$ and $u_s$ from $w$. Returns (the state $(q, 0)$, with a flexible
    stator's $(u_{sx}, 0, u_{sy}, 0)$ after it, ok, the residual in clearances).
    Traceable."""

    dofs = rotor.K.shape[0]
    x = rotor.dofs_per_node * rotor.rub_node
    place = jnp.zeros((dofs, 2)).at[x, 0].set(1.0).at[x + 1, 1].set(1.0)
    gravity = rotor.gravity_force()
    deflection = jnp.linalg.solve(rotor.K, jnp.concatenate([gravity[:, None], place], axis=1))
    static = deflection[:, 0] @ place - rotor.stator_offset
    compliance = place.T @ deflection[:, 1:] + stator_compliance(rotor)
    args = (rotor, contact, static, compliance)
    sol = optx.root_find(
        _condensed_residual,
        # In clearances: the contact's stiffness over the rotor's (kc F, hundreds) amplifies
        # rounding in the step, so the step test of the force-scaled solve above (1e-12)
        # would not be met; Newton's last step is far below this one anyway.
        optx.Newton(rtol=1e-10, atol=1e-12),
        static / rotor.delta,
        args=args,
        max_steps=100,
        throw=False,
    )
    residual = jnp.max(jnp.abs(_condensed_residual(sol.value, args)))
    ok = (sol.result == optx.RESULTS.successful) & (residual < 1e-9)
    u = sol.value * rotor.delta
    fx, fy = contact.force(u[0], u[1], rotor.kc, rotor.mu, rotor.delta)
    q = deflection[:, 0] + deflection[:, 1:] @ jnp.stack([fx, fy])
    state = [q, jnp.zeros_like(q)]
    if rotor.stator_mass is not None:
        sx, sy = -fx / rotor.stator_kx, -fy / rotor.stator_ky
        state.append(jnp.stack([sx, jnp.zeros_like(sx), sy, jnp.zeros_like(sy)]))
    return jnp.concatenate(state), ok, residual
