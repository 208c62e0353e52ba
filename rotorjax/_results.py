"""Outcomes: one enumeration of what can happen to a computation, and one result base.

`RESULTS` (an `eqx.Enumeration`, as diffrax's and optimistix's) names every outcome the
package reports, each with the words a user reads. A result type stores its outcome as a
small integer code (its `result` field, saved in files); the type's `outcomes` table says
which `RESULTS` member each code is, so a code is never a literal and two types' codes
translate by member (`recode`), never by an offset into a spliced tuple of reasons.

`AbstractResult` writes `check()` once for every result type, and `AbstractCodedResult`
its `reason` from the code: a scalar result gives one reason, a batched one (a `Sweep`, a
vmapped `Response`) a list in row-major order, and `check()` raises
`RuntimeError("rotorjax.<Type>: ...")` naming the first failed member.
"""

from typing import Any, ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np

_BOUND = "max(100 delta, 10 |static deflection|)"
_STEPS = (
    f"step budget of max_steps per revolution exhausted, integrator failure, divergence "
    f"beyond {_BOUND}"
)


class RESULTS(eqx.Enumeration):
    """Every outcome a rotorjax result reports; the message is its `reason`."""

    successful = "success"
    # A solve (`Response`, `Sweep` members).
    max_steps_reached = (
        "max_steps reached: the step budget ran out before the last revolution "
        "(raise max_steps, or loosen rtol/atol)"
    )
    integrator_failed = "the integrator failed (step size underflow or another diffrax failure)"
    nonfinite = "the state became non-finite (the solution diverged)"
    no_equilibrium = (
        "no static equilibrium found for x0='equilibrium' (Newton's method on the static force "
        "balance did not converge); check kxx, kyy, kxy, or pass x0 explicitly"
    )
    diverged = (
        f"the solution diverged: the deflection |u| exceeded the divergence bound {_BOUND} "
        "(loose tolerances, or a unit slip in x0 or the parameters)"
    )
    invalid_inputs = (
        "invalid input values inside jit/vmap/grad: m and delta must be > 0; kxx, kyy, c, e, "
        "kc and mu >= 0; speed > 0; rtol in (0, 1) and atol > 0; every value (parameters, "
        "speed, x0, tolerances) finite; the contact law's own parameters in range "
        "(SmoothContact width in (0, 1))"
    )
    # A Lyapunov exponent or spectrum (`LyapunovExponent`, `LyapunovSpectrum`, `Sweep`).
    transient_failed = (
        f"the transient's solve failed ({_STEPS}, or invalid traced parameter values): "
        "raise max_steps or loosen rtol/atol"
    )
    tangent_failed = (
        f"a revolution of the tangent propagation failed ({_STEPS}, invalid traced parameter "
        "values, or a tangent vector that collapsed to zero): raise max_steps or loosen "
        "rtol/atol"
    )
    tolerance_check_failed = (
        "the tolerance check (the exponent again at rtol/100, atol/100) failed: raise "
        "max_steps, or pass tolerance_revolutions=0 to skip the check"
    )
    # Newton's method on a periodic orbit (`PeriodicOrbit`).
    newton_failed = (
        "Newton's method on P^k(x) - x did not converge within max_newton_steps (or met a "
        "singular Jacobian); try another guess, e.g. a Poincaré point of a simulation"
    )
    map_failed = (
        "an integration of the map failed (step budget of max_steps per revolution "
        f"exhausted, integrator failure, divergence beyond the bound {_BOUND}, or invalid "
        "traced parameter values): raise max_steps or loosen rtol/atol"
    )
    guess_failed = "the simulation behind the default initial state failed: pass x0= explicitly"
    # Newton's method on the harmonic balance equations (`HarmonicOrbit`).
    balance_failed = (
        "Newton's method on the harmonic balance residual D X - P f(x) did not converge "
        "within max_newton_steps (or met a singular Jacobian); try another x0, more "
        "harmonics, or a smooth contact law (SmoothContact)"
    )
    # A continuation (`Branch`); its `termination` says where, in words.
    max_points_reached = "max_points reached before the end of the range"
    corrector_failed = "the corrector failed with the step size below min_step"
    boundary_failed = "the corrector failed on the range's boundary"
    no_start_orbit = "no periodic orbit to start the branch from"
    # A fit (`Fit`); its `reason` holds the verdict's words.
    fit_not_converged = "the optimiser did not converge"
    fit_solve_failed = "a solve of the model failed during the fit"
    fit_undetermined = "the covariance is singular: the data do not determine every fitted field"
    fit_implausible = (
        "the fit is implausible (an unstable fitted orbit, a value on its search box's edge, "
        "or an interval the data do not bound)"
    )
    misfit_above_noise = "the misfit is inconsistent with the noise"


def message(outcome) -> str:
    """The words of one `RESULTS` member."""
    return RESULTS[outcome]


def code(outcomes: tuple, outcome) -> int:
    """The code of `outcome` (a `RESULTS` member) in the table `outcomes`."""
    for index, member in enumerate(outcomes):
        if member is outcome:
            return index
    raise ValueError(f"{outcome!r} is not one of this result's outcomes")


def recode(codes, source: tuple, target: tuple):
    """`codes` of the table `source` as codes of the table `target`, member by member
    (traceable: a lookup in a constant array)."""
    table = jnp.asarray([code(target, member) for member in source])
    return table[codes]


class AbstractResult(eqx.Module):
    """The outcome half of every rotorjax result: `success`, `reason`, `check()`.

    A subclass has a `success` field (a bool, or a bool array for a batched result) and a
    `reason` (a field, or a property; `AbstractCodedResult` derives it from a code). It
    names its failure in `failure` ("the solve failed"); `check()` raises
    `RuntimeError("rotorjax.<Type>: <failure>: <reason>")`, or for a batched result
    `"rotorjax.<Type>: <k> of <n> <members> failed, first #<i>...: <reason>"`.
    """

    success: eqx.AbstractVar[Any]
    reason: eqx.AbstractVar[Any]

    failure: ClassVar[str] = "failed"
    members: ClassVar[str] = "members"
    # The `RESULTS` members this type can end in; a stored code indexes this table.
    outcomes: ClassVar[tuple] = (RESULTS.successful,)

    @classmethod
    def code(cls, outcome) -> int:
        """The code this type stores for `outcome`, a `RESULTS` member (its index in
        `outcomes`)."""
        return code(cls.outcomes, outcome)

    def label(self, member: int) -> str:
        """How `check()` names a failed flat `member` after its number (e.g. the control's
        value); empty by default."""
        del member
        return ""

    def detail(self) -> str:
        """What `check()` adds after a scalar result's reason; empty by default."""
        return ""

    def check(self):
        """Raise `RuntimeError` with the reason if it failed; else return self."""
        ok = np.asarray(self.success)
        if bool(np.all(ok)):
            return self
        name = f"rotorjax.{type(self).__name__}"
        reasons = self.reason
        if ok.ndim == 0:
            raise RuntimeError(f"{name}: {self.failure}: {reasons}{self.detail()}")
        bad = np.flatnonzero(~ok.ravel())
        first = int(bad[0])
        raise RuntimeError(
            f"{name}: {bad.size} of {ok.size} {self.members} failed, first #{first}"
            f"{self.label(first)}: {reasons[first]}"
        )


class AbstractCodedResult(AbstractResult):
    """A result that stores its outcome as a code: its `result` field (an int, or an int
    array for a batched result) indexes the class variable `outcomes`, a tuple of `RESULTS`
    members, and `reason` is their words."""

    result: eqx.AbstractVar[Any]

    def describe(self, codes: np.ndarray) -> list[str]:
        """The words for flat `codes`, one per member (a subclass adds what it knows, e.g.
        the divergence bound's value)."""
        return [message(self.outcomes[int(c)]) for c in codes]

    @property
    def reason(self) -> str | list[str]:
        """Why it failed, in words ("success" when it did not); a list, one per member in
        row-major order, for a batched result."""
        codes = np.asarray(self.result)
        words = self.describe(codes.ravel())
        return words[0] if codes.ndim == 0 else words
