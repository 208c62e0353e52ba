r"""Lyapunov exponents of the once-per-revolution (Poincaré) map.

The map $P$ takes the state at $\tau = 2\pi k$ to the state at $2\pi(k+1)$ (Eqs. 12-13 are
$2\pi$-periodic in $\tau$, so every revolution is the same map). Its tangent $DP(x)\,v$ is
computed by forward-mode differentiation (`jax.jvp`) through one revolution of the same
adaptive solve `simulate` uses, with `diffrax.ForwardMode()`; diffrax freezes the step-size
decisions (`stop_gradient` on the controller's factor), so this is the exact derivative of
the Runge-Kutta map with its steps, which converges to the tangent flow as the tolerances
shrink. The steps are kept off the hard law's kink at $r = \delta$
(`rotorjax._controller.SwitchingController`): a step straddling it would make the tangent
first-order accurate in the step size and bias the exponent (by a few $10^{-2}$ per
revolution on quasiperiodic orbits at the default tolerance, before that control).

**Why the tangent flow exists for the hard contact law.** The contact force of Eqs. (8)-(9)
is continuous at $r = \delta$: both $k_c(r-\delta)$ and the friction $\mu k_c (r-\delta)$
vanish there; only its slope jumps. The vector field is therefore Lipschitz, trajectories
cross $r = \delta$ transversally (except at grazing), and the flow is differentiable with the
variational equation using the one-sided Jacobians and no saltation term. (An impact law,
with a force jumping at contact, would need one.)

Exponents are per revolution (natural log of the growth factor per $2\pi$ of $\tau$); divide
by $2\pi/n$ for per second. The tangent vectors are renormalised (Gram-Schmidt by QR) every
revolution, the standard Benettin et al. procedure.

**A check that holds for any trajectory.** The contact force does not depend on velocity,
so the divergence of Eqs. (12)-(13) is $-2c/(mn)$ everywhere and the four exponents always
sum to $-4\pi c/(m n) = -8\pi\zeta\bar\omega_n/n$ per revolution. For the non-contacting
linear rotor each exponent is $-2\pi\zeta\bar\omega_n/n$ (underdamped).
"""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractContact, HardContact
from ._params import _concrete
from ._solve import (
    _check_positive_int,
    _check_tolerance,
    _flow,
    _solve,
    default_solver,
    resolve_initial_state,
    resolve_speed,
)


def _one_revolution(params, speed, contact, solver, rtol, atol, max_steps):
    """The once-per-revolution map in metres, and whether its solve succeeded."""

    def step(x):
        end, ok = _flow(x / params.delta, params, speed, contact, solver, rtol, atol, 1, max_steps)
        return end * params.delta, ok

    return step


def _exponents(
    params, speed, x0, contact, solver, rtol, atol, transient: int, periods: int,
    max_steps: int, n_vectors: int,
):  # fmt: skip
    """Traceable core: `(exponents, sum of log growth per revolution, final state, ok)`."""
    ok = jnp.asarray(True)
    x = x0
    if transient > 0:
        response = _solve(
            params, speed, x0, contact, solver, rtol, atol, transient, 1, 1,
            max_steps * transient, diffrax.RecursiveCheckpointAdjoint(),
        )  # fmt: skip
        x = response.final_state
        ok = response.success
        x = jnp.where(ok, x, x0)
    step = _one_revolution(params, speed, contact, solver, rtol, atol, max_steps)

    def revolution(carry, _):
        x, basis, ok = carry
        # jvp per tangent vector; vmap keeps the primal solve unbatched (computed once).
        def tangent(v):
            return jax.jvp(step, (x,), (v,), has_aux=True)

        x_next, image, step_ok = jax.vmap(tangent, in_axes=1, out_axes=(None, 1, None))(
            basis
        )
        q, r = jnp.linalg.qr(image)
        diag = jnp.diagonal(r)
        # Fix QR's sign freedom so that the basis evolves continuously.
        q = q * jnp.sign(jnp.where(diag == 0, 1.0, diag))
        growth = jnp.log(jnp.abs(diag))
        ok = ok & step_ok & jnp.all(jnp.isfinite(growth))
        return (x_next, q, ok), growth

    basis = jnp.eye(4, n_vectors, dtype=jnp.float64)
    (x, _, ok), growth = jax.lax.scan(revolution, (x, basis, ok), None, length=periods)
    return jnp.mean(growth, axis=0), growth, x, ok


_exponents_jit = eqx.filter_jit(_exponents)


def _run(caller, params, speed_ratio, speed, periods, transient, x0, contact, solver, rtol,
         atol, max_steps, n_vectors):  # fmt: skip
    periods = _check_positive_int("periods", periods, caller=caller)
    transient = _check_positive_int("transient", transient, minimum=0, caller=caller)
    if max_steps is None:
        max_steps = 4000
    max_steps = _check_positive_int("max_steps", max_steps, caller=caller)
    _check_tolerance("rtol", rtol, 1.0, caller)
    _check_tolerance("atol", atol, math.inf, caller)
    n = resolve_speed(params, speed_ratio, speed, caller)
    state = resolve_initial_state(params, x0, contact, caller)
    solver = default_solver() if solver is None else solver
    exponents, growth, _, ok = _exponents_jit(
        params, n, state, contact, solver, jnp.asarray(rtol), jnp.asarray(atol),
        transient, periods, max_steps, n_vectors,
    )  # fmt: skip
    if not bool(_concrete(ok)):
        raise RuntimeError(
            f"rotorjax.{caller}: the solve failed (step budget of {max_steps} per revolution "
            "exhausted, integrator failure or divergence); raise max_steps or loosen rtol/atol"
        )
    return np.asarray(exponents), np.asarray(growth)


def lyapunov(
    params,
    speed_ratio=None,
    *,
    speed=None,
    periods: int = 500,
    transient: int = 500,
    x0=None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
) -> float:
    r"""Largest Lyapunov exponent of the once-per-revolution map, per revolution.

    Integrates `transient` revolutions from `x0` (discarded), then propagates one tangent
    vector with the flow for `periods` revolutions by forward-mode differentiation through
    the solve, renormalising it every revolution; the exponent is the mean log growth. The
    hard contact force is continuous at $r = \delta$ (both $k_c(r-\delta)$ and its friction
    vanish there), so the tangent flow is well defined; see the module notes.

    Negative for a periodic attractor (it is $\ln|\rho|/k$ per revolution for the leading
    Floquet multiplier $\rho$ of a period-$k$ orbit), zero for a quasiperiodic one, positive
    for chaos. The finite-`periods` estimate converges like $1/$`periods`.

    **Arguments:**

    - `params`: the `RotorParams`.
    - `speed_ratio` ($n/\bar\omega_n$) or `speed` (rad/s): exactly one.
    - `periods`: revolutions over which the exponent is averaged.
    - `transient`: revolutions integrated first and discarded (0 when `x0` is already on
      the attractor, e.g. `response.final_state`).
    - `x0`: initial state as for `simulate` (None: the paper's static deflection).
    - `contact`, `solver`, `rtol`, `atol`: as for `simulate`.
    - `max_steps`: step budget per revolution (default 4000).

    **Returns:** the exponent (1/revolution) as a float.

    **Raises:** `RuntimeError` when a solve fails.
    """
    exponents, _ = _run(
        "lyapunov", params, speed_ratio, speed, periods, transient, x0, contact, solver,
        rtol, atol, max_steps, 1,
    )  # fmt: skip
    return float(exponents[0])


def lyapunov_spectrum(
    params,
    speed_ratio=None,
    *,
    speed=None,
    periods: int = 500,
    transient: int = 500,
    x0=None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
) -> np.ndarray:
    r"""All four Lyapunov exponents of the once-per-revolution map, per revolution.

    As `lyapunov`, propagating four tangent vectors and re-orthonormalising them by QR every
    revolution. They sum to $-4\pi c/(mn)$ for every trajectory (the contact force does not
    depend on velocity), a check on the result.

    **Arguments:** as `lyapunov`.

    **Returns:** the exponents (1/revolution), shape `(4,)`, in decreasing order.

    **Raises:** `RuntimeError` when a solve fails.
    """
    exponents, _ = _run(
        "lyapunov_spectrum", params, speed_ratio, speed, periods, transient, x0, contact,
        solver, rtol, atol, max_steps, 4,
    )  # fmt: skip
    return np.sort(exponents)[::-1]
