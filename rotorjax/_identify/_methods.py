r"""The two methods of `identify`, each from its starts to an `Outcome`, and the choice
between them.

**Periodic** (`fit_periodic`, `_steady`): the candidates screened by the periodic
orbit's misfit (Newton from the record's state), the `polish` best distinct ones
polished by Levenberg-Marquardt through the fixed point, profile-likelihood intervals
traced at the best when asked (`Outcome.trace`).

**Multiple shooting** (`fit_shooting`, `_shooting`): the candidate starts screened in one
vmap, each of the best few polished through the annealing stages (`polish_stages`), the
covariance at the best optimum.

**The choice** (`choose`, under `method="auto"` with both fits): the one whose parameters
give the lower misfit over the whole record, the shooting fit's evaluated by the periodic
orbit, no window state free. The steady-state fit under `"auto"` is this module's
time-domain one: the frequency-domain fit (`_harmonic`, `method="harmonic_balance"`) is
run only when named, since on the benchmark's periodic records it was not faster at equal
accuracy (docs/identification.md, "In the frequency domain").
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._model._contact import AbstractContact, SmoothContact
from ._optimise import Optimised, levenberg_marquardt, polish_stages
from ._profiles import trace_profiles
from ._run import Outcome, Run
from ._shooting import ShootingEvaluations, Tally, annealing_stages, shooting_problem
from ._starts import (
    best_polished,
    distinct_best,
    distinct_minima,
    polished,
    shooting_starts,
    steady_candidates,
)
from ._steady import SteadyEvaluations, SteadySetup, steady_problem
from ._unknowns import (
    build_contact,
    build_params,
    fitted_values,
    nuisance_values,
    project,
    search_box,
    unknown_labels,
)
from ._verdict import fit_covariance

# The steady-state screen's relative tolerance (candidates are ranked, not fitted).
SCREEN_RTOL = 1e-6


def hard_law(contact: AbstractContact) -> AbstractContact:
    """The hard law of `contact` (the law a `SmoothContact` wraps)."""
    return contact.law if isinstance(contact, SmoothContact) else contact


def _rewrap(contact: AbstractContact, law: AbstractContact) -> AbstractContact:
    """`contact` with its hard law replaced by `law` (the fitted one): the same structure as
    the argument the user passed."""
    if isinstance(contact, SmoothContact):
        return SmoothContact(contact.width, law)
    return law


def steady_setup(orbit, guess, fit, period, run):
    """The periodic method's problem of a record (`steady_problem`) with `run`'s settings
    and the hard law of its contact."""
    return steady_problem(
        orbit,
        guess,
        fit,
        period,
        rtol=run.rtol,
        atol=run.atol,
        solver=run.solver,
        max_steps=run.max_steps,
        phase0=run.phase0,
        offset0=run.offset0,
        contact=hard_law(run.contact),
    )


def fit_periodic(orbit, guess, fit, period: int, run: Run, wide: bool = False) -> Outcome:
    """The periodic fit (module docstring); `wide`: the widened search
    (`steady_candidates`)."""
    setup = steady_setup(orbit, guess, fit, period, run)
    law = hard_law(run.contact)
    box = search_box(fit, guess, run.estimate)
    candidates = steady_candidates(fit, guess, orbit, run, wide)
    candidates = np.array([project(c, box) for c in candidates])
    chosen, revolutions = screen_periodic(setup, law, candidates, box, run.polish)
    runs = []
    for k in chosen:
        label = f"periodic fit, start {len(runs) + 1}/{len(chosen)}"
        ev = SteadyEvaluations(
            setup.problem,
            setup.index,
            setup.data,
            law,
            setup.z0,
            candidates[k],
            progress=(run.bar, label),
        )
        end = levenberg_marquardt(ev, candidates[k], box, run.max_iterations, run.ftol)
        runs.append(polished(end, ev, candidates[k]))
    revolutions += sum(r["ev"].revolutions for r in runs)
    return steady_outcome(
        orbit,
        setup,
        box,
        runs,
        revolutions,
        run,
        method="periodic",
        state=lambda ev: ev.z,  # the fixed point at the last accepted point, the optimum
        unstable=lambda ev: monodromy_unstable(ev.monodromy),
    )


def screen_periodic(setup: SteadySetup, law, candidates, box, count):
    """The `count` best distinct candidates by their periodic orbit's misfit after one
    Newton step, at a looser tolerance (ranking needs no tight solve). Returns (their
    indices, the revolutions integrated)."""
    problem = setup.problem
    # The same kernel at a looser tolerance (traced, so nothing is compiled again).
    rough = eqx.tree_at(lambda q: q.rtol, problem, jnp.maximum(problem.rtol, SCREEN_RTOL))
    screened, revolutions = [], 0.0
    for c in candidates:
        ev = SteadyEvaluations(rough, setup.index, setup.data, law, setup.z0, c)
        screened.append(ev.screen(c))
        revolutions += ev.revolutions
    return distinct_best(candidates, np.array(screened), box, count), revolutions


def monodromy_unstable(monodromy) -> list[str]:
    """The reason against a periodic fit whose orbit is unstable ([] when stable)."""
    multipliers = np.abs(np.linalg.eigvals(monodromy))
    if np.max(multipliers) < 1.0:
        return []
    return [
        f"the fitted periodic orbit is unstable (largest Floquet multiplier "
        f"{np.max(multipliers):.6g}): a machine cannot run on it; a local minimum"
    ]


def steady_outcome(
    orbit, setup, box, runs, revolutions, run, *, method: str, state, unstable, profile=None
) -> Outcome:
    """The `Outcome` of a steady-state fit's best run: the periodic fit's (`setup` a
    `SteadySetup`) or the frequency-domain fit's (a `HarmonicSetup`). `method`: the
    outcome's method; `state(ev)`: the orbit's scaled state at the pulses, from the best
    run's evaluations `ev`; `unstable(ev)`: the reasons against a converged fit whose orbit
    is unstable ([] when stable); `profile`: None (the profiles on `setup`, from the best
    run's orbit), or the (setup, orbit) to trace them on instead."""
    problem, data = setup.problem, setup.data
    guess, fit, law = problem.guess, problem.fit, hard_law(run.contact)
    best = best_polished(runs)
    ev = best["ev"]
    x, r, jac = best["x"], best["r"], best["jac"]
    finite = bool(np.all(np.isfinite(r)))
    n = r.size
    covariance, rms = fit_covariance(r, jac, x, fit, guess, n, n, law)
    phase, offset = nuisance_values(jnp.asarray(x), fit, problem.phase0, problem.offset0)
    delta = float(guess.clearance)
    pairs = data.shape[1] // 2
    offsets = np.tile(np.asarray(offset), pairs)  # every pair reads the stator centre alike
    model_xy = np.full(data.shape, np.nan)
    z_star = np.full(guess.state_size, np.nan)
    problems = []
    if finite:
        z_star = np.asarray(state(ev))
        model_xy = (r.reshape(data.shape) + data - offsets) * delta
        if best["converged"]:
            problems = unstable(ev)
    end = Optimised(x, r, jac, best["converged"], best["message"], best["iterations"])

    def trace():
        on, z = profile or (setup, ev.z)
        return trace_profiles(on, law, z, end, fit, guess, box)

    return Outcome(
        method=method,
        period=problem.period,
        x=x,
        phase=float(phase),
        offset=np.asarray(offset) * delta,
        rss=float(r @ r) if finite else math.inf,
        n_residuals=n,
        unknowns=len(box),
        converged=bool(best["converged"]),
        message=best["message"],
        finite=finite,
        params=build_params(jnp.asarray(x), guess, fit),
        start=build_params(jnp.asarray(best["start"]), guess, fit),
        contact=_rewrap(run.contact, build_contact(jnp.asarray(x), law, fit)),
        covariance=covariance,
        rms=rms,
        # The diagnosis reads the first pair's, whose node the model is observed at.
        residual=r.reshape(data.shape)[:, :2] if finite else None,
        radius=np.hypot(model_xy[:, 0], model_xy[:, 1]) / delta,
        t=np.asarray(orbit.t),
        measured=orbit.xy,
        model=model_xy + offsets * delta,
        window_states=z_star[None, :] * delta,
        minima=distinct_minima(runs, fit, guess, problem, n, law, n),
        problems=problems,
        loss_history=ev.loss_history,
        value_history=[
            fitted_values(v[: len(box)], guess, fit, problem, law) for v in ev.value_history
        ],
        revolution_history=ev.revolution_history,
        iterations=sum(r_["iterations"] for r_ in runs),
        revolutions=revolutions,
        widths=(0.0,),
        window_rms=None,
        box=box,
        trace=trace,
    )


def fit_shooting(orbit, guess, fit, run: Run) -> Outcome:
    """Multiple shooting (module docstring): the starts (`shooting_starts`), each polished
    through the stages (`anneal` widths, then `contact`; `polish_stages`), the outcome at
    the best optimum."""
    stages, widths = annealing_stages(run.contact, run.anneal)
    problem, z0, index, mask, window_revs = shooting_problem(orbit, guess, fit, run)
    box = search_box(fit, guess, run.estimate)
    screen = ShootingEvaluations(problem, window_revs)
    xs = shooting_starts(screen, z0, stages[-1], orbit, run, box)
    runs = []
    for k, x in enumerate(xs):
        ev = ShootingEvaluations(problem, window_revs, tally=Tally(run.bar))
        run.bar.set_description(f"identify (shooting), start {k + 1}/{len(xs)}")
        end, last = polish_stages(ev, x, stages, run, box)
        runs.append(polished(end, last, x))
    revolutions = screen.revolutions + sum(r["ev"].revolutions for r in runs)
    return _shooting_outcome(orbit, (problem, index, mask), runs, revolutions, tuple(widths), box)


def _shooting_model(problem, x, contact, shape) -> np.ndarray:
    """The fitted windows' (x, y) of each probe pair in delta, shape `shape` + (2 pairs,)
    (NaN where the residuals are not finite: `x` None)."""
    if x is None:
        return np.full((*shape, np.shape(problem.observe)[0]), np.nan)
    p = len(unknown_labels(problem.fit))
    ys = jax.vmap(problem.window, in_axes=(None, 0, 0, None))(
        jnp.asarray(x[:p]),
        jnp.asarray(x[p:].reshape(-1, problem.state_size)),
        problem.taus,
        contact,
    )[1][0]
    return np.asarray(problem.observed(ys))


def _shooting_outcome(orbit, shot, runs, revolutions, widths, box) -> Outcome:
    """The `Outcome` of the multiple-shooting fit's best run; `shot`: (problem, sample
    index of each window point, data mask)."""
    problem, index, mask = shot
    guess, fit = problem.guess, problem.fit
    p = len(unknown_labels(fit))
    pairs = len(orbit.pairs)
    windows, n_rows, n_data = index.shape[0], problem.data.size, int(mask.sum()) * 2 * pairs
    best = best_polished(runs)
    x, r, jac = best["x"], best["r"], best["jac"]
    contact = best["ev"].contact
    ev = best["ev"]
    finite = bool(np.all(np.isfinite(r)))
    covariance, rms = fit_covariance(r, jac, x, fit, guess, n_data, n_rows, contact)
    phase, offset = nuisance_values(jnp.asarray(x[:p]), fit, problem.phase0, problem.offset0)
    delta = float(guess.clearance)
    offset = np.asarray(offset) * delta
    keep = mask.astype(bool)
    model = _shooting_model(problem, x if finite else None, contact, index.shape)[keep]
    tau = np.asarray(orbit.tau)
    data_rows = r[:n_rows]
    return Outcome(
        method="shooting",
        period=0,
        x=x[:p],
        phase=float(phase),
        offset=offset,
        rss=float(data_rows @ data_rows) if finite else math.inf,
        n_residuals=n_data,
        unknowns=p + problem.state_size * windows,
        converged=bool(best["converged"]),
        message=best["message"],
        finite=finite,
        params=build_params(jnp.asarray(x[:p]), guess, fit),
        start=build_params(jnp.asarray(best["start"][:p]), guess, fit),
        contact=build_contact(jnp.asarray(x[:p]), contact, fit),
        covariance=covariance,
        rms=rms,
        # The diagnosis reads the first pair's, whose node the model is observed at.
        residual=data_rows.reshape(*index.shape, 2 * pairs)[keep][:, :2] if finite else None,
        radius=np.hypot(model[:, 0], model[:, 1]),
        t=tau[index][keep] / float(orbit.speed),
        measured=orbit.xy[index][keep],
        model=model * delta + np.tile(offset, pairs),
        window_states=x[p:].reshape(-1, problem.state_size) * delta,
        minima=distinct_minima(runs, fit, guess, problem, n_data, contact),
        problems=[],
        loss_history=ev.loss_history,
        value_history=ev.value_history,
        revolution_history=ev.revolution_history,
        iterations=sum(run["iterations"] for run in runs),
        revolutions=revolutions,
        widths=widths,
        window_rms=np.sqrt(np.mean(data_rows.reshape(windows, -1) ** 2, axis=1))
        if finite
        else None,
        box=box,
    )


def better(a: Outcome, b: Outcome) -> Outcome:
    """The outcome with the lower data misfit (converged ones first)."""
    return min((a, b), key=lambda o: (not o.converged, o.rss))


def _steady_rss(orbit, guess, fit, period, theta, run) -> float:
    """The steady-state model's residual sum of squares at scaled unknowns `theta`."""
    problem, index, data, z0 = steady_setup(orbit, guess, fit, period, run)
    ev = SteadyEvaluations(problem, index, data, hard_law(run.contact), z0, theta)
    r, ok = ev.residual(np.asarray(theta))
    return float(r @ r) if ok else math.inf


def choose(steady, shooting, orbit, guess, fit, period, run):
    """The outcome kept, and a note saying which and why (`"auto"` with both)."""
    if steady is None:
        return shooting, ""
    if shooting is None:
        return steady, ""
    if not math.isfinite(steady.rss) and math.isfinite(shooting.rss):
        return shooting, "multiple shooting kept: the periodic fit failed"
    # The shooting fit's parameters over the whole record, no window state free.
    rss = _steady_rss(orbit, guess, fit, period, shooting.x, run)
    if rss < steady.rss and shooting.converged:
        return shooting, (
            f"multiple shooting kept: its parameters' full-record rms misfit "
            f"{math.sqrt(rss / steady.n_residuals):.3g} delta is below the periodic fit's "
            f"{math.sqrt(steady.rss / steady.n_residuals):.3g}"
        )
    return steady, (
        f"periodic fit kept: its full-record rms misfit "
        f"{math.sqrt(steady.rss / steady.n_residuals):.3g} delta is below that of the "
        f"multiple-shooting fit's parameters ({math.sqrt(rss / steady.n_residuals):.3g})"
    )
