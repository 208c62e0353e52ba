r"""Reading a response: period of the Poincaré points, and the periodic / quasiperiodic /
chaotic verdict (Section 3.1).

**The period tolerance.** Two Poincaré points are "the same" when their states differ by
less than `period_tol` $\cdot\,\delta$ in the Euclidean norm of $(u_x, u_x', u_y, u_y')$
(all in m; primes are $d/d\tau$, so velocities are on the displacement scale). The default
$10^{-3}$ has to sit between two scales, with decades of margin on either side at the
paper's integrator tolerances:

- above the scatter of the returns of a converged orbit (each contact kink costs the
  Runge-Kutta step its order, so the returns scatter far more than rtol), and above the
  undecayed transient of a slowly converging long period (Fig. 6's P12 contracts slowly);
- below the distance between the closest distinct points of a real orbit, and below a
  chaotic response's near-returns.

`tests/test_analysis.py` checks the periods and verdicts of the paper's PS1 cases at
$n = 1.54\,\omega_n$ (Figs. 3-6, 10) with the default. A quasiperiodic orbit whose
rotation number is near a rational $p/q$ nearly returns after $q$ revolutions (Fig. 7's,
PS3 at $n = 2.25\,\omega_n$, after 40), so keep `max_period` no larger than the question
needs.
"""

import math
import warnings

import numpy as np

from .._integrate._solve import Response, simulate
from .._model._contact import AbstractContact, HardContact
from .._model._misc import check_int, check_positive, check_speed_choice, check_tolerance
from .._model._params import RotorParams
from .._model._rigid import as_model
from ._lyapunov import combined_uncertainty, lyapunov

PERIOD_TOL = 1e-3
# The exponent's verdict (see `verdict`): resolution floor of a 500-revolution window,
# standard errors of confidence, and the widest interval accepted as a zero exponent.
EXPONENT_TOL = 0.01
CONFIDENCE = 3.0
RESOLUTION = 0.05


def poincare_period(
    poincare, delta, *, period_tol: float = PERIOD_TOL, max_period: int | None = None
):
    r"""The least period $k$ of a sequence of Poincaré points, or 0 when none.

    $k$ is the least integer with $\|P_{i+k} - P_i\| < $ `period_tol` $\cdot\,\delta$ for every
    pair of kept points (Section 3.1.1: a period-$k$ response has $k$ distinct return
    points). See the module notes for how the default tolerance was chosen.

    **Arguments:**

    - `poincare`: Poincaré points, shape `(..., keep, 4)` (states; `Response.poincare`) or
      `(..., keep, 2)` (reduced section $(u_x, u_y)$), in m.
    - `delta`: the clearance (m), scalar or broadcastable to the batch shape.
    - `period_tol`: the tolerance relative to `delta`, in (0, 1).
    - `max_period`: the largest period tried, at most `keep // 2` (the default) so that
      every point of the cycle is seen to return at least once.

    **Returns:** an int (an int array for batched input); 0 means aperiodic within
    `max_period` revolutions (quasiperiodic, chaotic, not yet settled, or a longer period).
    NaN points (a failed solve) give 0.
    """
    points = np.asarray(poincare, dtype=np.float64)
    if points.ndim < 2 or points.shape[-1] not in (2, 4):
        raise ValueError(
            "poincare_period: poincare must have shape (..., keep, 4) or (..., keep, 2), "
            f"got {points.shape}"
        )
    keep = points.shape[-2]
    if not 0.0 < period_tol < 1.0:
        raise ValueError(
            f"poincare_period: period_tol (relative to delta) must be in (0, 1), got {period_tol}"
        )
    if max_period is None:
        max_period = keep // 2
    if not 1 <= max_period <= keep // 2:
        raise ValueError(
            f"poincare_period: max_period must be in [1, keep // 2 = {keep // 2}] for "
            f"{keep} Poincaré points, got {max_period}"
        )
    delta = np.asarray(delta, dtype=np.float64)
    if np.any(~(delta > 0)):
        raise ValueError(f"poincare_period: delta must be > 0 m, got {delta}")
    batch = points.shape[:-2]
    limit = period_tol * np.broadcast_to(delta, batch)
    period = np.zeros(batch, dtype=int)
    for k in range(max_period, 0, -1):
        distance = np.linalg.norm(points[..., k:, :] - points[..., :-k, :], axis=-1)
        # NaN compares False, so a failed solve is never periodic.
        repeats = np.all(distance < limit[..., None], axis=-1)
        period = np.where(repeats, k, period)
    return int(period) if period.ndim == 0 else period


def verdict_codes(
    period,
    exponent,
    uncertainty=0.0,
    *,
    success=True,
    contact=True,
    exponent_tol: float = EXPONENT_TOL,
    confidence: float = CONFIDENCE,
    resolution: float = RESOLUTION,
) -> np.ndarray:
    """The verdicts of `verdict` for arrays (broadcast together), as strings (an object
    array): the per-member classification of a sweep. `success` False gives `"failed"`;
    a period-1 member with `contact` False gives `"no contact"`; a NaN uncertainty counts
    as 0."""
    period = np.asarray(period, dtype=int)
    exponent = np.asarray(exponent, dtype=np.float64)
    uncertainty = np.asarray(uncertainty, dtype=np.float64)
    uncertainty = np.where(np.isnan(uncertainty), 0.0, uncertainty)
    success = np.asarray(success, dtype=bool)
    contact = np.asarray(contact, dtype=bool)
    shape = np.broadcast_shapes(
        period.shape, exponent.shape, uncertainty.shape, success.shape, contact.shape
    )
    period, exponent, uncertainty, success, contact = (
        np.broadcast_to(a, shape) for a in (period, exponent, uncertainty, success, contact)
    )
    width = exponent_tol + confidence * uncertainty
    out = np.full(shape, "unresolved", dtype=object)
    zero = (np.abs(exponent) <= width) & (width <= resolution)
    out[zero] = "quasiperiodic"
    out[exponent - width > 0] = "chaotic"
    out[~np.isfinite(exponent) & (period < 1)] = "failed"
    for k in np.unique(period[period >= 1]):
        out[period == k] = f"P{k}"
    out[(period == 1) & ~contact] = "no contact"
    out[~success] = "failed"
    return out


def verdict(
    period: int,
    exponent: float | None,
    uncertainty: float = 0.0,
    *,
    exponent_tol: float = EXPONENT_TOL,
    confidence: float = CONFIDENCE,
    resolution: float = RESOLUTION,
) -> str:
    r"""The classification from a period (0: none), the largest exponent $\lambda$ (per
    revolution) and its uncertainty $\sigma$ (`LyapunovExponent.uncertainty`: the
    batch-means standard error and the tolerance error combined).

    The exponent is known to lie in $\lambda \pm w$ with the half-width
    $w = $ `exponent_tol` $+$ `confidence` $\cdot\,\sigma$: `exponent_tol` is the
    resolution floor of a finite window (the $O(1/N)$ bias from the initial tangent
    vector, which no standard error measures), `confidence` the number of standard errors.

    - period k >= 1: `"P<k>"`;
    - otherwise $\lambda - w > 0$: `"chaotic"` (positive beyond its uncertainty);
    - otherwise $|\lambda| \le w$ and $w \le$ `resolution`: `"quasiperiodic"` (an invariant
      circle of the map has a zero exponent, and the estimate is consistent with zero and
      sharp enough to tell it from a slowly contracting orbit);
    - otherwise `"unresolved"`: clearly contracting yet with no period (a period longer than
      `max_period`, a transient not yet decayed: simulate longer or keep more), or an
      estimate too uncertain to tell zero from contraction (tighten rtol/atol).
    """
    if period >= 1:
        return f"P{period}"
    if exponent is None or not math.isfinite(exponent):
        raise ValueError("verdict: an aperiodic response needs a finite exponent")
    return str(
        verdict_codes(
            period,
            exponent,
            uncertainty,
            exponent_tol=exponent_tol,
            confidence=confidence,
            resolution=resolution,
        )[()]
    )


def classify(
    response_or_params: Response | RotorParams,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 1500,
    keep: int = 96,
    exponent_revolutions: int = 500,
    x0=None,
    contact: AbstractContact | None = None,
    period_tol: float = PERIOD_TOL,
    max_period: int | None = None,
    exponent_tol: float = EXPONENT_TOL,
    confidence: float = CONFIDENCE,
    resolution: float = RESOLUTION,
    tolerance_revolutions: int = 100,
) -> str:
    r"""Classify a steady-state response: `"P<k>"`, `"quasiperiodic"`, `"chaotic"`,
    `"unresolved"` or `"failed"`.

    The Poincaré points decide periodicity (`poincare_period`); an aperiodic response is
    then told apart by the largest Lyapunov exponent of the once-per-revolution map
    (`lyapunov`, continued from the response's final state) and its uncertainty (the
    batch-means standard error and the tolerance error combined): positive beyond its
    uncertainty is chaos; consistent with zero, with an uncertainty interval no wider
    than `resolution`, a torus; otherwise `"unresolved"` (see `verdict` for the rule).

    The defaults: `exponent_tol` = 0.01 per revolution (the floor of a 500-revolution
    window's initial-vector bias), `confidence` = 3 standard errors, `resolution` = 0.05
    per revolution (narrower than the contraction of the slowest periodic paper case,
    Fig. 6's P12, plus its own uncertainty, so that such an orbit is never read as a
    torus).

    **Arguments:**

    - `response_or_params`: a `Response` from `simulate` (its `keep` Poincaré points are
      used), or `RotorParams` or an `FERotor`, which are simulated first with `revolutions`, `keep`, `x0`,
      `contact` and `speed_ratio` or `speed`.
    - `exponent_revolutions`: revolutions over which the exponent is averaged when needed
      (continued from the response's final state, no transient).
    - `contact`: the contact law; default the `Response`'s own, or `HardContact()` for
      `RotorParams`.
    - `period_tol`, `max_period`: as for `poincare_period`; `exponent_tol`, `confidence`,
      `resolution`: as for `verdict`.
    - `tolerance_revolutions`: the revolutions of `lyapunov`'s tolerance check (0: none,
      the uncertainty is then the standard error alone).

    **Returns:** the verdict string; `"failed"` when a solve failed (the simulation's or
    the exponent's), with a `RuntimeWarning` giving the result's `reason`, as
    `Sweep.classification` marks a failed member. Bad arguments raise before any work.
    """
    caller = "classify"
    exponent_revolutions = check_int(caller, "exponent_revolutions", exponent_revolutions)
    check_tolerance(caller, "period_tol", period_tol, 1.0)
    check_positive(caller, "exponent_tol", exponent_tol)
    check_positive(caller, "confidence", confidence)
    check_positive(caller, "resolution", resolution)
    if isinstance(response_or_params, Response):
        if speed_ratio is not None or speed is not None:
            raise TypeError(f"{caller}: a Response carries its speed; pass no speed_ratio/speed")
        response = response_or_params
        if np.ndim(response.success) != 0:
            raise ValueError(f"{caller}: pass one Response, not a batch (vmap over classify)")
        kept = response.poincare.shape[-2]
        model = None
    else:
        try:
            model = as_model(response_or_params, caller)
        except TypeError:
            raise TypeError(
                f"{caller}: response_or_params must be a Response or RotorParams (or an "
                f"FERotor), got {type(response_or_params).__name__}"
            ) from None
        revolutions = check_int(caller, "revolutions", revolutions)
        kept = check_int(caller, "keep", keep, 1, revolutions)
        check_speed_choice(caller, speed_ratio, speed)
    if max_period is not None:
        check_int(caller, "max_period", max_period, 1, max(kept // 2, 1))
    if model is not None:
        response = simulate(
            model,
            speed_ratio,
            speed=speed,
            revolutions=revolutions,
            keep=keep,
            x0=x0,
            contact=HardContact() if contact is None else contact,
            samples_per_revolution=1,
        )
    if not bool(response.success):
        warnings.warn(
            f"rotorjax.classify: the simulation failed: {response.reason}",
            RuntimeWarning,
            stacklevel=2,
        )
        return "failed"
    period = poincare_period(
        response.poincare,
        as_model(response.params).clearance,
        period_tol=period_tol,
        max_period=max_period,
    )
    exponent, uncertainty = None, 0.0
    if period == 0:
        estimate = lyapunov(
            response.params,
            speed=response.speed,
            revolutions=exponent_revolutions,
            transient=0,
            tolerance_revolutions=tolerance_revolutions,
            x0=response.final_state,
            contact=response.contact if contact is None else contact,
        )
        if not bool(estimate.success):
            warnings.warn(
                f"rotorjax.classify: the Lyapunov exponent failed: {estimate.reason}",
                RuntimeWarning,
                stacklevel=2,
            )
            return "failed"
        exponent = float(estimate)
        uncertainty = estimate.uncertainty
    return verdict(
        period,
        exponent,
        uncertainty,
        exponent_tol=exponent_tol,
        confidence=confidence,
        resolution=resolution,
    )


def classify_members(
    sweep,
    *,
    period_tol: float = PERIOD_TOL,
    max_period: int | None = None,
    exponent_tol: float = EXPONENT_TOL,
    confidence: float = CONFIDENCE,
    resolution: float = RESOLUTION,
) -> np.ndarray:
    """Each member's verdict for a `Sweep` (a string array of the sweep's shape), by the
    rules of `classify`: the period of its Poincaré points, then its exponent and the
    uncertainty (the standard error and tolerance error combined), `"no contact"` for a
    period-1 member whose `max_radius` stays below the clearance, `"failed"` for a failed
    member. Without exponents an aperiodic member is `"unresolved"`."""
    success = np.asarray(sweep.success)
    delta = np.asarray(as_model(sweep.params).clearance)
    keep = np.shape(sweep.poincare)[-2]
    if keep >= 2:
        period = poincare_period(
            sweep.poincare, delta, period_tol=period_tol, max_period=max_period
        )
    else:
        period = np.zeros(success.shape, dtype=int)
    period = np.where(success, period, 0)
    radius = sweep.max_radius
    contact = np.ones(success.shape, bool) if radius is None else ~(np.asarray(radius) < delta)
    if sweep.lyapunov is None:
        exponent = np.zeros(success.shape)
        uncertainty = np.full(success.shape, np.inf)  # never decides quasiperiodic/chaotic
    else:
        exponent = np.asarray(sweep.lyapunov)
        uncertainty = combined_uncertainty(sweep.lyapunov_stderr, sweep.lyapunov_tolerance_error)
    return verdict_codes(
        period,
        exponent,
        uncertainty,
        success=success,
        contact=contact,
        exponent_tol=exponent_tol,
        confidence=confidence,
        resolution=resolution,
    )
