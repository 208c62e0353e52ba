r"""Where the fits start: candidates, their screening, the distinct minima found.

**Global search** (`identify(search="global")`, the default). Candidates: the user's
guess, the equation-error estimate, and `starts` Halton points over declared `bounds`
(log-spaced for log-space fields), the nuisances of each from the contact-free equation
error given its parameters' values. Multiple shooting scores them all in one `vmap`
(`_screen_losses`): each window from the data, its state refined by one damped
Gauss-Newton step (4 forward tangents), the data misfit at the final stage's law; the
periodic fit scores each by its orbit's misfit after one Newton step. The `polish` best
distinct ones (`distinct_best`) are polished; the lowest converged loss wins and the
distinct minima found are reported (`Fit.minima`, `distinct_minima`).

**A widened search** (a periodic fit inconsistent with the noise): `WIDE_STARTS` times
the starts, and every contact stiffness (`Parameter.role`, `"kc"` or `"seal_1.kc"`) over
`WIDE_DECADES` decades either way of the guess and of the law's own equation-error
estimate (whatever the guess's magnitude, the law's units included).
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._model._contact import law_parameters
from .._model._interface import CONTACT_STIFFNESS, FRICTION
from ._estimate import equation_error_estimate
from ._unknowns import (
    NUISANCE,
    build_params,
    fitted_values,
    is_log,
    linear_scale,
    nuisance_values,
    project,
    role,
    scaled,
    unknown_labels,
)

# The global start's default bounds (`global_candidates`): a factor either way of the guess for
# a contact stiffness and for the other log-space fields; a friction coefficient within
# [MU_BOUNDS] (by `Parameter.role`, whatever the element's name); kxy, g within this many
# scales; the phase over the whole circle; the offset within this fraction of delta.
KC_FACTOR = 10.0
LOG_FACTOR = 3.0
MU_BOUNDS = (0.01, 1.0)
LINEAR_SPAN = 0.5
OFFSET_SPAN = 0.2
# Two polished minima are the same when their fitted values agree to this (relative; rad;
# delta for the offset).
DISTINCT = 1e-3
# A widened search (a fit inconsistent with the noise): this many times the starts, kc
# over WIDE_DECADES decades either way of the guess and of the equation-error estimate.
WIDE_STARTS = 4
WIDE_DECADES = 3.0


def _halton(count: int, dim: int) -> np.ndarray:
    """The first `count` points (after the origin) of the Halton sequence in [0, 1)^dim."""
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71]
    out = np.zeros((count, dim))
    for d in range(dim):
        base = primes[d % len(primes)]
        for i in range(count):
            f, k, v = 1.0, i + 1, 0.0
            while k > 0:
                f /= base
                v += f * (k % base)
                k //= base
            out[i, d] = v
    return out


def _box_bounds(fit, guess, bounds, phase0, offset0, law):
    """The global search's region in scaled unknowns: (low, high), each `(p,)`."""
    labels = unknown_labels(fit)
    delta = float(guess.clearance)
    low, high = np.zeros(len(labels)), np.zeros(len(labels))
    for i, name in enumerate(labels):
        key = "probe_offset" if name.startswith("probe_offset") else name
        if is_log(name, guess):
            g = float(law[name]) if name in law else float(guess.parameter(name))
            default = {CONTACT_STIFFNESS: (g / KC_FACTOR, g * KC_FACTOR), FRICTION: MU_BOUNDS}
            lo, hi = bounds.get(
                key, default.get(role(name, guess), (g / LOG_FACTOR, g * LOG_FACTOR))
            )
            low[i], high[i] = math.log(lo / g), math.log(hi / g)
        elif name == "imbalance_phase":
            lo, hi = bounds.get(key, (phase0 - math.pi, phase0 + math.pi))
            low[i], high[i] = lo - phase0, hi - phase0
        elif key == "probe_offset":
            o = offset0[0 if name.endswith("x") else 1]
            lo, hi = bounds.get(key, (o - OFFSET_SPAN * delta, o + OFFSET_SPAN * delta))
            low[i], high[i] = (lo - o) / delta, (hi - o) / delta
        else:
            g, scale = float(guess.parameter(name)), float(linear_scale(guess, name))
            lo, hi = bounds.get(key, (g - LINEAR_SPAN * scale, g + LINEAR_SPAN * scale))
            low[i], high[i] = (lo - g) / scale, (hi - g) / scale
    return low, high


def global_candidates(fit, guess, orbit, run, *, bounds, starts) -> np.ndarray:
    r"""The global search's candidate unknowns (scaled, the order of `unknown_labels`),
    shape `(candidates, p)`: the guess (zeros), the `Run`'s equation-error estimate when
    there is one, then `starts` Halton points over the bounds (log-spaced for log-space
    fields).

    The nuisances enter the equations of motion linearly but for the contact indicator, so
    for the guess and each Halton point of the model's parameters they are taken from the
    equation-error estimate given those fields (`equation_error_estimate` with only the
    nuisances fitted), not drawn; they are drawn only when no parameter of the model is fitted.

    Default bounds (by `Parameter.role`): a contact stiffness (`"kc"`, `"seal_1.kc"`) within
    a factor `KC_FACTOR` of the guess, a friction coefficient within `MU_BOUNDS`, other
    log-space fields a factor `LOG_FACTOR`, kxy and g `LINEAR_SPAN` scales, the phase
    the whole circle, the offset `OFFSET_SPAN` delta from the given one.
    """
    labels = unknown_labels(fit)
    estimate, phase0, offset0 = run.estimate, run.phase0, run.offset0
    low, high = _box_bounds(fit, guess, bounds, phase0, offset0, law_parameters(run.contact))
    rows = [np.zeros(len(labels))]
    if estimate:
        rows.append(scaled(estimate, fit, guess, phase0, offset0))
    rows += list(low + (high - low) * _halton(starts, len(labels)))
    rows = np.array(rows)
    nuisance = tuple(name for name in NUISANCE if name in fit)
    rotor = len(labels) - len(nuisance) - ("probe_offset" in fit)
    if nuisance and rotor:
        for k in [0, *range(2 if estimate else 1, len(rows))]:
            params = build_params(jnp.asarray(rows[k]), guess, fit)
            given = equation_error_estimate(
                orbit, params, nuisance, imbalance_phase=phase0, probe_offset=offset0
            )
            rows[k, rotor:] = scaled(given, fit, guess, phase0, offset0)[rotor:]
    return rows


def steady_candidates(fit, guess, orbit, run, wide: bool) -> np.ndarray:
    """The periodic fit's starts (scaled unknowns), as `global_candidates`; `wide`: every
    contact stiffness without given bounds over `WIDE_DECADES` decades either way of the
    guess and of the estimate, `WIDE_STARTS` times the Halton points."""
    p = len(unknown_labels(fit))
    estimate, bounds = run.estimate, run.bounds
    if run.search == "guess":
        return np.zeros((1, p))
    if run.search == "equation_error":
        return scaled(estimate, fit, guess, run.phase0, run.offset0)[None, :]
    span = 10.0**WIDE_DECADES
    for name in fit if wide else ():
        if role(name, guess) == CONTACT_STIFFNESS and name not in bounds:
            anchors = [float(guess.parameter(name))] + (
                [float(estimate[name])] if name in estimate else []
            )
            bounds = {**bounds, name: (min(anchors) / span, max(anchors) * span)}
    count = run.starts * (WIDE_STARTS if wide else 1)
    return global_candidates(fit, guess, orbit, run, bounds=bounds, starts=count)


def start_states(problem, z0, theta) -> np.ndarray:
    """Window states from the data, with the candidate's probe offset taken off."""
    p = theta.size
    _, offset = nuisance_values(jnp.asarray(theta), problem.fit, problem.phase0, problem.offset0)
    z = z0.copy()
    shift = np.asarray(offset) - np.asarray(problem.offset0)
    z[:, 0] -= shift[0]
    z[:, 2] -= shift[1]
    return np.concatenate([theta[:p], z.ravel()])


def _screen_loss(problem, x, contact):
    r"""One candidate's data misfit $\frac12\|r_{data}\|^2$ after one damped Gauss-Newton
    step on each window's own initial state (the parameters held).

    The window states start from the data, their velocities from local fits of noisy
    samples; integrated over a window, that velocity error alone gives a misfit that can
    hide the parameters' effect. One step on the 4 states of each window (a 4x4 system,
    forward-mode tangents) removes most of it, so the loss ranks the parameters, not the
    luck of the starting velocities.
    """
    p = len(unknown_labels(problem.fit))
    theta, z = x[:p], x[p:].reshape(-1, problem.state_size)

    def data_rows(z_j, taus, data, mask):
        ys, (_, ok) = problem.window(theta, z_j, taus, contact)
        _, offset = nuisance_values(theta, problem.fit, problem.phase0, problem.offset0)
        return ((problem.observed(ys) - (data - offset)) * mask[:, None]).ravel(), ok

    def refine(z_j, taus, data, mask):
        jac, (r, ok) = jax.jacfwd(
            lambda zz: (data_rows(zz, taus, data, mask)[0], data_rows(zz, taus, data, mask)),
            has_aux=True,
        )(z_j)
        a = jac.T @ jac
        step = -jnp.linalg.solve(a + 1e-6 * jnp.trace(a) * jnp.eye(z_j.size), jac.T @ r)
        r_new, ok_new = data_rows(z_j + step, taus, data, mask)
        good = ok & ok_new & jnp.all(jnp.isfinite(r_new))
        best = jnp.where(jnp.sum(r_new**2) < jnp.sum(r**2), jnp.sum(r_new**2), jnp.sum(r**2))
        return jnp.where(good, 0.5 * best, jnp.inf)

    losses = jax.vmap(refine)(z, problem.taus, problem.data, problem.mask)
    return jnp.sum(losses)


@eqx.filter_jit
def _screen_losses(problem, xs, contact):
    """`_screen_loss` of many candidates in one `vmap` (inf where a solve fails)."""
    losses = jax.vmap(_screen_loss, in_axes=(None, 0, None))(problem, xs, contact)
    return jnp.where(jnp.isfinite(losses), losses, jnp.inf)


def global_starts(ev, z0, candidates, contact, polish, box) -> tuple[list, np.ndarray]:
    """The `polish` best distinct candidates by `_screen_loss` (window states from the
    data, one Gauss-Newton step each), screened in one vmap at the final stage's law.
    Returns (starts x, screened losses)."""
    xs = np.stack([start_states(ev.problem, z0, c) for c in candidates])
    losses = np.asarray(_screen_losses(ev.problem, jnp.asarray(xs), contact))
    # With the tangents: one per state.
    ev.charge(ev.window_revs * len(candidates) * (1 + ev.problem.state_size + 1))
    # Every candidate failed: the guess is polished, to report the failure.
    chosen = distinct_best(candidates, losses, box, polish)
    return [xs[k] for k in chosen], losses


def distinct_best(candidates, losses, box, count) -> list[int]:
    """The indices of the `count` lowest finite losses among candidates that differ by 2 %
    of the search span (the lowest one when none is finite)."""
    span = np.where(np.isfinite(box), 2 * box, 2 * math.pi)
    chosen = []
    for k in np.argsort(losses, kind="stable"):
        if not np.isfinite(losses[k]):
            break
        if all(np.max(np.abs(candidates[k] - candidates[j]) / span) > 0.02 for j in chosen):
            chosen.append(int(k))
        if len(chosen) == count:
            break
    return chosen or [0]


def distinct_minima(runs, fit, guess, problem, n_data, contact, n_rows=None) -> tuple:
    """The distinct local minima of the polished runs, best first (`Fit.minima`)."""
    labels, delta = unknown_labels(fit), float(guess.clearance)
    scale = np.array(
        [
            1.0 if name == "imbalance_phase" else delta if name.startswith("probe_offset") else None
            for name in labels
        ],
        dtype=object,
    )
    found = []
    for run in sorted(runs, key=lambda run: run["loss"]):
        values = fitted_values(run["x"][: len(labels)], guess, fit, problem, contact)
        if "imbalance_phase" in fit:
            i = labels.index("imbalance_phase")
            values[i] = math.remainder(values[i], 2 * math.pi)

        def same(other, values=values):
            for v, w, sc in zip(values, other, scale):
                d = abs(math.remainder(v - w, 2 * math.pi)) if sc == 1.0 else abs(v - w)
                ref = sc if sc is not None else max(abs(v), abs(w), 1e-300)
                if d > DISTINCT * ref:
                    return False
            return True

        if any(same(f[0]) for f in found):
            continue
        found.append((values, run))
    out = []
    for values, run in found:
        entry = {}
        for name in fit:
            if name == "probe_offset":
                i = labels.index("probe_offset_x")
                entry[name] = (float(values[i]), float(values[i + 1]))
            else:
                entry[name] = float(values[labels.index(name)])
        r = run["r"]
        rms = (
            float(np.sqrt(np.sum(r[: n_rows or problem.data.size] ** 2) / n_data))
            if np.all(np.isfinite(r))
            else math.nan
        )
        entry.update(loss=run["loss"], rms=rms, converged=bool(run["converged"]))
        out.append(entry)
    return tuple(out)


def polished(end, ev, start) -> dict:
    """One polished start, as `distinct_minima` and the choice of the best read it: the
    optimiser's end (`Optimised` fields), its loss (inf where a solve failed), the
    evaluations that ran it and the start."""
    r = end.r
    loss = 0.5 * float(r @ r) if np.all(np.isfinite(r)) else math.inf
    return dict(end._asdict(), loss=loss, ev=ev, start=start)


def best_polished(runs: list[dict]) -> dict:
    """The converged run of lowest loss (the lowest loss when none converged)."""
    return min(runs, key=lambda run: (not run["converged"], run["loss"]))


def shooting_starts(screen, z0, contact, orbit, run, box) -> list[np.ndarray]:
    """The multiple-shooting fit's starts (scaled unknowns and window states, projected
    onto the box): the global search's best (`global_starts`, screened at the final law
    `contact`), the equation-error estimate, or the guess (`run.search`)."""
    problem = screen.problem
    fit, guess = problem.fit, problem.guess
    if run.search == "global":
        candidates = global_candidates(fit, guess, orbit, run, bounds=run.bounds, starts=run.starts)
        xs, _ = global_starts(screen, z0, candidates, contact, run.polish, box)
    elif run.search == "equation_error":
        xs = [start_states(problem, z0, scaled(run.estimate, fit, guess, run.phase0, run.offset0))]
    else:
        xs = [start_states(problem, z0, np.zeros(len(unknown_labels(fit))))]
    return [project(x, box) for x in xs]
