r"""Reading a response: period of the Poincaré points, and the periodic / quasiperiodic /
chaotic verdict (Section 3.1).

**The period tolerance.** Two Poincaré points are "the same" when their states differ by
less than `tol` $\cdot\,\delta$ in the Euclidean norm of $(u_x, u_x', u_y, u_y')$ (all in m;
primes are $d/d\tau$, so velocities are on the displacement scale). The default
$10^{-3}$ sits two decades from what was measured on the paper's PS1 cases at
$n = 1.54\,\omega_n$ (Figs. 3-6, 10) at the paper's tolerances (rtol $10^{-9}$, atol
$10^{-13}$ m), both ways:

- below it: the scatter of returns of a converged orbit, $\approx 10^{-5}\delta$ for P1, P2
  and P3 (each contact kink costs the Runge-Kutta step its order), and the undecayed
  transient of the slowly converging P12 after 1500 revolutions, $2\times10^{-4}\delta$
  (its leading exponent is only $-0.034$ per revolution);
- above it: the closest distinct points of a real orbit, $8\times10^{-2}\delta$ (P12 compared
  six revolutions apart), and the chaotic case's near-returns, $\geq 0.3\,\delta$.

A quasiperiodic orbit whose rotation number is near a rational $p/q$ nearly returns after
$q$ revolutions: Fig. 7's (PS3, $n = 2.25\,\omega_n$) comes back within
$1.5\times10^{-3}\delta$ after 40. So keep `max_period` no larger than the question needs.
"""

import math

import numpy as np

from ._contact import AbstractContact, HardContact
from ._lyapunov import lyapunov
from ._misc import check_int, check_positive, check_speed_choice, check_tolerance
from ._params import RotorParams
from ._solve import Response, simulate

PERIOD_TOL = 1e-3
EXPONENT_TOL = 0.02


def poincare_period(poincare, delta, *, tol: float = PERIOD_TOL, max_period: int | None = None):
    r"""The least period $k$ of a sequence of Poincaré points, or 0 when none.

    $k$ is the least integer with $\|P_{i+k} - P_i\| < $ `tol` $\cdot\,\delta$ for every
    pair of kept points (Section 3.1.1: a period-$k$ response has $k$ distinct return
    points). See the module notes for how the default tolerance was chosen.

    **Arguments:**

    - `poincare`: Poincaré points, shape `(..., keep, 4)` (states; `Response.poincare`) or
      `(..., keep, 2)` (reduced section $(u_x, u_y)$), in m.
    - `delta`: the clearance (m), scalar or broadcastable to the batch shape.
    - `tol`: the tolerance relative to `delta`, in (0, 1).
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
    if not 0.0 < tol < 1.0:
        raise ValueError(f"poincare_period: tol (relative to delta) must be in (0, 1), got {tol}")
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
    limit = tol * np.broadcast_to(delta, batch)
    period = np.zeros(batch, dtype=int)
    for k in range(max_period, 0, -1):
        distance = np.linalg.norm(points[..., k:, :] - points[..., :-k, :], axis=-1)
        # NaN compares False, so a failed solve is never periodic.
        repeats = np.all(distance < limit[..., None], axis=-1)
        period = np.where(repeats, k, period)
    return int(period) if period.ndim == 0 else period


def verdict(period: int, exponent: float | None, *, exponent_tol: float = EXPONENT_TOL) -> str:
    """The classification from a period (0: none) and the largest exponent (per revolution).

    - period k >= 1: `"P<k>"`;
    - otherwise exponent > `exponent_tol`: `"chaotic"`;
    - otherwise |exponent| <= `exponent_tol`: `"quasiperiodic"` (an invariant circle of the
      map has a zero exponent; the finite-time estimate converges like 1/revolutions);
    - otherwise (no period, yet clearly contracting): `"unresolved"`, a period longer than
      `max_period` or a transient not yet decayed: simulate longer or keep more.
    """
    if period >= 1:
        return f"P{period}"
    if exponent is None or not math.isfinite(exponent):
        raise ValueError("verdict: an aperiodic response needs a finite exponent")
    if exponent > exponent_tol:
        return "chaotic"
    if exponent >= -exponent_tol:
        return "quasiperiodic"
    return "unresolved"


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
    tol: float = PERIOD_TOL,
    max_period: int | None = None,
    exponent_tol: float = EXPONENT_TOL,
) -> str:
    r"""Classify a steady-state response: `"P<k>"`, `"quasiperiodic"` or `"chaotic"`.

    The Poincaré points decide periodicity (`poincare_period`); an aperiodic response is
    then told apart by the largest Lyapunov exponent of the once-per-revolution map
    (`lyapunov`, continued from the response's final state): positive is chaos, zero
    (within `exponent_tol` per revolution) a torus. A response that repeats within no
    `max_period` revolutions yet contracts clearly is `"unresolved"` (see `verdict`).

    The default `exponent_tol` = 0.02 per revolution: the chaotic Fig. 10 case
    (PS1, c = 4309.5 N s/m) has +0.15, the quasiperiodic Figs. 7-8 (PS3) estimates over
    500 revolutions are -0.002 and -0.008.

    **Arguments:**

    - `response_or_params`: a `Response` from `simulate` (its `keep` Poincaré points are
      used), or `RotorParams`, which are simulated first with `revolutions`, `keep`, `x0`,
      `contact` and `speed_ratio` or `speed`.
    - `exponent_revolutions`: revolutions over which the exponent is averaged when needed
      (continued from the response's final state, no transient).
    - `contact`: the contact law; default the `Response`'s own, or `HardContact()` for
      `RotorParams`.
    - `tol`, `max_period`: as for `poincare_period`; `exponent_tol`: as above.

    **Returns:** the verdict string.

    **Raises:** `RuntimeError` when a solve failed (the simulation's or the exponent's;
    their `check()`).
    """
    caller = "classify"
    exponent_revolutions = check_int(caller, "exponent_revolutions", exponent_revolutions)
    check_tolerance(caller, "tol", tol, 1.0)
    check_positive(caller, "exponent_tol", exponent_tol)
    if isinstance(response_or_params, Response):
        if speed_ratio is not None or speed is not None:
            raise TypeError(f"{caller}: a Response carries its speed; pass no speed_ratio/speed")
        response = response_or_params
        if np.ndim(response.success) != 0:
            raise ValueError(f"{caller}: pass one Response, not a batch (vmap over classify)")
        kept = response.poincare.shape[-2]
    elif isinstance(response_or_params, RotorParams):
        revolutions = check_int(caller, "revolutions", revolutions)
        kept = check_int(caller, "keep", keep, 1, revolutions)
        check_speed_choice(caller, speed_ratio, speed)
    else:
        raise TypeError(
            f"{caller}: response_or_params must be a Response or RotorParams, got "
            f"{type(response_or_params).__name__}"
        )
    if max_period is not None:
        check_int(caller, "max_period", max_period, 1, max(kept // 2, 1))
    if isinstance(response_or_params, RotorParams):
        response = simulate(
            response_or_params, speed_ratio, speed=speed, revolutions=revolutions, keep=keep,
            x0=x0, contact=HardContact() if contact is None else contact,
            samples_per_revolution=1,
        )  # fmt: skip
    response.check()
    period = poincare_period(
        response.poincare, response.params.delta, tol=tol, max_period=max_period
    )
    exponent = None
    if period == 0:
        estimate = lyapunov(
            response.params, speed=response.speed, revolutions=exponent_revolutions,
            transient=0, x0=response.final_state,
            contact=response.contact if contact is None else contact,
        )  # fmt: skip
        exponent = float(estimate.check())
    return verdict(period, exponent, exponent_tol=exponent_tol)
