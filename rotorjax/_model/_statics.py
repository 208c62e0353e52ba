r"""The rotor at rest: the static deflection of the linear support and the static
equilibrium with the stator contact (Eqs. 10-11 with no motion and no imbalance).

`static_state` is the paper's initial condition; `equilibrium_state` the start
`x0="equilibrium"` of every entry point.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg
import optimistix as optx

from .._custom_types import State
from ._contact import AbstractContact, HardContact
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


def _element_forces(rotor, contact, u, speed=None):
    """Every element's static force at its displacements `u` (2 per element), stacked;
    `speed`: the shaft speed (rad/s) that a fluid film's force at rest needs."""
    forces = [
        jnp.stack(e.static_force(u[2 * k], u[2 * k + 1], contact, speed))
        for k, e in enumerate(rotor.elements)
    ]
    return forces[0] if len(forces) == 1 else jnp.concatenate(forces)


def _lent(forces, u, supports, centre):
    """The elements' static forces with the lent supports' force given back: `supports`
    times the node's displacement, the element's `u` plus its `centre` (what the
    condensation added to K); `forces` as they are where no element lends one."""
    return forces if supports is None else forces + supports * (u + centre)


def _supports(rotor, speed):
    """Each element's lent support stiffness (`AbstractElement.static_support`), twice (its
    x and y), or None where no element lends one."""
    supports = [e.static_support(speed) for e in rotor.elements]
    if all(k is None for k in supports):
        return None
    return jnp.concatenate([jnp.stack([k, k]) if k is not None else jnp.zeros(2) for k in supports])


def _clearances(rotor):
    """Each element's clearance, twice (its x and y), the unit of the condensed unknowns."""
    if len(rotor.elements) == 1:
        return rotor.elements[0].clearance
    return jnp.concatenate([jnp.stack([e.clearance, e.clearance]) for e in rotor.elements])


def _condensed_residual(u_scaled, args):
    """The rub nodes' static balance after condensing the other DOFs out, in clearances:
    $u - u_s - F f_c(u)$, $u_s$ the rub nodes' linear static deflection and $F$ their
    compliance block."""
    rotor, contact, static, compliance, speed, supports, centre = args
    scale = _clearances(rotor)
    u = u_scaled * scale
    forces = _lent(_element_forces(rotor, contact, u, speed), u, supports, centre)
    return (u - static - compliance @ forces) / scale


# A structure held by its bearings' films: Newton's full steps leave the bore (where the
# film has no force) from a start far from the equilibrium; a trust region does not.
_SUPPORTED = optx.LevenbergMarquardt(rtol=1e-10, atol=1e-12)


@eqx.filter_jit
def condensed_equilibrium_solve(rotor, contact: AbstractContact, speed=None):
    r"""The static equilibrium with contact of a linear rotor with rubs at its elements'
    nodes (an `FERotor`): $K q = f_g + P f_c(w)$ with $w = P^T q - u_s - o$ each rub's
    displacement relative to its stator's centre, $P$ placing each rub node's $(x, y)$
    force, $o$ the stators' offsets and $u_s$ a flexible stator's displacement,
    $k_s u_s = -f_c$ (zero for a rigid stator).

    Static condensation: $q = K^{-1}(f_g + P f_c)$ and $u_s = -k_s^{-1} f_c$, so $w$ solves
    the $2k$ equations ($k$ elements) $w = w_s + F f_c(w)$ with $w_s = P^T K^{-1} f_g - o$
    and the compliance $F = P^T K^{-1} P + k_s^{-1}$ (the elements' `compliance`);
    Newton's method (optimistix) from $w_s$, then $q$ and $u_s$ from $w$. Returns (the
    state $(q, 0)$, with each flexible stator's $(u_{sx}, 0, u_{sy}, 0)$ after it, ok, the
    residual in clearances). Traceable.

    An element whose force at rest depends on the shaft speed `speed` (rad/s; a journal
    bearing's film) may be the structure's only support: it lends the condensation a
    stiffness $s$ at its node (`static_support`), added to $K$ and given back in its force,
    $f(w) + s\,(w + o)$ (the node's displacement), which leaves the equilibrium as it is; Newton's method then starts from
    its `static_start` of $w_s$."""

    dofs = rotor.K.shape[0]
    elements = rotor.elements
    place = jnp.zeros((dofs, 2 * len(elements)))
    for k, element in enumerate(elements):
        x = rotor.dofs_per_node * element.node
        place = place.at[x, 2 * k].set(1.0).at[x + 1, 2 * k + 1].set(1.0)
    gravity = rotor.gravity_force()
    supports = _supports(rotor, speed)
    stiffness = rotor.K if supports is None else rotor.K + (place * supports) @ place.T
    deflection = jnp.linalg.solve(stiffness, jnp.concatenate([gravity[:, None], place], axis=1))
    centres = [e.centre for e in elements]
    own = [e.compliance() for e in elements]
    if len(elements) == 1:
        centre, own = centres[0], own[0]
    else:
        centre = jnp.concatenate(centres)
        own = jax.scipy.linalg.block_diag(*own)
    static = deflection[:, 0] @ place - centre
    compliance = place.T @ deflection[:, 1:] + own
    args = (rotor, contact, static, compliance, speed, supports, centre)
    scale = _clearances(rotor)
    start = jnp.concatenate(
        [e.static_start(static[2 * k : 2 * k + 2]) for k, e in enumerate(elements)]
    )
    sol = optx.root_find(
        _condensed_residual,
        # In clearances: the contact's stiffness over the rotor's (kc F, hundreds) amplifies
        # rounding in the step, so the step test of the force-scaled solve above (1e-12)
        # would not be met; Newton's last step is far below this one anyway.
        optx.Newton(rtol=1e-10, atol=1e-12) if supports is None else _SUPPORTED,
        start / scale,
        args=args,
        max_steps=100,
        throw=False,
    )
    residual = jnp.max(jnp.abs(_condensed_residual(sol.value, args)))
    ok = (sol.result == optx.RESULTS.successful) & (residual < 1e-9)
    u = sol.value * scale
    forces = _element_forces(rotor, contact, u, speed)
    q = deflection[:, 0] + deflection[:, 1:] @ _lent(forces, u, supports, centre)
    state = [q, jnp.zeros_like(q)]
    state += [e.static_states(forces[2 * k : 2 * k + 2]) for k, e in enumerate(elements)]
    return jnp.concatenate(state), ok, residual
