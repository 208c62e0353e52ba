r"""The optimisers of `identify`: Levenberg-Marquardt, an optax loop, and the stages.

Levenberg-Marquardt on the residual vector by default (the structured Jacobian is
assembled densely; its normal equations are small). Any optax gradient transformation
can be passed instead; it then minimises $\frac12\|r\|^2$ with the same gradients; on the
same start and stages it needs far more simulated revolutions for no better accuracy
(`benchmarks/identify.py --adam` measures both).

Both work on an evaluations object (`ShootingEvaluations`, `SteadyEvaluations`): its
`residual(x)`, `residual_and_jacobian(x)`, `record(x, loss)` for an accepted step, and
`failure`, the reason a failed solve is reported with.
"""

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ._shooting import SOLVE_FAILED, ShootingEvaluations, reseed
from ._unknowns import project

# Relative loss decrease at which a stage before the final one stops.
STAGE_FTOL = 1e-3


class Optimised(NamedTuple):
    """An optimiser's end: the unknowns, the residuals and Jacobian there, whether it
    converged, why it stopped, and the iterations taken."""

    x: np.ndarray
    r: np.ndarray
    jac: np.ndarray
    converged: bool
    message: str
    iterations: int


def levenberg_marquardt(ev, x, box, max_iterations, ftol) -> Optimised:
    """Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update,
    steps projected onto the search box.

    Returns an `Optimised`.
    """
    r, jac, ok = ev.residual_and_jacobian(x)
    if not ok:
        return Optimised(x, r, jac, False, ev.failure + " at the starting point", 0)
    loss = 0.5 * float(r @ r)
    ev.record(x, loss)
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
        inside = project(x + step, box)
        if np.any(inside[: box.size] != (x + step)[: box.size]):  # else keep the step exact
            step = inside - x
        predicted = -(g @ step + 0.5 * step @ a @ step)
        r_new, ok_new = ev.residual(x + step)
        loss_new = 0.5 * float(r_new @ r_new) if ok_new else math.inf
        rho = (loss - loss_new) / predicted if predicted > 0 else -1.0
        if ok_new and np.isfinite(loss_new) and rho > 1e-4:
            x = x + step
            small = loss - loss_new <= ftol * loss
            loss = loss_new
            ev.record(x, loss)
            r, jac, ok = ev.residual_and_jacobian(x)
            if not ok:
                return Optimised(
                    x,
                    r,
                    jac,
                    False,
                    ev.failure + " during the fit",
                    iteration,
                )
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if small:
                return Optimised(x, r, jac, True, "converged", iteration)
        else:
            lam *= nu
            nu *= 2.0
            if lam > 1e12:
                return Optimised(
                    x, r, jac, True, "converged (no further decrease possible)", iteration
                )
    return Optimised(
        x, r, jac, False, f"no convergence in {max_iterations} iterations", max_iterations
    )


def optax_descent(optimizer, ev: ShootingEvaluations, x, box, max_iterations, ftol) -> Optimised:
    """Minimise 0.5 |r|^2 with an optax transformation (gradients J^T r), iterates
    projected onto the search box. Returns what `levenberg_marquardt` does."""
    state = optimizer.init(jnp.asarray(x))
    r, jac, ok = ev.residual_and_jacobian(x)
    best = (0.5 * float(r @ r), x, r, jac)
    if not ok:
        return Optimised(x, r, jac, False, SOLVE_FAILED + " at the starting point", 0)
    ev.record(x, best[0])
    previous = best[0]
    update = _optax_update(optimizer, ev)
    for iteration in range(1, max_iterations + 1):
        grad = jnp.asarray(jac.T @ r)
        updates, state = update(grad, state, jnp.asarray(x), jnp.asarray(0.5 * float(r @ r)))
        x = project(np.asarray(optax.apply_updates(jnp.asarray(x), updates)), box)
        r, jac, ok = ev.residual_and_jacobian(x)
        if not ok:
            return Optimised(*best[1:], False, SOLVE_FAILED + " during the fit", iteration)
        loss = 0.5 * float(r @ r)
        ev.record(x, loss)
        if loss < best[0]:
            best = (loss, x, r, jac)
        if abs(previous - loss) <= ftol * previous and loss <= best[0]:
            return Optimised(*best[1:], True, "converged", iteration)
        previous = loss
    return Optimised(
        *best[1:], False, f"no convergence in {max_iterations} iterations", max_iterations
    )


def _optax_update(optimizer, ev: ShootingEvaluations):
    """`optimizer.update` as (grad, state, x, loss) -> (updates, state).

    Transformations that take extra arguments (`optax.lbfgs` and its zoom line search:
    `value`, `grad`, `value_fn`) get them, the loss function being the same multiple-
    shooting $\\frac12\\|r\\|^2$ at the stage's law, jitted once per stage; the line
    search's evaluations are counted in the simulated revolutions."""
    if not isinstance(optimizer, optax.GradientTransformationExtraArgs):
        return lambda grad, state, x, loss: optimizer.update(grad, state, x)
    problem, contact = ev.problem, ev.contact

    # Reverse mode through the line search's value_and_grad: the gradient J^T r from the
    # forward-mode Jacobian (the windows are integrated with diffrax.ForwardMode).
    @jax.custom_vjp
    def value_fn(x):
        r, _ = problem.residual(x, contact)
        return 0.5 * jnp.sum(r**2)

    def value_fwd(x):
        r, jac, _ = problem.residual_and_jacobian(x, contact)
        return 0.5 * jnp.sum(r**2), jac.T @ r

    value_fn.defvjp(value_fwd, lambda gradient, g: (g * gradient,))

    @jax.jit
    def step(grad, state, x, loss):
        return optimizer.update(grad, state, x, value=loss, grad=grad, value_fn=value_fn)

    def update(grad, state, x, loss):
        updates, state = step(grad, state, x, loss)
        try:
            steps = int(optax.tree_utils.tree_get(state, "num_linesearch_steps"))
        except (KeyError, ValueError, TypeError):
            steps = 0
        # Each line-search step evaluates the loss and its gradient (forward tangents).
        ev.charge(ev.window_revs * ev.tangents * steps)
        return updates, state

    return update


def _fit_stage(ev, x, run, box, ftol) -> Optimised:
    """One stage at `ev.contact`: optimise (`run.optimizer`, `run.max_iterations`), and
    restart windows stuck in a local minimum (`reseed`) up to `run.reseeds` times."""
    p = box.size
    problem = ev.problem
    windows, n_rows = problem.windows, problem.data.size
    iterations = 0
    for _ in range(run.reseeds + 1):
        if run.optimizer is None:
            out = levenberg_marquardt(ev, x, box, run.max_iterations, ftol)
        else:
            out = optax_descent(run.optimizer, ev, x, box, run.max_iterations, ftol)
        x, r, jac, converged, message, its = out
        iterations += its
        if not np.all(np.isfinite(r)):
            break
        unanchored = r[: n_rows + (windows - 1) * problem.state_size]  # data and join rows
        x, reseeded = reseed(x, unanchored, p, windows, n_rows, float(problem.join_weight))
        if not reseeded:
            break
    return Optimised(x, r, jac, converged, message, iterations)


def polish_stages(ev: ShootingEvaluations, x, stages, run, box):
    """The stages from one start, each optimised from the last's end (`_fit_stage`),
    each at its own law (`ev.at`). Returns (the `Optimised` end, the last stage's
    evaluations)."""
    iterations = 0
    for number, stage in enumerate(stages):
        ev = ev.at(stage, f"stage {number + 1}/{len(stages)}")
        # A wide stage only has to bring the fit into the final law's basin.
        tol = run.ftol if number == len(stages) - 1 else max(run.ftol, STAGE_FTOL)
        x, r, jac, converged, message, its = _fit_stage(ev, x, run, box, tol)
        iterations += its
        if not np.all(np.isfinite(r)):
            break
    return Optimised(x, r, jac, converged, message, iterations), ev
