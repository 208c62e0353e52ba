r"""Lyapunov exponents of the once-per-revolution (Poincaré) map.

The map $P$ takes the state at $\tau = 2\pi k$ to the state at $2\pi(k+1)$ (Eqs. 12-13 are
$2\pi$-periodic in $\tau$, so every revolution is the same map). Its tangent $DP(x)\,v$ is
computed by forward-mode differentiation (`jax.jvp`) through one revolution of the same
adaptive solve `simulate` uses, with `diffrax.ForwardMode()`; diffrax freezes the step-size
decisions (`stop_gradient` on the controller's factor), so this is the exact derivative of
the Runge-Kutta map with its steps, which converges to the tangent flow as the tolerances
shrink. The steps are kept off the hard law's kink at $r = \delta$
(`rotorjax._integrate._controller.SwitchingController`): a step straddling it would make the tangent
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
revolution, the standard Benettin et al. procedure: a `lax.scan` of one-revolution solves
from $\tau = 0$ (`_one_revolution`), which under a sweep's `vmap` costs about half of what
one solve over several revolutions landing on each of their ends did. The transient before
them is one solve that is not differentiated, with the sweeps' cheaper step control at the
kink (`rotorjax._integrate._controller.LandingController`). The forcing's sin/cos are the
sweeps' fast ones (`VectorField(fast_forcing=True)`), so `lyapunov` and
`sweep(..., lyapunov=True)` are one computation (revolutions <= 250 000).

**A check that holds for any trajectory.** The contact force does not depend on velocity,
so the divergence of Eqs. (12)-(13) is $-2c/(mn)$ everywhere and the four exponents always
sum to $-4\pi c/(m n) = -8\pi\zeta\bar\omega_n/n$ per revolution. For the non-contacting
linear rotor each exponent is $-2\pi\zeta\bar\omega_n/n$ (underdamped).
"""

import dataclasses
import warnings
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._custom_types import BoolScalar, IntScalar, Scalar, State
from .._integrate._settings import Integration, integration
from .._integrate._solve import Window, check_initial_state, flow_map, solve_window
from .._layout import Layout, register, scalars
from .._model._contact import AbstractContact, HardContact
from .._model._dataset import AbstractSavable
from .._model._rigid import as_model
from .._model._misc import check_int, resolve_initial_state, resolve_speed
from .._results import RESULTS, AbstractCodedResult, message

# Batches of the per-revolution log growth for the standard error by batch means.
_BATCHES = 10
# The tolerance check integrates again at the tolerances divided by this, with this many
# times the step budget per revolution (a fifth-order method needs 100**(1/5) = 2.5 times
# the steps).
_TIGHTER = 100.0
_TIGHT_BUDGET = 3


# The outcomes of an exponent estimate, in the order of their codes (`result`).
EXPONENT_OUTCOMES = (
    RESULTS.successful,
    RESULTS.transient_failed,
    RESULTS.tangent_failed,
    RESULTS.tolerance_check_failed,
)


class LyapunovExponent(AbstractCodedResult, AbstractSavable):
    r"""The largest Lyapunov exponent of the once-per-revolution map, with its uncertainty.

    `float(result)` is the exponent, so the result reads as a number where one is expected.

    **Fields:**

    - `exponent`: the mean log growth of the tangent vector per revolution (1/revolution)
      over the averaging window of `revolutions - transient` revolutions; NaN on failure.
    - `stderr`: its standard error by batch means: the window's per-revolution log growths
      split into 10 consecutive batches (fewer for a window shorter than 10), the standard
      deviation of the batch means over the square root of their number. It measures the
      fluctuation of the finite-time estimate, not the $O(1/N)$ bias from the initial
      tangent vector. NaN for a window of one revolution or on failure.
    - `tolerance_error`: an estimate of the error the integrator's tolerances put into the
      exponent: over the first `tolerance_revolutions` revolutions of the window, the
      tangent map at rtol/100 and atol/100 is propagated beside the one at rtol, atol, along
      the same trajectory; the absolute mean difference of their log growths per
      revolution. (Along one trajectory their fluctuations cancel and the difference is
      the bias of the tangent map; two separate runs would drift apart on the attractor
      and measure mostly the finite-time fluctuation.) NaN when the check was skipped
      (`tolerance_revolutions=0`) or failed.
    - `rtol`, `atol`: the integrator's tolerances.
    - `revolutions`, `transient`, `tolerance_revolutions`: revolutions integrated in all,
      those discarded first, and those of the tolerance check.
    - `final_state`: the state after `revolutions` revolutions (m), where a continuation
      starts; NaN on failure.
    - `success`, `result`: whether every solve succeeded, and a code that `reason`
      explains.
    """

    exponent: Scalar
    stderr: Scalar
    tolerance_error: Scalar
    rtol: Scalar
    atol: Scalar
    final_state: State
    success: BoolScalar
    result: IntScalar
    revolutions: int = eqx.field(static=True)
    transient: int = eqx.field(static=True)
    tolerance_revolutions: int = eqx.field(static=True, default=0)

    @property
    def uncertainty(self) -> float:
        r"""The combined uncertainty $\sqrt{\mathrm{stderr}^2 + \mathrm{tolerance\_error}^2}$
        (a missing term counts as 0); NaN on failure."""
        return float(combined_uncertainty(self.stderr, self.tolerance_error))

    outcomes = EXPONENT_OUTCOMES
    failure = "the Lyapunov exponent failed"

    def __float__(self) -> float:
        return float(np.asarray(self.exponent))


register(
    LyapunovExponent,
    Layout(
        dims={
            **scalars("exponent", "stderr", "tolerance_error", "rtol", "atol", "success", "result"),
            "final_state": ("component",),
        },
        units={
            "exponent": "1/revolution",
            "stderr": "1/revolution",
            "atol": "m",
            "rtol": "1",
            "final_state": "m",
            "tolerance_error": "1/revolution",
        },
        long_names={
            "exponent": "largest Lyapunov exponent of the once-per-revolution map",
            "stderr": "standard error by batch means",
            "tolerance_error": "estimated error from the integrator's tolerances "
            "(tangent map at rtol/100 beside it, same trajectory)",
            "final_state": "state after the last revolution",
        },
    ),
)


def combined_uncertainty(stderr, tolerance_error):
    """$\\sqrt{s^2 + t^2}$ with a NaN term counted as 0 (NaN only when both are NaN);
    numpy, broadcasting."""
    s = np.asarray(stderr, dtype=np.float64)
    t = np.asarray(tolerance_error, dtype=np.float64)
    both = np.isnan(s) & np.isnan(t)
    total = np.sqrt(np.nan_to_num(s) ** 2 + np.nan_to_num(t) ** 2)
    return np.where(both, np.nan, total)


class LyapunovSpectrum(AbstractCodedResult, AbstractSavable):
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

    outcomes = EXPONENT_OUTCOMES
    failure = "the Lyapunov spectrum failed"

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.exponents, dtype=dtype)


register(
    LyapunovSpectrum,
    Layout(
        dims={
            **scalars("rtol", "atol", "success", "result"),
            "exponents": ("exponent",),
            "final_state": ("component",),
        },
        units={"exponents": "1/revolution", "atol": "m", "rtol": "1", "final_state": "m"},
        long_names={
            "exponents": "Lyapunov exponents of the once-per-revolution map, decreasing",
            "final_state": "state after the last revolution",
        },
    ),
)


def _one_revolution(params, speed, settings: Integration):
    """The once-per-revolution map in metres, and whether its solve succeeded."""

    delta = as_model(params).clearance

    def step(x):
        end, ok = flow_map(x / delta, params, speed, settings, 1)
        return end * delta, ok

    return step


def _tangent_window(params, speed, x, settings: Integration, window: int, n_vectors: int):
    """`window` revolutions of the state and `n_vectors` tangent vectors from `x`, one
    solve and one renormalisation a revolution: `(state at the end, ok, log growth
    (window, n_vectors), state at the start of every revolution (window, 4))`."""
    step = _one_revolution(params, speed, settings)

    def revolution(carry, _):
        x, basis, ok = carry

        # jvp per tangent vector; vmap keeps the primal solve unbatched (computed once).
        def tangent(v):
            return jax.jvp(step, (x,), (v,), has_aux=True)

        x_next, image, step_ok = jax.vmap(tangent, in_axes=1, out_axes=(None, 1, None))(basis)
        q, r = jnp.linalg.qr(image)
        diag = jnp.diagonal(r)
        # Fix QR's sign freedom so that the basis evolves continuously.
        q = q * jnp.sign(jnp.where(diag == 0, 1.0, diag))
        growth = jnp.log(jnp.abs(diag))
        ok = ok & step_ok & jnp.all(jnp.isfinite(growth))
        return (x_next, q, ok), (growth, x)

    basis = jnp.eye(x.shape[0], n_vectors, dtype=jnp.float64)
    carry = (x, basis, jnp.asarray(True))
    (x, _, ok), (growth, states) = jax.lax.scan(revolution, carry, None, length=window)
    return x, ok, growth, states


def _tolerance_check(params, speed, x, settings: Integration, window: int):
    """Mean over `window` revolutions of the difference in log growth per revolution between
    the tangent map at rtol/100, atol/100 and at rtol, atol, both along the same trajectory
    (the one at rtol, atol) with their own unit tangent vectors; and whether every solve
    succeeded.

    Along one trajectory the two growths fluctuate together, so their difference isolates
    the error of the tangent map itself (the bias of the discrete adaptive map's
    derivative) from the trajectory's own finite-time fluctuations."""
    loose = _one_revolution(params, speed, settings)
    tighter = dataclasses.replace(
        settings, rtol=settings.rtol / _TIGHTER, atol=settings.atol / _TIGHTER
    )
    tight = _one_revolution(params, speed, tighter)

    def revolution(carry, _):
        x, v_loose, v_tight, ok = carry
        x_next, image_loose, ok_loose = jax.jvp(loose, (x,), (v_loose,), has_aux=True)
        _, image_tight, ok_tight = jax.jvp(tight, (x,), (v_tight,), has_aux=True)
        norm_loose = jnp.linalg.norm(image_loose)
        norm_tight = jnp.linalg.norm(image_tight)
        difference = jnp.log(norm_tight) - jnp.log(norm_loose)
        ok = ok & ok_loose & ok_tight & jnp.isfinite(difference)
        return (x_next, image_loose / norm_loose, image_tight / norm_tight, ok), difference

    e1 = jnp.eye(x.shape[0], 1, dtype=jnp.float64)[:, 0]
    (_, _, _, ok), difference = jax.lax.scan(
        revolution, (x, e1, e1, jnp.asarray(True)), None, length=window
    )
    return jnp.mean(difference), ok


def _batch_means(growth, batches: int = _BATCHES):
    """Standard error of the mean of `growth` (per-revolution increments, shape (N,)) by
    batch means (`np.array_split` batches); traceable, NaN for N < 2."""
    size = growth.shape[0]
    batches = min(batches, size)
    if batches < 2:
        return jnp.asarray(jnp.nan)
    means = jnp.stack([b.mean() for b in jnp.array_split(growth, batches)])
    return jnp.std(means, ddof=1) / jnp.sqrt(batches)


class Plan(NamedTuple):
    """What an exponent estimate integrates (static): `transient` revolutions, then a
    `window` of tangent propagation with `n_vectors` vectors, and a tolerance check over
    `tolerance_revolutions` of them (0: none)."""

    transient: int
    window: int
    n_vectors: int
    tolerance_revolutions: int = 0


def estimate_exponents(params, speed, x0, settings: Integration, plan: Plan):
    """Traceable core (a sweep member vmaps it): a dict of the exponents `(n_vectors,)`,
    the log growth per revolution `(window, n_vectors)`, the batch-means standard error and
    the tolerance error of the first exponent, the state at the start of every revolution
    of the window `(window, 4)` (Poincaré points), the final state and the failure code
    (as in `EXPONENT_OUTCOMES`). The transient is not differentiated: its steps only retry next to
    the hard law's kink (`LandingController`), the window's are kept off it. Every solve
    uses the fast forcing; `settings.adjoint` is the transient's."""
    settings = dataclasses.replace(settings, fast_forcing=True)
    code = jnp.asarray(0)
    x = x0
    if plan.transient > 0:
        landing = dataclasses.replace(settings, control="landing")
        response = solve_window(params, speed, x0, landing, Window(plan.transient, 1, 1))
        code = jnp.where(response.success, 0, LyapunovExponent.code(RESULTS.transient_failed))
        x = jnp.where(response.success, response.final_state, x0)
    start = x
    x, ok, growth, states = _tangent_window(
        params, speed, start, settings, plan.window, plan.n_vectors
    )
    code = jnp.where((code == 0) & ~ok, LyapunovExponent.code(RESULTS.tangent_failed), code)
    tolerance_error = jnp.asarray(jnp.nan)
    if plan.tolerance_revolutions > 0:
        # The tighter run takes about 100**(1/5) = 2.5 times the steps: 3 times the budget.
        budget = dataclasses.replace(settings, max_steps=_TIGHT_BUDGET * settings.max_steps)
        difference, tight_ok = _tolerance_check(
            params, speed, start, budget, plan.tolerance_revolutions
        )
        tolerance_error = jnp.where(tight_ok, jnp.abs(difference), jnp.nan)
        failed = LyapunovExponent.code(RESULTS.tolerance_check_failed)
        code = jnp.where((code == 0) & ~tight_ok, failed, code)
    return dict(
        exponents=jnp.mean(growth, axis=0),
        growth=growth,
        stderr=_batch_means(growth[:, 0]),
        tolerance_error=tolerance_error,
        poincare=states,
        final_state=x,
        code=code,
    )


_exponents_jit = eqx.filter_jit(estimate_exponents)


def _run(caller, params, speeds: tuple, counts: tuple, x0, options: dict):
    """Checks and the jitted estimate behind `lyapunov` and `lyapunov_spectrum`: `speeds`
    (speed_ratio, speed), `counts` (revolutions, transient, n_vectors,
    tolerance_revolutions), `options` the integration's (`contact`, `solver`, `rtol`,
    `atol`, `max_steps`). Returns the estimate's dict and the checked counts."""
    revolutions, transient, n_vectors, tolerance_revolutions = counts
    model = as_model(params, caller)
    n = resolve_speed(model, *speeds, caller)
    # The forcing's fast sin/cos (`VectorField(fast_forcing=True)`) hold for |tau| < 1.6e6.
    revolutions = check_int(caller, "revolutions", revolutions, 1, 250_000)
    transient = check_int(caller, "transient", transient, 0, revolutions - 1)
    tolerance_revolutions = check_int(
        caller, "tolerance_revolutions", tolerance_revolutions, 0, revolutions - transient
    )
    settings = integration(
        caller, adjoint=diffrax.RecursiveCheckpointAdjoint(), model=model, speeds=n, **options
    )
    state = resolve_initial_state(model, x0, settings.contact, caller, n)
    check_initial_state(model, state, caller)
    window = revolutions - transient
    plan = Plan(transient, window, n_vectors, tolerance_revolutions)
    out = _exponents_jit(model, n, state, settings, plan)
    return out, (revolutions, transient, tolerance_revolutions)


def lyapunov(
    params,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 1000,
    transient: int = 500,
    tolerance_revolutions: int = 100,
    x0=None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
) -> LyapunovExponent:
    r"""Largest Lyapunov exponent of the once-per-revolution map, per revolution, with its
    standard error and an estimate of its tolerance error.

    Integrates `transient` revolutions from `x0` (discarded), then carries one tangent
    vector through the remaining `revolutions - transient` revolutions (forward-mode
    differentiation through the solve, renormalised every revolution); the exponent is
    the mean log growth, $\ln|\rho|/k$ per revolution for the leading Floquet multiplier
    $\rho$ of a period-$k$ orbit, zero for a quasiperiodic one, positive for chaos. The
    tolerance check repeats its first `tolerance_revolutions` revolutions' tangent maps at
    rtol/100 and atol/100; `tolerance_error` is the absolute mean difference of the two
    log growths per revolution. Derivation and costs: docs/analysis.md.

    **Arguments:**

    - `params`: the `RotorParams`.
    - `speed_ratio` ($n/\bar\omega_n$) or `speed` (rad/s): exactly one.
    - `revolutions`: revolutions integrated in all; the exponent is averaged over the last
      `revolutions - transient`.
    - `transient`: revolutions integrated first and discarded, 0 <= transient <
      revolutions (0 when `x0` is already on the attractor, e.g. `response.final_state`).
    - `tolerance_revolutions`: revolutions of the tolerance check, 0 <= it <=
      `revolutions - transient` (0: no check, `tolerance_error` NaN).
    - `x0`: initial state as for `simulate` (None: the paper's static deflection).
    - `contact`, `solver`, `rtol`, `atol`: as for `simulate`.
    - `max_steps`: the integrator's step budget per revolution (None: `simulate`'s
      default, 4000 or a stiff `FERotor`'s more); the tolerance check, at tolerances 100
      times tighter, gets 3 times it.

    **Returns:** a `LyapunovExponent` (`float(...)` of it is the exponent, 1/revolution).
    A failed solve gives `success=False`, a `reason` and a NaN exponent (and a warning),
    never a number.

    **Raises:** `ValueError`/`TypeError` for bad arguments, before any integration.
    """
    caller = "lyapunov"
    ints = (revolutions, transient, tolerance_revolutions)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in ints):
        if revolutions > transient >= 0:  # a window shorter than the check shortens it
            tolerance_revolutions = min(tolerance_revolutions, revolutions - transient)
    options = dict(contact=contact, solver=solver, rtol=rtol, atol=atol, max_steps=max_steps)
    out, (revolutions, transient, tolerance_revolutions) = _run(
        caller,
        params,
        (speed_ratio, speed),
        (revolutions, transient, 1, tolerance_revolutions),
        x0,
        options,
    )
    code = int(out["code"])
    success = code == 0
    if not success:
        warnings.warn(
            f"rotorjax.{caller}: {message(EXPONENT_OUTCOMES[code])}", RuntimeWarning, stacklevel=2
        )
    nan = jnp.asarray(float("nan"))
    return LyapunovExponent(
        exponent=jnp.where(success, out["exponents"][0], nan),
        stderr=jnp.where(success, out["stderr"], nan),
        tolerance_error=jnp.where(success, out["tolerance_error"], nan),
        rtol=jnp.asarray(rtol, dtype=jnp.float64),
        atol=jnp.asarray(atol, dtype=jnp.float64),
        final_state=jnp.where(success, out["final_state"], jnp.nan),
        success=jnp.asarray(success),
        result=jnp.asarray(code),
        revolutions=revolutions,
        transient=transient,
        tolerance_revolutions=tolerance_revolutions,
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
    # As many vectors as the model's state has components.
    size = as_model(params, "lyapunov_spectrum").state_size
    caller = "lyapunov_spectrum"
    options = dict(contact=contact, solver=solver, rtol=rtol, atol=atol, max_steps=max_steps)
    out, (revolutions, transient, _) = _run(
        caller, params, (speed_ratio, speed), (revolutions, transient, size, 0), x0, options
    )
    code, exponents, final_state = (
        int(out["code"]),
        np.asarray(out["exponents"]),
        out["final_state"],
    )
    success = code == 0
    if not success:
        warnings.warn(
            f"rotorjax.{caller}: {message(EXPONENT_OUTCOMES[code])}", RuntimeWarning, stacklevel=2
        )
    return LyapunovSpectrum(
        exponents=jnp.asarray(np.sort(exponents)[::-1] if success else np.full(size, np.nan)),
        rtol=jnp.asarray(rtol, dtype=jnp.float64),
        atol=jnp.asarray(atol, dtype=jnp.float64),
        final_state=jnp.where(success, final_state, jnp.nan),
        success=jnp.asarray(success),
        result=jnp.asarray(code),
        revolutions=revolutions,
        transient=transient,
    )
