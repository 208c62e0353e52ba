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

import warnings

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._contact import AbstractContact, HardContact
from ._custom_types import BoolScalar, IntScalar, Scalar, State
from ._misc import (
    check_int,
    check_tolerances,
    resolve_initial_state,
    resolve_max_steps,
    resolve_speed,
)
from ._solve import _flow, _solve, default_solver

# Failure codes of an exponent estimate; `LyapunovExponent.reason` turns them into words.
_REASONS = (
    "success",
    (
        "the transient's solve failed (step budget of max_steps per revolution exhausted, "
        "integrator failure or divergence): raise max_steps or loosen rtol/atol"
    ),
    (
        "a revolution of the tangent propagation failed (step budget of max_steps per "
        "revolution exhausted, integrator failure, divergence, or a tangent vector that "
        "collapsed to zero): raise max_steps or loosen rtol/atol"
    ),
)
# Batches of the per-revolution log growth for the standard error by batch means.
_BATCHES = 10


class LyapunovExponent(eqx.Module):
    r"""The largest Lyapunov exponent of the once-per-revolution map, with its standard error.

    `float(result)` is the exponent, so the result reads as a number where one is expected.

    **Fields:**

    - `exponent`: the mean log growth of the tangent vector per revolution (1/revolution)
      over the averaging window of `revolutions - transient` revolutions; NaN on failure.
    - `stderr`: its standard error by batch means: the window's per-revolution log growths
      split into 10 consecutive batches (fewer for a window shorter than 10), the standard
      deviation of the batch means over the square root of their number. It measures the
      fluctuation of the finite-time estimate, not the $O(1/N)$ bias from the initial
      tangent vector. NaN for a window of one revolution or on failure.
    - `rtol`, `atol`: the integrator's tolerances.
    - `revolutions`, `transient`: revolutions integrated in all, and those discarded first.
    - `final_state`: the state after `revolutions` revolutions (m), where a continuation
      starts; NaN on failure.
    - `success`, `result`: whether every solve succeeded, and a code that `reason`
      explains.
    """

    exponent: Scalar
    stderr: Scalar
    rtol: Scalar
    atol: Scalar
    final_state: State
    success: BoolScalar
    result: IntScalar
    revolutions: int = eqx.field(static=True)
    transient: int = eqx.field(static=True)

    @property
    def reason(self) -> str:
        """Why the estimate failed, in words ("success" when it did not)."""
        return _REASONS[int(np.asarray(self.result))]

    def check(self) -> "LyapunovExponent":
        """Raise `RuntimeError` with the reason if the estimate failed; else return self."""
        if not bool(np.asarray(self.success)):
            raise RuntimeError(f"rotorjax: the Lyapunov exponent failed: {self.reason}")
        return self

    def __float__(self) -> float:
        return float(np.asarray(self.exponent))

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from ._io import to_xarray

        return to_xarray(self)


class LyapunovSpectrum(eqx.Module):
    r"""All four Lyapunov exponents of the once-per-revolution map.

    `np.asarray(result)` is the array of exponents, so the result reads as one where an
    array is expected.

    **Fields:**

    - `exponents`: the four exponents (1/revolution), shape `(4,)`, in decreasing order;
      NaN on failure. They sum to $-4\pi c/(mn)$ for every trajectory.
    - `rtol`, `atol`, `revolutions`, `transient`, `final_state`: as for
      `LyapunovExponent`.
    - `success`, `result`: whether every solve succeeded, and a code that `reason`
      explains.
    """

    exponents: Float[Array, "4"]
    rtol: Scalar
    atol: Scalar
    final_state: State
    success: BoolScalar
    result: IntScalar
    revolutions: int = eqx.field(static=True)
    transient: int = eqx.field(static=True)

    @property
    def reason(self) -> str:
        """Why the estimate failed, in words ("success" when it did not)."""
        return _REASONS[int(np.asarray(self.result))]

    def check(self) -> "LyapunovSpectrum":
        """Raise `RuntimeError` with the reason if the estimate failed; else return self."""
        if not bool(np.asarray(self.success)):
            raise RuntimeError(f"rotorjax: the Lyapunov spectrum failed: {self.reason}")
        return self

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.exponents, dtype=dtype)


def _one_revolution(params, speed, contact, solver, rtol, atol, max_steps):
    """The once-per-revolution map in metres, and whether its solve succeeded."""

    def step(x):
        end, ok = _flow(x / params.delta, params, speed, contact, solver, rtol, atol, 1, max_steps)
        return end * params.delta, ok

    return step


def _exponents(
    params, speed, x0, contact, solver, rtol, atol, transient: int, window: int,
    max_steps: int, n_vectors: int,
):  # fmt: skip
    """Traceable core: `(exponents, log growth per revolution, final state, code)` with
    `code` as in `_REASONS`."""
    code = jnp.asarray(0)
    x = x0
    if transient > 0:
        response = _solve(
            params, speed, x0, contact, solver, rtol, atol, transient, 1, 1,
            max_steps, diffrax.RecursiveCheckpointAdjoint(),
        )  # fmt: skip
        code = jnp.where(response.success, 0, 1)
        x = jnp.where(response.success, response.final_state, x0)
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
    carry = (x, basis, jnp.asarray(True))
    (x, _, ok), growth = jax.lax.scan(revolution, carry, None, length=window)
    code = jnp.where((code == 0) & ~ok, 2, code)
    return jnp.mean(growth, axis=0), growth, x, code


_exponents_jit = eqx.filter_jit(_exponents)


def _run(caller, params, speed_ratio, speed, revolutions, transient, x0, contact, solver,
         rtol, atol, max_steps, n_vectors):  # fmt: skip
    n = resolve_speed(params, speed_ratio, speed, caller)
    revolutions = check_int(caller, "revolutions", revolutions, 1)
    transient = check_int(caller, "transient", transient, 0, revolutions - 1)
    max_steps = resolve_max_steps(caller, max_steps)
    check_tolerances(caller, rtol, atol)
    state = resolve_initial_state(params, x0, contact, caller)
    solver = default_solver() if solver is None else solver
    exponents, growth, final_state, code = _exponents_jit(
        params, n, state, contact, solver, jnp.asarray(rtol), jnp.asarray(atol),
        transient, revolutions - transient, max_steps, n_vectors,
    )  # fmt: skip
    counts = (revolutions, transient)
    return np.asarray(exponents), np.asarray(growth), final_state, int(code), counts


def _batch_means_stderr(growth: np.ndarray) -> float:
    """Standard error of the mean of `growth` (per-revolution increments) by batch means."""
    batches = min(_BATCHES, growth.size)
    if batches < 2:
        return float("nan")
    means = np.array([b.mean() for b in np.array_split(growth, batches)])
    return float(np.std(means, ddof=1) / np.sqrt(batches))


def lyapunov(
    params,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 1000,
    transient: int = 500,
    x0=None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
) -> LyapunovExponent:
    r"""Largest Lyapunov exponent of the once-per-revolution map, per revolution.

    Integrates `transient` revolutions from `x0` (discarded), then propagates one tangent
    vector with the flow for the remaining `revolutions - transient` revolutions by
    forward-mode differentiation through the solve, renormalising it every revolution; the
    exponent is the mean log growth. The hard contact force is continuous at $r = \delta$
    (both $k_c(r-\delta)$ and its friction vanish there), so the tangent flow is well
    defined; see the module notes.

    Negative for a periodic attractor (it is $\ln|\rho|/k$ per revolution for the leading
    Floquet multiplier $\rho$ of a period-$k$ orbit), zero for a quasiperiodic one, positive
    for chaos. The finite-window estimate converges like $1/N$ for a window of $N$
    revolutions.

    **Arguments:**

    - `params`: the `RotorParams`.
    - `speed_ratio` ($n/\bar\omega_n$) or `speed` (rad/s): exactly one.
    - `revolutions`: revolutions integrated in all; the exponent is averaged over the last
      `revolutions - transient`.
    - `transient`: revolutions integrated first and discarded, 0 <= transient <
      revolutions (0 when `x0` is already on the attractor, e.g. `response.final_state`).
    - `x0`: initial state as for `simulate` (None: the paper's static deflection).
    - `contact`, `solver`, `rtol`, `atol`: as for `simulate`.
    - `max_steps`: the integrator's step budget per revolution (default 4000).

    **Returns:** a `LyapunovExponent` (`float(...)` of it is the exponent, 1/revolution).
    A failed solve gives `success=False`, a `reason` and a NaN exponent (and a warning),
    never a number.

    **Raises:** `ValueError`/`TypeError` for bad arguments, before any integration.
    """
    caller = "lyapunov"
    exponents, growth, final_state, code, (revolutions, transient) = _run(
        caller, params, speed_ratio, speed, revolutions, transient, x0, contact, solver,
        rtol, atol, max_steps, 1,
    )  # fmt: skip
    success = code == 0
    if not success:
        warnings.warn(f"rotorjax.{caller}: {_REASONS[code]}", RuntimeWarning, stacklevel=2)
    nan = float("nan")
    return LyapunovExponent(
        exponent=jnp.asarray(float(exponents[0]) if success else nan),
        stderr=jnp.asarray(_batch_means_stderr(growth[:, 0]) if success else nan),
        rtol=jnp.asarray(rtol, dtype=jnp.float64),
        atol=jnp.asarray(atol, dtype=jnp.float64),
        final_state=jnp.where(success, final_state, jnp.nan),
        success=jnp.asarray(success),
        result=jnp.asarray(code),
        revolutions=revolutions,
        transient=transient,
    )


def lyapunov_spectrum(
    params,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 1000,
    transient: int = 500,
    x0=None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
) -> LyapunovSpectrum:
    r"""All four Lyapunov exponents of the once-per-revolution map, per revolution.

    As `lyapunov`, propagating four tangent vectors and re-orthonormalising them by QR every
    revolution. They sum to $-4\pi c/(mn)$ for every trajectory (the contact force does not
    depend on velocity), a check on the result.

    **Arguments:** as `lyapunov`.

    **Returns:** a `LyapunovSpectrum` (`np.asarray(...)` of it is the exponents,
    1/revolution, shape `(4,)`, in decreasing order). A failed solve gives `success=False`,
    a `reason` and NaN exponents (and a warning), never numbers.

    **Raises:** `ValueError`/`TypeError` for bad arguments, before any integration.
    """
    caller = "lyapunov_spectrum"
    exponents, _, final_state, code, (revolutions, transient) = _run(
        caller, params, speed_ratio, speed, revolutions, transient, x0, contact, solver,
        rtol, atol, max_steps, 4,
    )  # fmt: skip
    success = code == 0
    if not success:
        warnings.warn(f"rotorjax.{caller}: {_REASONS[code]}", RuntimeWarning, stacklevel=2)
    return LyapunovSpectrum(
        exponents=jnp.asarray(np.sort(exponents)[::-1] if success else np.full(4, np.nan)),
        rtol=jnp.asarray(rtol, dtype=jnp.float64),
        atol=jnp.asarray(atol, dtype=jnp.float64),
        final_state=jnp.where(success, final_state, jnp.nan),
        success=jnp.asarray(success),
        result=jnp.asarray(code),
        revolutions=revolutions,
        transient=transient,
    )
