r"""Integration of Eqs. (12)-(13) and the `Response` it returns.

Time is the scaled $\tau = n t$ internally (one revolution is $2\pi$); the API takes and
reports SI quantities, and `Response.t` gives physical time. States are
$(u_x, u_x', u_y, u_y')$ with primes $d/d\tau$: multiply the velocity components by $n$ for
m/s.

A solve runs in two legs. The transient leg integrates the first `transient = revolutions - keep`
revolutions saving only its end point. The kept leg forces the step-size controller to
land exactly on every $\tau = 2\pi k$ (diffrax's `ClipStepSizeController(step_ts=...)`), so
the Poincaré points are step end points, never an interpolation across a contact kink;
the waveform samples in between come from the solver's dense output.
"""

import dataclasses
import math
import warnings
from typing import Literal

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractContact, HardContact
from ._controller import switching_controller
from ._custom_types import BoolScalar, IntScalar, Poincare, Scalar, State, Taus, Waveform
from ._misc import (
    check_int,
    check_tolerances,
    equilibrium_solve,
    resolve_initial_state,
    resolve_max_steps,
    resolve_speed,
)
from ._params import RotorParams, _concrete
from ._vector_field import VectorField

TWO_PI = 2.0 * math.pi

# Failure codes of a solve; `Response.reason` turns them into words.
_REASONS = (
    "success",
    "max_steps reached: the step budget ran out before the last revolution "
    "(raise max_steps, or loosen rtol/atol)",
    "the integrator failed (step size underflow or another diffrax failure)",
    "the state became non-finite (the solution diverged)",
    "no static equilibrium found for x0='equilibrium' (Newton's method on the static force "
    "balance did not converge); check kxx, kyy, kxy, or pass x0 explicitly",
)


class Response(eqx.Module):
    """The steady-state response of one simulation.

    **Fields:**

    - `params`: the `RotorParams` simulated; `contact`: the contact law; `speed`: shaft
      speed $n$ (rad/s).
    - `tau`: sample times of the kept revolutions in $\\tau = n t$ (rad), shape
      `(keep * samples_per_revolution,)`, uniformly spaced and starting at a whole revolution,
      so an FFT of the waveform sees whole revolutions.
    - `waveform`: the state at `tau`, shape `(keep * samples_per_revolution, 4)`.
    - `poincare`: the state at $\\tau = 2\\pi k$ for the last `keep` revolutions
      ($k = $ `revolutions - keep, ..., revolutions - 1`), shape `(keep, 4)`; each is a step end
      point of the integrator.
    - `final_state`: the state at $\\tau = 2\\pi\\,$`revolutions`, where a continuation starts.
    - `success`, `result`: whether the solve succeeded, and a code that `reason` explains.
      A failed solve's `waveform`, `poincare` and `final_state` are NaN, never a truncated
      orbit.
    - `num_steps`, `num_rejected`: integrator steps taken (accepted and rejected) and
      rejected.
    - `samples_per_revolution`: waveform samples per revolution.
    - `solver`, `rtol`, `atol`, `max_steps`: the integrator settings `simulate` ran with
      (its repr, tolerances, step budget per revolution), recorded for the result files;
      None for a solve run under a transformation with traced tolerances.
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar
    tau: Taus
    waveform: Waveform
    poincare: Poincare
    final_state: State
    success: BoolScalar
    result: IntScalar
    num_steps: IntScalar
    num_rejected: IntScalar
    samples_per_revolution: int = eqx.field(static=True)
    solver: str | None = eqx.field(static=True, default=None)
    rtol: float | None = eqx.field(static=True, default=None)
    atol: float | None = eqx.field(static=True, default=None)
    max_steps: int | None = eqx.field(static=True, default=None)

    @property
    def speed_ratio(self) -> Scalar:
        r"""$n / \bar\omega_n$."""
        return self.speed / self.params.omega_bar

    @property
    def t(self) -> Taus:
        """Sample times in seconds."""
        return self.tau / self.speed

    @property
    def ux(self):
        return self.waveform[..., 0]

    @property
    def uy(self):
        return self.waveform[..., 2]

    @property
    def r(self):
        """Radial deflection $r = \\sqrt{u_x^2 + u_y^2}$ (m) at `tau`."""
        return jnp.hypot(self.waveform[..., 0], self.waveform[..., 2])

    @property
    def velocity(self):
        """$(\\dot u_x, \\dot u_y)$ in m/s at `tau`, shape `(samples, 2)`."""
        return self.waveform[..., 1::2] * self.speed[..., None, None]

    @property
    def reason(self) -> str | list[str]:
        """Why the solve failed, in words ("success" when it did not)."""
        codes = np.asarray(self.result)
        if codes.ndim == 0:
            return _REASONS[int(codes)]
        return [_REASONS[int(c)] for c in codes.ravel()]

    def check(self) -> "Response":
        """Raise `RuntimeError` with the reason if the solve failed; else return self."""
        ok = np.asarray(self.success)
        if not np.all(ok):
            reasons = self.reason
            if isinstance(reasons, list):
                bad = [i for i, s in enumerate(ok.ravel()) if not s]
                reasons = f"{len(bad)} members failed, first #{bad[0]}: {reasons[bad[0]]}"
            raise RuntimeError(f"rotorjax: the solve failed: {reasons}")
        return self

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from ._io import to_xarray

        return to_xarray(self)


def default_solver() -> diffrax.AbstractAdaptiveSolver:
    """Tsit5 with the plain bounded stage loop (cheaper per step than the checkpointed)."""
    return diffrax.Tsit5(scan_kind="bounded")


def _result_code(sol: diffrax.Solution) -> IntScalar:
    ok = sol.result == diffrax.RESULTS.successful
    steps = sol.result == diffrax.RESULTS.max_steps_reached
    return jnp.where(ok, 0, jnp.where(steps, 1, 2))


def _solve(
    params: RotorParams,
    speed: Scalar,
    x0: State,
    contact: AbstractContact,
    solver: diffrax.AbstractAdaptiveSolver,
    rtol,
    atol,
    revolutions: int,
    keep: int,
    samples_per_revolution: int,
    max_steps: int,
    adjoint: diffrax.AbstractAdjoint,
    fast_forcing: bool = False,
    switching: bool = True,
) -> Response:
    """The traceable solve behind `simulate` (and every sweep member). Not jitted itself.

    `max_steps` is the step budget per revolution: each leg gets it times its revolutions.

    `fast_forcing` selects `VectorField`'s shared-reduction sin/cos of the imbalance forcing
    (sweeps; |tau| < 1.6e6) instead of XLA's; both are accurate to about an ulp.
    `switching`: keep steps off the contact law's kink (`rotorjax._controller`), which
    derivatives need; derivative-free sweeps turn it off (it costs them time per step)."""
    term = diffrax.ODETerm(VectorField(params, contact, speed, fast_forcing=fast_forcing))
    pid = diffrax.PIDController(rtol=rtol, atol=atol)
    pid = switching_controller(pid, term.vector_field) if switching else pid
    skip = revolutions - keep
    steps = jnp.asarray(0)
    rejected = jnp.asarray(0)
    code = jnp.asarray(0)
    y = jnp.asarray(x0, dtype=jnp.float64)
    if skip > 0:
        sol = diffrax.diffeqsolve(
            term, solver, 0.0, TWO_PI * skip, None, y,
            saveat=diffrax.SaveAt(t1=True), stepsize_controller=pid,
            max_steps=max_steps * skip, throw=False, adjoint=adjoint,
        )  # fmt: skip
        y = sol.ys[-1]
        steps = steps + sol.stats["num_steps"]
        rejected = rejected + sol.stats["num_rejected_steps"]
        code = _result_code(sol)
    n_samples = keep * samples_per_revolution
    taus = TWO_PI * (skip + jnp.arange(n_samples + 1) / samples_per_revolution)
    ends = TWO_PI * (skip + jnp.arange(keep + 1, dtype=jnp.float64))
    sol = diffrax.diffeqsolve(
        term, solver, ends[0], ends[-1], None, y,
        saveat=diffrax.SaveAt(ts=taus),
        stepsize_controller=diffrax.ClipStepSizeController(pid, step_ts=ends),
        max_steps=max_steps * keep, throw=False, adjoint=adjoint,
    )  # fmt: skip
    steps = steps + sol.stats["num_steps"]
    rejected = rejected + sol.stats["num_rejected_steps"]
    code = jnp.where(code == 0, _result_code(sol), code)
    ys = sol.ys
    code = jnp.where((code == 0) & ~jnp.all(jnp.isfinite(ys)), 3, code)
    success = code == 0
    ys = jnp.where(success, ys, jnp.nan)
    return Response(
        params=params,
        contact=contact,
        speed=jnp.asarray(speed, dtype=jnp.float64),
        tau=taus[:-1],
        waveform=ys[:-1],
        poincare=ys[:-1:samples_per_revolution],
        final_state=ys[-1],
        success=success,
        result=code,
        num_steps=steps,
        num_rejected=rejected,
        samples_per_revolution=samples_per_revolution,
    )


_solve_jit = eqx.filter_jit(_solve)


def _controller(rtol, atol, refine, revolutions: int, field=None):
    """The step-size controller: PID, made to step to the times `refine` (grazing windows,
    see `_grazing_windows`) when given, and kept off the contact kink for `field` (a
    `VectorField`; `rotorjax._controller`) when given."""
    pid = diffrax.PIDController(rtol=rtol, atol=atol)
    pid = pid if field is None else switching_controller(pid, field)
    ends = TWO_PI * jnp.arange(1, revolutions + 1, dtype=jnp.float64)
    step_ts = ends if refine is None else jnp.concatenate([ends, refine])
    return diffrax.ClipStepSizeController(pid, step_ts=step_ts)


def _flow(
    z: State,
    params: RotorParams,
    speed: Scalar,
    contact: AbstractContact,
    solver: diffrax.AbstractAdaptiveSolver,
    rtol,
    atol,
    revolutions: int,
    max_steps: int,
    refine=None,
):
    """$P^k(z\\delta)/\\delta$ for k = `revolutions`, from $\\tau = 0$: the k-fold
    once-per-revolution map in clearance units (Floquet analysis, Lyapunov exponents), and
    whether the solve succeeded. Forward-mode differentiable. `max_steps`: the step budget
    per revolution. `refine`: extra times (in [0, 2πk]) the integrator must step to."""
    term = diffrax.ODETerm(VectorField(params, contact, speed))
    sol = diffrax.diffeqsolve(
        term, solver, 0.0, TWO_PI * revolutions, None, z * params.delta,
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=_controller(rtol, atol, refine, revolutions, term.vector_field),
        max_steps=max_steps * revolutions, throw=False, adjoint=diffrax.ForwardMode(),
    )  # fmt: skip
    end = sol.ys[-1] / params.delta
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(end))
    return end, ok


def _without_equilibrium(response: Response, found) -> Response:
    """`response` marked failed (code 4, NaN data) where no equilibrium was `found`."""

    def nan(a):
        return jnp.where(found, a, jnp.nan)

    return eqx.tree_at(
        lambda r: (r.waveform, r.poincare, r.final_state, r.success, r.result),
        response,
        (nan(response.waveform), nan(response.poincare), nan(response.final_state),
         response.success & found, jnp.where(found, response.result, 4)),
    )  # fmt: skip


def simulate(
    params: RotorParams,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int,
    keep: int,
    samples_per_revolution: int = 128,
    x0: State | Literal["equilibrium"] | None = None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
    adjoint: diffrax.AbstractAdjoint = diffrax.RecursiveCheckpointAdjoint(),
) -> Response:
    r"""Simulate the rotor for `revolutions` revolutions and keep the last `keep`.

    Integrates Eqs. (12)-(13) from $\tau = 0$ to $2\pi\,$`revolutions` with an adaptive
    Runge-Kutta method at the paper's tolerances (rtol $10^{-9}$, atol $10^{-13}$ m).

    **Arguments:**

    - `params`: the `RotorParams`.
    - `speed_ratio`: shaft speed as $n/\bar\omega_n$; or `speed`: $n$ in rad/s. Exactly one.
    - `revolutions`: revolutions to integrate in all (the paper uses 500, or 1500 at low
      damping); `keep`: the last revolutions to return, 1 <= keep <= revolutions (the
      first `revolutions - keep` are the transient).
    - `samples_per_revolution`: waveform samples per kept revolution.
    - `x0`: initial state $(u_x, u_x', u_y, u_y')$ (m, primes $d/d\tau$); None for the
      paper's static deflection with zero velocity; "equilibrium" for the static
      equilibrium including contact (`equilibrium_state`); where none is found the
      `Response` reports it (`success=False`, a `reason`, NaN data), it does not raise.
    - `contact`: `HardContact()` (the paper's law) or `SmoothContact(width)`.
    - `solver`: a diffrax adaptive solver; default `Tsit5(scan_kind="bounded")`.
    - `rtol`, `atol`: tolerances of the PID step-size controller (atol in metres).
    - `max_steps`: the integrator's step budget per revolution (default 4000); the
      transient leg gets `max_steps * (revolutions - keep)`, the kept one `max_steps * keep`.
    - `adjoint`: diffrax adjoint; `diffrax.ForwardMode()` for forward-mode derivatives.

    **Returns:** a `Response`. A failed solve (step budget exhausted, divergence) has
    `success=False`, a `reason`, and NaN data; a warning is issued when called eagerly.

    Jitted once per (revolutions, keep, samples_per_revolution, solver, contact type); parameter
    values, speed and x0 are traced, so new values do not recompile.
    """
    caller = "simulate"
    revolutions = check_int(caller, "revolutions", revolutions)
    keep = check_int(caller, "keep", keep, 1, revolutions)
    samples_per_revolution = check_int(caller, "samples_per_revolution", samples_per_revolution)
    max_steps = resolve_max_steps(caller, max_steps)
    check_tolerances(caller, rtol, atol)
    n = resolve_speed(params, speed_ratio, speed, caller)
    found = True
    if isinstance(x0, str) and x0 == "equilibrium":
        # A failed equilibrium is a numerical failure: reported in the Response, not raised.
        u, found, _ = equilibrium_solve(params, contact)
        state = jnp.where(found, jnp.stack([u[0], 0.0, u[1], 0.0]), 0.0)
    else:
        state = resolve_initial_state(params, x0, contact, caller)
    solver = default_solver() if solver is None else solver
    response = _solve_jit(
        params, n, state, contact, solver, jnp.asarray(rtol), jnp.asarray(atol),
        revolutions, keep, samples_per_revolution, max_steps, adjoint,
    )  # fmt: skip
    if found is not True:
        response = _without_equilibrium(response, found)
    tolerances = _concrete(rtol), _concrete(atol)
    if all(t is not None and t.ndim == 0 for t in tolerances):
        response = dataclasses.replace(response, solver=repr(solver), rtol=float(tolerances[0]),
                                       atol=float(tolerances[1]), max_steps=max_steps)  # fmt: skip
    ok = _concrete(response.success)
    if ok is not None and not np.all(ok):
        warnings.warn(
            f"rotorjax.simulate: the solve failed: {response.reason}", RuntimeWarning, stacklevel=2
        )
    return response
