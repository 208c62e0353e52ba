r"""Identification of rotor parameters (contact stiffness, friction, ...) from a measured orbit.

The question answered: "my machine rubs; what are $k_c$ and $\mu$?" Given an `Orbit` (two
probes, keyphasor-aligned time) and the known rest of the rotor, find the parameters whose
simulated orbit matches the record, with standard errors.

**Multiple shooting.** The record is split into windows of a few revolutions. Each window is
integrated (Eqs. 12-13, all windows at once with `vmap`) from its own initial state, which
is a free variable: displacements start from the data, velocities (not measured) from a
local polynomial fit of the data. The residual vector holds the misfit at every sample,
$(u_{model} - u_{measured})/\delta$, and the mismatch at every join between windows (end
state of window $j$ minus start state of window $j+1$, over $\delta$, times a weight).
A single long trajectory would not do for chaotic data: its sensitivity to parameters
grows like $e^{\lambda t}$ with the largest Lyapunov exponent $\lambda > 0$, and so do its
gradients; within a window of a few revolutions the growth is modest.

**Derivatives.** Residuals are differentiated through diffrax and the smoothed contact law
(`SmoothContact`; the hard law's kink would make the Jacobian discontinuous). Each window
depends only on the parameters and its own initial state, so its Jacobian takes
`len(fit) + 4` forward-mode tangents (`diffrax.ForwardMode`), whatever the number of windows.
The hard law may still be the final stage (`contact=HardContact()`, `anneal=()` from a close
start): its forward-mode derivative exists away from grazing. On noise-free records it
removes the 0.001-0.01 % bias of `SmoothContact(0.002)` in kc, at two to five times the
iterations of the smoothed law from the same start (PS1 period 2, asymmetric set 2);
with probe noise that bias is far below the standard errors.

**Optimiser.** Levenberg-Marquardt on the residual vector by default (the structured
Jacobian is assembled densely; its normal equations are small). Any optax gradient
transformation can be passed instead; it then minimises $\frac12\|r\|^2$ with the same
gradients. Measured (`benchmarks/identify.py --cases asym1 --noise 0 --adam --no-de`,
noise-free period-5 case, same start and stages): Adam (learning rate 1e-2, up to 300
steps a stage) integrated 409,000 revolutions against Levenberg-Marquardt's 6,200 (57 s
against 6 s) and ended no more accurate (kc 0.0018 %, mu 0.0010 % against 0.0019 %,
0.0006 %). The smoothing width is
annealed toward the hard law over a few stages, each warm-started from the last: a wide
law lets the gradient see contacts that a trajectory narrowly misses.

**Start.** The fit starts kc and mu from a closed-form equation-error estimate: given the
measured displacements, Eqs. (12)-(13) are linear in $k_c$ and $\mu k_c$, and their weak
form (integrated against smooth bumps, so no acceleration is differentiated from the data)
is a small linear least-squares problem. On the strongly chaotic asymmetric set 2 at
$n = 2\bar\omega_n$ (Fig. 13, 40 revolutions at 64 samples) this is what makes the fit
work: started from kc off by a factor 2 and mu = 0.1, runs of windows settle in local
minima and kc comes out 12 % high (44,000 revolutions integrated, 86 s); from the
estimate (kc within 1 % at 64 samples a revolution) it converges to within 0.001 %
(5,500 revolutions). The estimate is biased when a contact episode spans only a sample
or two, so the annealing stages are kept.

**Uncertainty.** At the optimum, $\mathrm{cov} = s^2 (J^T J)^{-1}$ with
$s^2 = \|r_{data}\|^2/(N_{data} - N_{unknowns})$; the parameters' block of the full inverse
is taken, which marginalises over the window states.
"""

import dataclasses
import math
import time
from collections.abc import Sequence

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from ._contact import AbstractContact, SmoothContact
from ._custom_types import Array, BoolScalar, Float
from ._orbit import Orbit
from ._params import RotorParams
from ._solve import default_solver
from ._vector_field import VectorField

# Fields identified in log space (positive by the model's bounds); kxy can take any sign.
_LOG_FIELDS = ("m", "kxx", "kyy", "c", "e", "delta", "mu", "kc")
_LINEAR_FIELDS = ("kxy", "g")
# Relative loss decrease at which a stage before the final one stops.
STAGE_FTOL = 1e-3
# A window is reported as not fitted when its rms misfit exceeds both this many times the
# median window's and STUCK_FLOOR (in delta; 2.5x the largest bias of the final smoothed law,
# 3 w delta / 16 at w = 0.002, so a noise-free fit's contact windows are never flagged).
STUCK_FACTOR = 10.0
STUCK_FLOOR = 1e-3


class Fit(eqx.Module):
    """The result of `identify`.

    **Fields:**

    - `params`: the identified `RotorParams` (fitted fields replaced, the rest as guessed).
    - `start`: the `RotorParams` the optimiser started from (the guess, with kc and mu
      from the equation-error estimate when `identify(start="equation_error")`).
    - `fit`: names of the fitted fields.
    - `stderr`: standard error of each fitted field (its units), a dict name -> scalar;
      `inf` where the data do not determine it.
    - `covariance`: covariance of the fitted fields, in the order of `fit`.
    - `success`: whether the optimiser converged, every solve succeeded, the covariance is
      finite, and no window is fitted far worse than the rest (a local minimum, or a fault
      in the record). `message` says why not.
    - `loss_history`: $\\frac12\\|r\\|^2$ after each accepted step, over all stages;
      `value_history`: the fitted fields there (their units), shape `(steps, len(fit))`;
      `revolution_history`: the revolutions integrated until then.
    - `rms`: root-mean-square misfit of the fitted samples, in units of delta.
    - `t`: the fitted sample times (s); `measured`, `model`: $(x, y)$ (m) measured and
      simulated at `t`, shape `(samples, 2)`; `window_states`: the fitted initial state
      of each window, shape `(windows, 4)` ($u_x, u_x', u_y, u_y'$, primes $d/d\\tau$).
    - `widths`: the smoothing widths of the stages; `iterations`: optimiser steps taken;
      `simulated_revolutions`: revolutions integrated in all (Jacobian evaluations
      included, each carrying its tangents); `wall_time`: seconds, compilation included.
    """

    params: RotorParams
    start: RotorParams
    stderr: dict
    covariance: Float[Array, "p p"]
    success: BoolScalar
    loss_history: Float[Array, " steps"]
    value_history: Float[Array, "steps p"]
    revolution_history: Float[Array, " steps"]
    rms: float
    t: Float[Array, " samples"]
    measured: Float[Array, "samples 2"]
    model: Float[Array, "samples 2"]
    window_states: Float[Array, "windows 4"]
    fit: tuple[str, ...] = eqx.field(static=True)
    message: str = eqx.field(static=True)
    widths: tuple[float, ...] = eqx.field(static=True)
    iterations: int = eqx.field(static=True)
    simulated_revolutions: float = eqx.field(static=True)
    wall_time: float = eqx.field(static=True)

    def summary(self) -> str:
        """The fitted values with standard errors, one line each."""
        lines = []
        for name in self.fit:
            value = float(getattr(self.params, name))
            err = float(self.stderr[name])
            rel = abs(err / value) * 100 if value != 0 else math.inf
            lines.append(f"{name:>4} = {value:.6g} +/- {err:.2g}  ({rel:.2g} %)")
        started = ", ".join(f"{name} = {float(getattr(self.start, name)):.6g}" for name in self.fit)
        lines.append(f"started from {started}")
        lines.append(
            f"rms misfit {self.rms:.3g} delta, {self.iterations} iterations, "
            f"{self.simulated_revolutions:.0f} simulated revolutions, {self.wall_time:.1f} s; "
            f"{'converged' if bool(self.success) else 'NOT converged: ' + self.message}"
        )
        return "\n".join(lines)

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from ._io import to_xarray

        return to_xarray(self)


def _check_fit(fit, guess: RotorParams) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(",") if s.strip())
    fit = tuple(fit)
    allowed = _LOG_FIELDS + _LINEAR_FIELDS
    if not fit:
        raise ValueError("identify: fit must name at least one RotorParams field")
    for name in fit:
        if name not in allowed:
            raise ValueError(f"identify: fit names RotorParams fields {allowed}; got {name!r}")
        if name in _LOG_FIELDS and not float(getattr(guess, name)) > 0:
            raise ValueError(
                f"identify: the guess of {name} must be > 0 (it is fitted in log space), got "
                f"{float(getattr(guess, name))}"
            )
    if len(set(fit)) != len(fit):
        raise ValueError(f"identify: fit names a field twice: {fit}")
    return fit


def _linear_scale(guess: RotorParams, name: str) -> float:
    if name == "kxy":
        return float(jnp.sqrt(guess.kxx * guess.kyy))
    return 1.0  # g in m/s^2


def _build_params(theta, guess: RotorParams, fit: tuple[str, ...]) -> RotorParams:
    """Parameters from the scaled unknowns: log(value/guess), or (value-guess)/scale."""
    values = {}
    for i, name in enumerate(fit):
        g = getattr(guess, name)
        if name in _LOG_FIELDS:
            values[name] = g * jnp.exp(theta[i])
        else:
            values[name] = g + _linear_scale(guess, name) * theta[i]
    return dataclasses.replace(guess, **values)


def _initial_velocity(tau: np.ndarray, u: np.ndarray, index: int, half: int = 3) -> float:
    """du/dtau at a sample from a local cubic fit (robust to probe noise)."""
    lo, hi = max(0, index - half), min(u.size, index + half + 1)
    if hi - lo < 5:
        lo, hi = max(0, hi - 5), min(u.size, lo + 5)
    coef = np.polyfit(tau[lo:hi] - tau[index], u[lo:hi], 3)
    return float(coef[-2])


def _upsample(tau: np.ndarray, u: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """`factor` points per sampling interval by 4-point Lagrange (cubic) interpolation."""
    n = u.size
    s = (np.arange(factor) / factor)[None, :]
    k = np.arange(n - 1)[:, None]
    # One-sided stencils at the ends of the record.
    lo = np.clip(k - 1, 0, n - 4)
    s = s + (k - lo)
    stencil = [u[lo + j] for j in range(4)]
    weights = [
        -(s - 1) * (s - 2) * (s - 3) / 6,
        s * (s - 2) * (s - 3) / 2,
        -s * (s - 1) * (s - 3) / 2,
        s * (s - 1) * (s - 2) / 6,
    ]
    fine = sum(w * v for w, v in zip(weights, stencil))
    h = tau[1] - tau[0]
    t_fine = tau[:-1, None] + (np.arange(factor) / factor)[None, :] * h
    return np.append(t_fine.ravel(), tau[-1]), np.append(fine.ravel(), u[-1])


def _equation_error_estimate(
    orbit: Orbit, guess: RotorParams, fit: tuple[str, ...], half_width: int = 4, factor: int = 8
) -> dict:
    r"""Closed-form estimate of kc and mu from the equation error of Eqs. (12)-(13).

    Given the measured displacements, the equations of motion are linear in
    $a = k_c/(m n^2)$ and $b = \mu k_c/(m n^2)$ (Eqs. 8-9 with the hard law's $p$). The
    accelerations are not differentiated from the data: each equation is multiplied by a
    smooth bump $\psi$ of `half_width` samples (a test function vanishing with its
    derivative at its ends) and integrated, so that $\int\psi u'' = \int\psi'' u$ and
    $\int\psi u' = -\int\psi' u$ (the weak form). The integrals run on the record
    interpolated `factor` times finer (a contact episode spans only a few samples). One
    bump per sample whose support holds contact gives two rows of a linear least-squares
    problem in $(a, b)$; the rest of the rotor is taken from `guess`.

    **Returns:** `{"kc": ..., "mu": ...}` restricted to the fitted ones, or `{}` when the
    record holds no contact or the estimate is not physical ($k_c, \mu \le 0$).
    """
    wanted = [name for name in ("kc", "mu") if name in fit]
    if not wanted:
        return {}
    tau = np.asarray(orbit.tau)
    n = float(orbit.speed)
    names = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "g", "kc", "mu")
    m, kxx, kyy, kxy, c, e, delta, g, kc, mu = (float(getattr(guess, f)) for f in names)
    t_fine, x = _upsample(tau, np.asarray(orbit.x), factor)
    _, y = _upsample(tau, np.asarray(orbit.y), factor)
    r = np.hypot(x, y)
    phi = np.where(r > delta, (r - delta) / np.where(r > 0, r, 1.0), 0.0)
    mn2, damping = m * n * n, c / (m * n)
    points = half_width * factor
    s = np.arange(-points, points + 1) / points
    length = half_width * (tau[1] - tau[0])
    psi = (1 - s * s) ** 4
    dpsi = -8 * s * (1 - s * s) ** 3 / length
    ddpsi = (-8 * (1 - s * s) ** 3 + 48 * s * s * (1 - s * s) ** 2) / length**2
    h = (tau[1] - tau[0]) / factor
    w = np.full(s.size, h)
    w[0] = w[-1] = h / 2
    centres = np.arange(points, t_fine.size - points, factor)
    window = centres[:, None] + np.arange(-points, points + 1)[None, :]
    X, Y, T, P = x[window], y[window], t_fine[window], phi[window]
    touching = np.any(P > 0, axis=1)
    if not np.any(touching):
        return {}
    X, Y, T, P = X[touching], Y[touching], T[touching], P[touching]

    def weak(f):
        return np.sum(w * f, axis=1)

    known_x = weak((ddpsi - damping * dpsi) * X + psi * ((kxx * X + kxy * Y) / mn2 - e * np.cos(T)))
    known_y = weak(
        (ddpsi - damping * dpsi) * Y + psi * ((kxy * X + kyy * Y) / mn2 - e * np.sin(T) + g / n**2)
    )
    # Contact terms: a * (-phi u_x, -phi u_y) + b * (phi u_y, -phi u_x).
    a_col = np.concatenate([weak(-psi * P * X), weak(-psi * P * Y)])
    b_col = np.concatenate([weak(psi * P * Y), weak(-psi * P * X)])
    rhs = np.concatenate([known_x, known_y])
    if wanted == ["kc", "mu"]:
        (a, b), *_ = np.linalg.lstsq(np.stack([a_col, b_col], axis=1), rhs, rcond=None)
    elif wanted == ["kc"]:
        col = a_col + mu * b_col
        a = float(col @ rhs / (col @ col))
        b = mu * a
    else:
        a = kc / mn2
        b = float(b_col @ (rhs - a * a_col) / (b_col @ b_col))
    estimate = {"kc": a * mn2, "mu": b / a if a != 0 else math.nan}
    if not all(math.isfinite(v) and v > 0 for v in estimate.values()):
        return {}
    return {name: estimate[name] for name in wanted}


class _Problem(eqx.Module):
    """The multiple-shooting residual of one record; traced pieces are fields."""

    guess: RotorParams
    speed: Float[Array, ""]
    taus: Float[Array, "windows points"]
    data: Float[Array, "windows points 2"]
    mask: Float[Array, "windows points"]
    join_weight: Float[Array, ""]
    rtol: Float[Array, ""]
    atol: Float[Array, ""]
    fit: tuple[str, ...] = eqx.field(static=True)
    solver: diffrax.AbstractAdaptiveSolver = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)

    def window(self, theta, z, taus, contact):
        """One window from scaled initial state `z` (state / delta): states / delta."""
        params = _build_params(theta, self.guess, self.fit)
        delta = self.guess.delta
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(VectorField(params, contact, self.speed)),
            self.solver, taus[0], taus[-1], None, z * delta,
            saveat=diffrax.SaveAt(ts=taus),
            stepsize_controller=diffrax.PIDController(rtol=self.rtol, atol=self.atol),
            adjoint=diffrax.ForwardMode(), max_steps=self.max_steps, throw=False,
        )  # fmt: skip
        ok = sol.result == diffrax.RESULTS.successful
        return sol.ys / delta, (sol.ys, ok, sol.stats["num_steps"])

    def residual_parts(self, ys, z):
        """Data rows (windows, points, 2) and join rows (windows - 1, 4) from window states."""
        data = (ys[..., ::2] - self.data) * self.mask[..., None]
        joins = (ys[:-1, -1, :] - z[1:]) * self.join_weight
        return data, joins

    def residual(self, x, contact):
        p = len(self.fit)
        theta, z = x[:p], x[p:].reshape(-1, 4)
        ys, (_, ok, steps) = jax.vmap(self.window, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        data, joins = self.residual_parts(ys, z)
        r = jnp.concatenate([data.ravel(), joins.ravel()])
        return jnp.where(jnp.all(ok), r, jnp.nan), jnp.all(ok), steps

    def residual_and_jacobian(self, x, contact):
        p = len(self.fit)
        theta, z = x[:p], x[p:].reshape(-1, 4)
        jac = jax.jacfwd(self.window, argnums=(0, 1), has_aux=True)
        (j_theta, j_z), (states, ok, steps) = jax.vmap(jac, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        ys = states / self.guess.delta
        data, joins = self.residual_parts(ys, z)
        r = jnp.concatenate([data.ravel(), joins.ravel()])
        w = self.windows
        eye = jnp.eye(w)
        # Data rows: a window's samples see theta and their own window's state only.
        jd_theta = j_theta[..., ::2, :] * self.mask[..., None, None]
        jd_z = j_z[..., ::2, :] * self.mask[..., None, None]
        rows = jd_theta.shape[1] * 2
        jd = jnp.concatenate(
            [
                jd_theta.reshape(w * rows, p),
                jnp.einsum("jrk,jl->jrlk", jd_z.reshape(w, rows, 4), eye).reshape(
                    w * rows, w * 4
                ),
            ],
            axis=1,
        )
        # Join rows: end of window j (theta, z_j) minus start of window j + 1.
        je_theta = j_theta[:-1, -1] * self.join_weight
        je_z = j_z[:-1, -1] * self.join_weight
        shift = jnp.eye(w)[:-1]
        blocks = jnp.einsum("jab,jl->jalb", je_z, shift) - self.join_weight * jnp.einsum(
            "ab,jl->jalb", jnp.eye(4), jnp.eye(w, k=1)[:-1]
        )
        jj = jnp.concatenate(
            [je_theta.reshape(-1, p), blocks.reshape((w - 1) * 4, w * 4)], axis=1
        )
        jacobian = jnp.concatenate([jd, jj], axis=0)
        ok = jnp.all(ok) & jnp.all(jnp.isfinite(jacobian))
        return jnp.where(ok, r, jnp.nan), jacobian, ok, steps

    @property
    def windows(self) -> int:
        return self.taus.shape[0]


@eqx.filter_jit
def _residual(problem, x, contact):
    return problem.residual(x, contact)


@eqx.filter_jit
def _residual_and_jacobian(problem, x, contact):
    return problem.residual_and_jacobian(x, contact)


def _levenberg_marquardt(evaluate, evaluate_jacobian, x, max_iterations, ftol, record, frozen=0):
    """Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update.

    Returns (x, r, J, converged, message, iterations).
    """
    r, jac, ok = evaluate_jacobian(x)
    if not ok:
        return x, r, jac, False, "the solve failed at the starting point", 0
    if frozen:
        evaluate_jacobian = _freeze(evaluate_jacobian, frozen)
        jac = jac.copy()
        jac[:, :frozen] = 0.0
    loss = 0.5 * float(r @ r)
    record(x, loss)
    lam, nu = 1e-3, 2.0
    for iteration in range(1, max_iterations + 1):
        a = jac.T @ jac
        g = jac.T @ r
        d = np.maximum(np.diag(a), 1e-12 * max(np.max(np.diag(a)), 1e-300))
        try:
            step = -np.linalg.solve(a + lam * np.diag(d), g)
        except np.linalg.LinAlgError:
            lam *= nu
            nu *= 2.0
            continue
        predicted = -(g @ step + 0.5 * step @ a @ step)
        r_new, ok_new = evaluate(x + step)
        loss_new = 0.5 * float(r_new @ r_new) if ok_new else math.inf
        rho = (loss - loss_new) / predicted if predicted > 0 else -1.0
        if ok_new and np.isfinite(loss_new) and rho > 1e-4:
            x = x + step
            small = loss - loss_new <= ftol * loss
            loss = loss_new
            record(x, loss)
            r, jac, ok = evaluate_jacobian(x)
            if not ok:
                return x, r, jac, False, "the solve failed during the fit", iteration
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if small:
                return x, r, jac, True, "converged", iteration
        else:
            lam *= nu
            nu *= 2.0
            if lam > 1e12:
                return x, r, jac, True, "converged (no further decrease possible)", iteration
    return x, r, jac, False, f"no convergence in {max_iterations} iterations", max_iterations


def _reseed(x, r, p, windows, n_data, join_weight, factor=3.0):
    """Restart windows stuck in a local minimum from their predecessor's end state.

    A window whose misfit is `factor` times the median window's has usually missed or
    gained a contact event that the smoothed law gives no gradient to undo. When its
    predecessor fits, that predecessor's end state (recovered from the join residual) is a
    start on the measured trajectory.

    Returns (x, whether any window was restarted).
    """
    misfit = np.sqrt(np.mean(r[:n_data].reshape(windows, -1) ** 2, axis=1))
    stuck = misfit > factor * np.median(misfit)
    z = x[p:].reshape(windows, 4).copy()
    ends = r[n_data:].reshape(windows - 1, 4) / join_weight + z[1:]
    reseeded = False
    for j in range(1, windows):
        if stuck[j] and not stuck[j - 1]:
            z[j] = ends[j - 1]
            reseeded = True
    return np.concatenate([x[:p], z.ravel()]), reseeded


def _freeze(evaluate_jacobian, frozen):
    def frozen_jacobian(x):
        r, jac, ok = evaluate_jacobian(x)
        jac = jac.copy()
        jac[:, :frozen] = 0.0
        return r, jac, ok

    return frozen_jacobian


def _optax_descent(optimizer, evaluate_jacobian, x, max_iterations, ftol, record):
    """Minimise 0.5 |r|^2 with an optax transformation, gradients J^T r."""
    state = optimizer.init(jnp.asarray(x))
    r, jac, ok = evaluate_jacobian(x)
    best = (0.5 * float(r @ r), x, r, jac)
    if not ok:
        return x, r, jac, False, "the solve failed at the starting point", 0
    record(x, best[0])
    previous = best[0]
    for iteration in range(1, max_iterations + 1):
        grad = jnp.asarray(jac.T @ r)
        updates, state = optimizer.update(grad, state, jnp.asarray(x))
        x = np.asarray(optax.apply_updates(jnp.asarray(x), updates))
        r, jac, ok = evaluate_jacobian(x)
        if not ok:
            return (*best[1:], False, "the solve failed during the fit", iteration)
        loss = 0.5 * float(r @ r)
        record(x, loss)
        if loss < best[0]:
            best = (loss, x, r, jac)
        if abs(previous - loss) <= ftol * previous and loss <= best[0]:
            return (*best[1:], True, "converged", iteration)
        previous = loss
    return (*best[1:], False, f"no convergence in {max_iterations} iterations", max_iterations)


def _shooting_problem(orbit, guess, fit, window_revolutions, join_weight, rtol, atol, solver):
    """The multiple-shooting problem of a record: windows, data, starting window states.

    Returns (problem, z0, index, mask, window_revs): the `_Problem`, the starting scaled
    states (windows, 4), the sample index of each window point, the data mask, and the
    revolutions one residual evaluation integrates.
    """
    # Windows of a whole number of samples, sharing their end samples.
    tau = np.asarray(orbit.tau)
    x_meas, y_meas = np.asarray(orbit.x), np.asarray(orbit.y)
    delta = float(guess.delta)
    per_window = max(2, int(round(window_revolutions * orbit.samples_per_revolution)))
    windows = (tau.size - 1) // per_window
    if windows < 2:
        raise ValueError(
            f"identify: the record ({orbit.revolutions:.3g} revolutions) must hold at least "
            f"two windows of window_revolutions={window_revolutions}"
        )
    index = per_window * np.arange(windows)[:, None] + np.arange(per_window + 1)[None, :]
    mask = np.ones(index.shape)
    mask[:-1, -1] = 0.0  # the shared end sample belongs to the next window
    data = np.stack([x_meas[index], y_meas[index]], axis=-1) / delta
    z0 = np.zeros((windows, 4))
    for j in range(windows):
        k = index[j, 0]
        z0[j] = [
            x_meas[k],
            _initial_velocity(tau, x_meas, k),
            y_meas[k],
            _initial_velocity(tau, y_meas, k),
        ]
    z0 /= delta
    steps_per_rev = 4000
    problem = _Problem(
        guess=guess, speed=orbit.speed, taus=jnp.asarray(tau[index]), data=jnp.asarray(data),
        mask=jnp.asarray(mask), join_weight=jnp.asarray(float(join_weight)),
        rtol=jnp.asarray(float(rtol)), atol=jnp.asarray(float(atol)), fit=fit,
        solver=default_solver() if solver is None else solver,
        max_steps=int(steps_per_rev * math.ceil(window_revolutions)),
    )  # fmt: skip
    window_revs = windows * per_window / orbit.samples_per_revolution
    return problem, z0, index, mask, window_revs


def identify(
    orbit: Orbit,
    guess: RotorParams,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    contact: AbstractContact = SmoothContact(width=0.002),
    anneal: Sequence[float] = (0.05, 0.01),
    window_revolutions: float = 0.5,
    join_weight: float = 10.0,
    start: str = "equation_error",
    optimizer: optax.GradientTransformation | None = None,
    max_iterations: int = 100,
    reseeds: int = 3,
    ftol: float = 1e-8,
    rtol: float = 1e-8,
    atol: float = 1e-13,
    solver: diffrax.AbstractAdaptiveSolver | None = None,
) -> Fit:
    r"""Identify rotor parameters from a measured orbit by multiple shooting.

    Minimises the misfit between the measured probe signals and Eqs. (12)-(13) integrated
    over windows of `window_revolutions` revolutions, each from a free initial state, plus
    the state mismatch at the windows' joins (see the module docstring).

    **Arguments:**

    - `orbit`: the measured `Orbit` (keyphasor-aligned time; its speed is the shaft's).
    - `guess`: `RotorParams` holding the known values and the starting guess of the fitted
      ones (> 0 for all but `kxy` and `g`, which are fitted in log space).
    - `fit`: names of the `RotorParams` fields to fit, e.g. `("kc", "mu")` (default),
      `("kc", "mu", "c")`, or a comma-separated string.
    - `contact`: the smoothed contact law of the final stage (a small `SmoothContact`
      width approaches the hard law of the paper).
    - `anneal`: smoothing widths (relative to delta) of the stages before the final one;
      those not wider than `contact`'s width are skipped. `()` fits at `contact` only.
      The wide stages matter even from the equation-error start: at coarse sampling
      (a contact episode of one or two samples) that estimate can be 20 % off, and the
      final law alone then settles in a local minimum.
    - `window_revolutions`: revolutions per shooting window (a few; shorter for strongly
      chaotic records).
    - `join_weight`: weight of the join mismatch relative to one sample's misfit.
    - `start`: `"equation_error"` (default) starts kc and mu (those fitted) from the
      closed-form equation-error estimate of the record (weak form of Eqs. 12-13, linear
      in kc and kc mu), falling back to `guess` where the record gives none;
      `"guess"` starts every fitted field from `guess`.
    - `optimizer`: None for Levenberg-Marquardt on the residuals; or an optax
      transformation (e.g. `optax.adam(1e-2)`) run on $\frac12\|r\|^2$.
    - `max_iterations`: optimiser steps per stage; `ftol`: relative decrease of the loss
      below which the final stage has converged (the earlier ones stop at
      `max(ftol, 1e-3)`).
    - `rtol`, `atol`: integrator tolerances (atol in metres); `solver`: diffrax solver,
      default Tsit5.

    **Returns:** a `Fit`.
    """
    start_time = time.perf_counter()
    if not isinstance(orbit, Orbit):
        raise TypeError(f"identify: orbit must be a rotorjax.Orbit, got {type(orbit).__name__}")
    if not isinstance(guess, RotorParams):
        raise TypeError(f"identify: guess must be RotorParams, got {type(guess).__name__}")
    fit = _check_fit(fit, guess)
    if not (math.isfinite(window_revolutions) and window_revolutions > 0):
        raise ValueError(
            f"identify: window_revolutions must be > 0, got {window_revolutions}"
        )
    if not (math.isfinite(join_weight) and join_weight > 0):
        raise ValueError(f"identify: join_weight must be > 0, got {join_weight}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) or max_iterations < 1:
        raise ValueError(f"identify: max_iterations must be an integer >= 1, got {max_iterations}")
    if start not in ("equation_error", "guess"):
        raise ValueError(f"identify: start must be 'equation_error' or 'guess', got {start!r}")
    final_width = getattr(contact, "width", None)
    widths = [float(w) for w in anneal if final_width is None or float(w) > float(final_width)]
    for w in widths:
        if not 0.0 < w < 1.0:
            raise ValueError(f"identify: anneal widths must be in (0, 1), got {w}")
    stages = [SmoothContact(width=jnp.asarray(w)) for w in widths]
    if isinstance(contact, SmoothContact):
        stages.append(SmoothContact(width=jnp.asarray(float(contact.width))))
        widths.append(float(contact.width))
    else:
        stages.append(contact)
        widths.append(0.0)

    if start == "equation_error":
        # The unknowns are scaled by the start (log(value / start)), so it takes the
        # guess's place; the fields not fitted are the guess's either way.
        guess = dataclasses.replace(guess, **_equation_error_estimate(orbit, guess, fit))
    problem, z0, index, mask, window_revs = _shooting_problem(
        orbit, guess, fit, window_revolutions, join_weight, rtol, atol, solver
    )
    tau = np.asarray(orbit.tau)
    x_meas, y_meas = np.asarray(orbit.x), np.asarray(orbit.y)
    delta = float(guess.delta)
    windows = index.shape[0]
    data = np.asarray(problem.data)
    tangents = len(fit) + 4
    revolutions = [0.0]

    def evaluate(x):
        r, ok, _ = _residual(problem, jnp.asarray(x), contact_now[0])
        revolutions[0] += window_revs
        return np.asarray(r), bool(ok)

    def evaluate_jacobian(x):
        r, jac, ok, _ = _residual_and_jacobian(problem, jnp.asarray(x), contact_now[0])
        revolutions[0] += window_revs * (1 + tangents)
        return np.asarray(r), np.asarray(jac), bool(ok)

    x = np.concatenate([np.zeros(len(fit)), z0.ravel()])
    history: list[float] = []
    value_history: list[np.ndarray] = []
    revolution_history: list[float] = []

    def record(x, loss):
        history.append(loss)
        theta = _build_params(jnp.asarray(x[: len(fit)]), guess, fit)
        value_history.append(np.array([float(getattr(theta, name)) for name in fit]))
        revolution_history.append(revolutions[0])
    iterations = 0
    contact_now = [stages[0]]
    converged, message, r, jac = False, "", None, None
    for number, stage in enumerate(stages):
        contact_now[0] = stage
        # A wide stage only has to bring the fit into the final law's basin.
        tol = ftol if number == len(stages) - 1 else max(ftol, STAGE_FTOL)
        for _ in range(reseeds + 1):
            if optimizer is None:
                out = _levenberg_marquardt(
                    evaluate, evaluate_jacobian, x, max_iterations, tol, record
                )
            else:
                out = _optax_descent(
                    optimizer, evaluate_jacobian, x, max_iterations, tol, record
                )
            x, r, jac, converged, message, its = out
            iterations += its
            if not np.all(np.isfinite(r)):
                break
            x, reseeded = _reseed(x, r, len(fit), windows, data.size, float(join_weight))
            if not reseeded:
                break
        if not np.all(np.isfinite(r)):
            break

    p = len(fit)
    params = _build_params(jnp.asarray(x[:p]), guess, fit)
    n_data = int(mask.sum()) * 2
    finite = np.all(np.isfinite(r)) and np.all(np.isfinite(jac))
    if finite:
        r_data = r[: data.size]
        dof = max(n_data - x.size, 1)
        s2 = float(r_data @ r_data) / dof
        a = jac.T @ jac
        try:
            cov_all = s2 * np.linalg.inv(a)
            cov_theta = cov_all[:p, :p]
        except np.linalg.LinAlgError:
            cov_theta = np.full((p, p), np.inf)
        rms = float(np.sqrt(r_data @ r_data / n_data))
    else:
        cov_theta = np.full((p, p), np.nan)
        rms = math.nan
    # Chain rule from the scaled unknowns to the fields: d value / d theta.
    scale = np.array(
        [
            float(getattr(params, name)) if name in _LOG_FIELDS else _linear_scale(guess, name)
            for name in fit
        ]
    )
    covariance = cov_theta * scale[:, None] * scale[None, :]
    variances = np.diag(covariance)
    stderr = {
        name: jnp.asarray(math.sqrt(v) if np.isfinite(v) and v >= 0 else math.inf)
        for name, v in zip(fit, variances)
    }
    cov_ok = bool(np.all(np.isfinite(covariance)) and np.all(variances >= 0))
    success = bool(converged and finite and cov_ok)
    if converged and finite and not cov_ok:
        message = "the covariance is singular: the data do not determine every fitted field"
    if success:
        # A converged optimiser can still sit in a local minimum where some windows missed
        # (or gained) a contact event: their misfit stands far above the rest.
        window_rms = np.sqrt(np.mean(r_data.reshape(windows, -1) ** 2, axis=1))
        bad = window_rms > max(STUCK_FACTOR * float(np.median(window_rms)), STUCK_FLOOR)
        if np.any(bad):
            success = False
            message = (
                f"{int(bad.sum())} of {windows} windows are not fitted (rms misfit up to "
                f"{window_rms.max():.2g} delta against a median of {np.median(window_rms):.2g}): "
                "a local minimum or a fault in the record there (windows "
                f"{np.flatnonzero(bad)[:8].tolist()}); try start='equation_error', more "
                "reseeds, or check the data"
            )
    model = np.full((index.shape[0], index.shape[1], 2), np.nan)
    if finite:
        ys, _, _ = jax.vmap(problem.window, in_axes=(None, 0, 0, None))(
            jnp.asarray(x[:p]), jnp.asarray(x[p:].reshape(-1, 4)), problem.taus, contact_now[0]
        )[1]
        model = np.asarray(ys)[..., ::2]
    keep = mask.astype(bool)
    return Fit(
        params=params,
        start=guess,
        stderr=stderr,
        covariance=jnp.asarray(covariance),
        success=jnp.asarray(success),
        loss_history=jnp.asarray(history),
        value_history=jnp.asarray(np.array(value_history).reshape(-1, len(fit))),
        revolution_history=jnp.asarray(revolution_history),
        rms=rms,
        t=jnp.asarray(tau[index][keep] / float(orbit.speed)),
        measured=jnp.asarray(np.stack([x_meas[index][keep], y_meas[index][keep]], axis=-1)),
        model=jnp.asarray(model[keep]),
        window_states=jnp.asarray(x[p:].reshape(-1, 4) * delta),
        fit=fit,
        message=message,
        widths=tuple(widths),
        iterations=iterations,
        simulated_revolutions=revolutions[0],
        wall_time=time.perf_counter() - start_time,
    )
