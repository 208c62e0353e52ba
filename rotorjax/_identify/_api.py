r"""Identification of rotor parameters (contact stiffness, friction, ...) from a measured orbit.

The question answered: "my machine rubs; what are $k_c$ and $\mu$?" Given an `Orbit` (two
probes, keyphasor-aligned time) and the known rest of the rotor, find the parameters whose
simulated orbit matches the record, with uncertainties, and say whether the match is as
good as the record's noise allows.

**The methods.** A machine at constant speed on a periodic attractor writes a periodic
record. For it `identify` fits the model's periodic orbit to the whole record
(`method="periodic"`, `_steady`): the fixed point of the $k$-revolution map, differentiated
by the implicit function theorem, no state free but the one the parameters determine.
`method="harmonic_balance"` (`_harmonic`) fits the same periodic orbit solved in the
frequency domain, its Fourier coefficients by harmonic balance, differentiated likewise.
Any record (chaotic, quasiperiodic, a transient) can be fitted by multiple shooting
(`method="shooting"`, `_shooting`), whose free window states follow a trajectory the model
cannot predict for long. `method="auto"` (the default) fits a periodic record steadily and
shoots when the record is not periodic, or when the periodic fit stays inconsistent with
the noise after a widened search; with both fits it keeps the one whose parameters give
the lower misfit over the whole record (the shooting fit's evaluated by the periodic
orbit, no window state free) and says which. (It does not shoot a periodic record whose
steady fit is consistent with the noise: nothing is left for the window states to
explain, and shooting would fit every window state besides; nor one whose rotor cannot
follow the record's arcs clear of the stator with any state, `_free_flight`: no window
state mends a wrong fixed input.)

**Nuisances.** `"imbalance_phase"` rotates the forcing (`VectorField(imbalance_phase=)`,
the direction at the keyphasor pulse); `"probe_offset"` is subtracted from the measured
$(x, y)$ inside the residual (its Jacobian columns are the data mask). Both are linear
unknowns (rad; delta), reported in `Fit.imbalance_phase`, `Fit.probe_offset` with
standard errors and in `Fit.correlation`.

**The stages**, each a module of this package: the unknowns and their scaling
(`_unknowns`); the equation-error start (`_estimate`); the candidates and their screening
(`_starts`); what a record must hold to be searched at all (`_record`); the two
methods' problems (`_steady`, `_harmonic`, `_shooting`) and fits (`_methods`,
`_harmonic`); the optimisers
(`_optimise`); the profile likelihoods (`_profiles`); the statistical verdict and the
plausibility checks (`_verdict`); the result (`_fit`). `identify` below runs them
in order: validate, estimate, the periodic fit, the shooting fit, choose, finish.
"""

import dataclasses
import math
import time
from collections.abc import Sequence

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import optax
from tqdm.auto import tqdm

from .._analysis._orbit import Orbit
from .._integrate._solve import default_solver
from .._model._contact import AbstractContact, AbstractHardLaw, SmoothContact
from .._model._fe._rotor import FERotor
from .._model._interface import AbstractModel
from .._model._misc import check_int, check_real, resolve_max_steps
from .._model._params import RotorParams
from .._model._rigid import as_model
from .._results import RESULTS
from ._estimate import contact_exponent, equation_error_estimate
from ._fit import Fit
from ._free_flight import free_flight_verdict
from ._harmonic import fit_harmonic
from ._methods import better, choose, fit_periodic, fit_shooting
from ._profiles import interval_from_profile
from ._record import check_record, period_note, probe_record
from ._run import Outcome, Run
from ._shooting import MultipleShooting, shooting_problem, shooting_windows
from ._steady import PERIOD_LONGEST, record_period
from ._unknowns import NUISANCE, check_fit, contact_only, is_log, unknown_labels
from ._verdict import (
    SIGNIFICANCE,
    consistent,
    diagnosis,
    implausibilities,
    information_criteria,
    misfit_verdict,
    noise_level,
)

# The methods `identify` can use, and its search strategies.
METHODS = ("auto", "periodic", "harmonic_balance", "shooting")
# The methods that fit a record by its periodic orbit (a record that does not repeat is
# refused).
STEADY_METHODS = ("periodic", "harmonic_balance")
SEARCHES = ("global", "equation_error", "guess")


def identify(
    orbit: Orbit | Sequence[Orbit],
    guess: RotorParams | FERotor,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    method: str = "auto",
    contact: AbstractContact = SmoothContact(width=0.002),
    anneal: Sequence[float] = (0.05, 0.01),
    window_revolutions: float = 0.5,
    join_weight: float = 10.0,
    search: str = "global",
    bounds: dict | None = None,
    starts: int = 32,
    polish: int = 3,
    imbalance_phase: float = 0.0,
    probe_offset=(0.0, 0.0),
    optimizer: optax.GradientTransformation | None = None,
    max_iterations: int = 100,
    reseeds: int = 3,
    ftol: float = 1e-8,
    rtol: float = 1e-8,
    atol: float = 1e-13,
    max_steps: int | None = None,
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    progress: bool = True,
    node: int | None = None,
    harmonics: int | None = None,
) -> Fit:
    r"""Identify rotor parameters from a measured orbit: steady-state fitting of a
    periodic record, multiple shooting of any record.

    **Arguments:**

    - `orbit`: the measured `Orbit` (keyphasor-aligned time; its speed is the shaft's);
      or a record of several probe pairs, a sequence of `Orbit`s each at its `node` (an
      `FERotor`'s bearings: `Orbit.from_csv(..., probes={node: (x, y), ...})`), sharing
      one clock (the same `t` and `speed`): they are fitted together, the misfit summed
      over the pairs, each pair's in delta as one pair's, and the model is observed at
      the first pair's node. A pair whose `node` is None reads `node`.
    - `guess`: `RotorParams` holding the known values and the starting guess of the fitted
      ones (> 0 for all but `kxy` and `g`); or an `FERotor` (see `node`), of which `kc`,
      `mu`, `delta` and the law's parameters can be fitted.
    - `fit`: the fields to fit, e.g. `("kc", "mu")` (default), `("kc", "mu", "delta")`, or
      a comma-separated string; beside them the nuisances `"imbalance_phase"` (rad) and
      `"probe_offset"` (the stator centre's (x, y) in the probes' frame, m).
    - `method`: `"auto"` (steady state on a periodic record, multiple shooting otherwise
      or when the steady-state fit is inconsistent with the noise), `"periodic"` (a record
      that does not repeat is refused), `"harmonic_balance"` (the periodic orbit as a
      Fourier series solved by harmonic balance with the hard law, differentiated by the
      implicit function theorem, no time integration in the fit; a record that does not
      repeat is refused) or `"shooting"`.
    - `contact`: the contact law; multiple shooting ends on it, the steady-state fit
      integrates its hard law (the law a `SmoothContact` wraps).
    - `anneal`: smoothing widths (relative to delta) of the shooting stages before the
      final one; those not wider than `contact`'s are skipped; `()`: `contact` only.
    - `window_revolutions`: revolutions per shooting window; `join_weight`: the weight of
      a join mismatch relative to one sample's misfit.
    - `search`: where the fit starts: `"global"` (the guess, the equation-error estimate
      and `starts` Halton points over `bounds` screened, the `polish` best polished),
      `"equation_error"` (the estimate, or the guess where the record gives none) or
      `"guess"`.
    - `bounds`: the global search's region, name -> (low, high) in the field's units
      (`probe_offset`: one pair for both components, m); default: kc a factor 10 either
      way of the guess, mu in [0.01, 1], the whole circle of phase, an offset of 0.2 delta.
      `starts`: Halton points (>= 0); `polish`: starts polished (>= 1).
    - `imbalance_phase`, `probe_offset`: the known values (rad; m), or the start where
      fitted.
    - `optimizer`: None for Levenberg-Marquardt on the residuals, or an optax
      transformation run on $\frac12\|r\|^2$ (multiple shooting only; not for an `FERotor`).
    - `max_iterations`: optimiser steps per stage (>= 1); `reseeds`: restarts of stuck
      windows per stage (>= 0); `ftol`: the relative decrease of the loss at which the
      final stage has converged (earlier stages: `max(ftol, 1e-3)`).
    - `rtol`, `atol`, `solver`: integrator tolerances (atol in m) and solver (default
      Tsit5); `max_steps`: step budget per revolution (None: the guess's default at the
      record's speed, as `simulate`'s).
    - `progress`: a progress bar on stderr.
    - `node`: for an `FERotor`, the node the record was taken at, in [0, nodes - 1]
      (None: the rub node), for each probe pair whose `Orbit.node` is None; None for a
      `RotorParams`.
    - `harmonics`: for `method="harmonic_balance"`, the harmonics H >= 1 of $\tau/k$ of
      the orbit (k the record's period); None: 32 harmonics of the shaft speed, H = 32 k,
      on a model whose balance is solved by its low-rank split (an `FERotor`), 12, H = 12 k,
      on a smaller one, whose time-domain polish removes the coarser series' bias
      (docs/identification.md).

    **Returns:** a `Fit`; `success=False` with a `reason` when the optimiser did not
    converge, a solve failed, the misfit is inconsistent with the noise (`Fit.misfit_ratio`
    above `Fit.misfit_threshold`), or the fit is implausible.

    **Raises:** `ValueError` or `TypeError` for bad arguments, before any work (a probe
    pair at a node the guess lacks, two pairs at one node, pairs on different clocks or
    speeds), and for a record no search can fit: a probe that reads no motion, fewer than
    16 samples a revolution, and for `method="periodic"` a record that does not repeat
    within its length (two periods are compared).

    The stages, the search and the verdict are described in docs/identification.md.
    """
    start_time = time.perf_counter()
    _refuse_traced((orbit, guess, imbalance_phase, probe_offset, bounds))
    model = as_model(guess, "identify", "guess")
    orbit = probe_record(orbit, model, node)
    model = _observed(model, orbit.nodes[0], node)
    run = Run(
        contact=contact,
        bounds=bounds,
        starts=starts,
        polish=polish,
        search=search,
        phase0=imbalance_phase,
        offset0=probe_offset,
        rtol=rtol,
        atol=atol,
        solver=solver,
        max_steps=max_steps,
        max_iterations=max_iterations,
        ftol=ftol,
        anneal=anneal,
        window_revolutions=window_revolutions,
        join_weight=join_weight,
        optimizer=optimizer,
        reseeds=reseeds,
        method=method,
        harmonics=harmonics,
        progress=progress,
    )
    fit, run = _validated(orbit, model, fit, run)
    noise, period = _noise_and_period(orbit, model, run)
    run = dataclasses.replace(run, estimate=_estimate(orbit, model, fit, run))
    with tqdm(desc="identify", unit="step", disable=not progress, leave=False) as bar:
        steady, shooting, skipped = _fit_methods(orbit, model, fit, period, noise, run, bar)
    outcome, note = choose(steady, shooting, orbit, model, fit, period, run)
    note = "; ".join(n for n in (note, skipped) if n)
    outcome = _with_profiles(outcome, orbit, noise)
    return _finish(orbit, model, fit, outcome, noise, note, time.perf_counter() - start_time)


def multiple_shooting(
    orbit: Orbit | Sequence[Orbit],
    guess: RotorParams | FERotor,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    contact: AbstractContact = SmoothContact(width=0.002),
    window_revolutions: float = 0.5,
    join_weight: float = 10.0,
    imbalance_phase: float = 0.0,
    probe_offset=(0.0, 0.0),
    rtol: float = 1e-8,
    atol: float = 1e-13,
    max_steps: int | None = None,
    solver: diffrax.AbstractAdaptiveSolver | None = None,
) -> MultipleShooting:
    """The multiple-shooting residual `identify` minimises (`method="shooting"`), for an
    optimiser of one's own: SciPy's `least_squares`, optimistix, a derivative-free search.

    **Arguments:** as `identify`'s of the same names: the record `orbit`, the `guess`
    (`RotorParams`, or an `FERotor` observed at the record's node: `observed_at(node)`,
    whose window states start as `identify`'s do, `_shooting`), the fitted names `fit`
    (nuisances included), the law `contact` the residual uses by default, the windows
    (`window_revolutions`, `join_weight`), the nuisances' given values, and the
    integration settings.

    **Returns:** a `MultipleShooting`: `residual(x)` gives (r, ok), `residual_and_jacobian`
    also the Jacobian, `params(x)` the parameters at `x`, `x0` the start. Bad arguments
    raise `ValueError` or `TypeError`, as in `identify`.
    """
    run = Run(
        contact=contact,
        bounds=None,
        starts=0,
        polish=1,
        search="guess",
        phase0=imbalance_phase,
        offset0=probe_offset,
        rtol=rtol,
        atol=atol,
        solver=solver,
        max_steps=max_steps,
        max_iterations=1,
        ftol=1e-8,
        anneal=(),
        window_revolutions=window_revolutions,
        join_weight=join_weight,
        optimizer=None,
        reseeds=0,
        method="shooting",
        progress=False,
    )
    model = as_model(guess, "identify", "guess")
    orbit = probe_record(orbit, model, None)
    if orbit.nodes[0] is not None:  # else the guess as given, observed where it is
        model = model.observed_at(orbit.nodes[0])
    fit, run = _validated(orbit, model, fit, run)
    problem, z0, _, _, window_revs = shooting_problem(orbit, model, fit, run)
    labels = unknown_labels(fit)
    x0 = jnp.concatenate([jnp.zeros(len(labels)), jnp.asarray(z0).ravel()])
    return MultipleShooting(problem, x0, contact, labels, float(window_revs))


def _validated(orbit, model: AbstractModel, fit, run: Run) -> tuple[tuple[str, ...], Run]:
    """The checked arguments of `identify` (`model`: the guess as a model, observed at the
    record's node): the fit names, and `run` with its solver, step budget, bounds and
    nuisances resolved. Bad arguments raise before any work."""
    fit = _check_arguments(orbit, model, fit, run)
    check_record(orbit, float(model.clearance))
    method = run.method
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"identify: method must be one of {METHODS}, got {method!r}")
    if method in STEADY_METHODS and run.optimizer is not None:
        raise ValueError(
            f"identify: method={method!r} uses Levenberg-Marquardt; optimizer "
            "is for method='shooting'"
        )
    if run.harmonics is not None:
        if method != "harmonic_balance":
            raise ValueError(
                "identify: harmonics is for method='harmonic_balance' (the orbit's Fourier "
                f"series); give harmonics=None with method={method!r}, got {run.harmonics!r}"
            )
        check_int("identify", "harmonics", run.harmonics, 1)
    run = _check_search(fit, model, run, model.default_max_steps(orbit.speed))
    if method not in STEADY_METHODS:
        shooting_windows(orbit, run.window_revolutions)
    return fit, run


def _check_arguments(orbit, model: AbstractModel, fit, run: Run) -> tuple[str, ...]:
    """The checked law, fit names, stage widths, windows and optimiser (`orbit`: the
    `Record`, checked by `probe_record`)."""
    contact, anneal = run.contact, run.anneal
    if not isinstance(contact, (SmoothContact, AbstractHardLaw)):
        raise TypeError(
            "identify: contact must be a contact law (SmoothContact(width, law), or a hard "
            f"law: HardContact(...), HertzContact(...)), got {contact!r}"
        )
    fit = check_fit(fit, model, contact)
    _check_model_fit(model, run)
    if isinstance(anneal, (str, bytes)) or not isinstance(anneal, Sequence):
        raise TypeError(f"identify: anneal must be a sequence of widths in (0, 1), got {anneal!r}")
    for w in anneal:
        check_real("identify", "anneal widths", w, 0.0, 1.0)
    check_real("identify", "window_revolutions", run.window_revolutions, 0.0)
    check_real("identify", "join_weight", run.join_weight, 0.0)
    if run.search not in SEARCHES:
        raise ValueError(
            f"identify: search must be 'global', 'equation_error' or 'guess', got {run.search!r}"
        )
    optimizer = run.optimizer
    if optimizer is not None and not isinstance(optimizer, optax.GradientTransformation):
        raise TypeError(
            "identify: optimizer must be None (Levenberg-Marquardt) or an "
            f"optax.GradientTransformation such as optax.adam(1e-2), got {optimizer!r}"
        )
    _check_integration(run)
    return fit


def _refuse_traced(inputs) -> None:
    """A `TypeError` when any of `inputs` is traced (`jax.jit`, `jax.grad`, `jax.vmap` of a
    function that calls `identify`): a fit runs its optimiser, search and verdict from the
    host, so it is neither jittable nor differentiable."""
    if any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree.leaves(inputs)):
        raise TypeError(
            "identify: a fit is not jittable or differentiable (it runs its search, optimiser "
            "and verdict from the host); call it outside jax.jit, jax.grad and jax.vmap, and "
            "differentiate rotorjax.simulate or rotorjax.periodic_orbit instead"
        )


def _observed(model: AbstractModel, first, node) -> AbstractModel:
    """The guess observed at the record's first probe pair's node `first` (`observed_at`;
    None: its rub node); a model of one node (the two-DOF rotor's disc) takes
    `identify(node=None)` only."""
    if node is not None and model.nodes == 1:
        raise ValueError(
            "identify: node is for an FERotor guess (the node its record was taken at); "
            f"{type(model.public).__name__} has one node, the disc, whose record the orbit "
            f"is: give node=None, got node={node!r}"
        )
    return model.observed_at(first)


def _check_model_fit(model: AbstractModel, run: Run) -> None:
    """What the model supports: an optax optimizer where the record gives its whole state
    (multiple shooting's window states from the data, `output_is_state`), an imbalance
    phase where it is a nuisance of the model (`AbstractModel.nuisances`)."""
    kind = type(model.public).__name__
    if run.optimizer is not None and not model.output_is_state:
        raise ValueError(
            f"identify: an {kind} is fitted by Levenberg-Marquardt (optimizer=None): an optax "
            "optimizer on its window states, which its record does not give, is not "
            f"supported; got optimizer={run.optimizer!r}"
        )
    if "imbalance_phase" not in model.nuisances and run.phase0 != 0:
        raise ValueError(
            f"identify: for an {kind} the imbalance phases are its own ({kind}(imbalance=)); "
            f"imbalance_phase must be 0, got {run.phase0!r}"
        )


def _check_integration(run: Run) -> None:
    """The checked optimiser budget, tolerances and solver."""
    check_int("identify", "max_iterations", run.max_iterations, 1)
    check_int("identify", "reseeds", run.reseeds, 0)
    resolve_max_steps("identify", run.max_steps)
    check_real("identify", "ftol", run.ftol, 0.0, 1.0)
    check_real("identify", "rtol", run.rtol, 0.0, 1.0)
    check_real("identify", "atol", run.atol, 0.0)
    solver = run.solver
    if solver is not None and not isinstance(solver, diffrax.AbstractAdaptiveSolver):
        raise TypeError(
            f"identify: solver must be None (Tsit5) or a diffrax adaptive solver, got {solver!r}"
        )


def _check_search(fit, model: AbstractModel, run: Run, default_max_steps: int) -> Run:
    """`run` with the global search's checked arguments and the nuisances' given values,
    the solver and step budget resolved (`default_max_steps`, the guess's at the record's
    speed, where `run.max_steps` is None)."""
    check_int("identify", "starts", run.starts, 0)
    check_int("identify", "polish", run.polish, 1)
    if not isinstance(run.progress, bool):
        raise TypeError(f"identify: progress must be True or False, got {run.progress!r}")
    phase = check_real("identify", "imbalance_phase", run.phase0, -math.inf)
    offset = np.asarray(run.offset0, dtype=np.float64)
    if offset.shape != (2,) or not np.all(np.isfinite(offset)):
        raise ValueError(
            f"identify: probe_offset must be a finite (x, y) pair (m), got {run.offset0!r}"
        )
    bounds = {} if run.bounds is None else dict(run.bounds)
    for name, pair in bounds.items():
        if name not in fit:
            raise ValueError(f"identify: bounds names {name!r}, which is not fitted ({fit})")
        lo, hi = (float(v) for v in pair)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(
                f"identify: bounds of {name} must be finite with low < high, got {pair}"
            )
        if is_log(name, model) and not lo > 0:
            raise ValueError(f"identify: bounds of {name} must be > 0 (log space), got {pair}")
        bounds[name] = (lo, hi)
    return dataclasses.replace(
        run,
        bounds=bounds,
        phase0=phase,
        offset0=offset,
        solver=default_solver() if run.solver is None else run.solver,
        max_steps=resolve_max_steps(
            "identify", default_max_steps if run.max_steps is None else run.max_steps
        ),
    )


def _noise_and_period(orbit, model: AbstractModel, run: Run) -> tuple[float, int]:
    """The record's noise (delta) and period (revolutions; 0 when it does not repeat or
    is to be shot); `method="periodic"` on a record that does not repeat raises."""
    delta = float(model.clearance)
    noise = noise_level(orbit, delta)
    period = record_period(orbit, delta, noise) if run.method != "shooting" else 0
    if run.method in STEADY_METHODS and not period:
        raise ValueError(
            f"identify: method={run.method!r} needs a record that repeats after at most "
            f"{PERIOD_LONGEST} revolutions to within its noise ({noise:.2g} delta); this one "
            f"does not (chaotic, quasiperiodic, a long period or a transient)"
            f"{period_note(orbit, PERIOD_LONGEST)}: use method='shooting' or 'auto'"
        )
    return noise, period


def _estimate(orbit, model: AbstractModel, fit, run: Run) -> dict:
    """The equation-error estimate the search starts from (`{}` for `search="guess"` and
    for a model that has none, `has_equation_error_estimate`)."""
    if run.search not in ("global", "equation_error"):
        return {}
    return equation_error_estimate(
        orbit,
        model,
        fit,
        exponent=contact_exponent(run.contact),
        imbalance_phase=run.phase0,
        probe_offset=run.offset0,
    )


def _fit_methods(orbit, model: AbstractModel, fit, period, noise, run: Run, bar):
    """The periodic fit (a periodic record, Levenberg-Marquardt), widened once when
    inconsistent with the noise; then multiple shooting where asked for or needed. Under
    `"auto"`, a periodic fit inconsistent with the noise whose rotor cannot follow the
    record out of contact either (`free_flight_verdict`) ends the search: where every fitted
    name acts only in contact (`contact_only`: the free flight holds none), before the
    widened search; otherwise before the shooting. Returns (periodic outcome or None,
    shooting outcome or None, the note saying why the search ended early, or '')."""
    run = dataclasses.replace(run, bar=bar)
    steady = shooting = None
    auto = run.method == "auto"
    fit_steady = fit_harmonic if run.method == "harmonic_balance" else fit_periodic
    if period and run.optimizer is None:
        steady = fit_steady(orbit, model, fit, period, run)
        if auto and contact_only(fit, model):
            widened = "the widened search and " if run.search == "global" else ""
            note = _free_flight_note(steady, orbit, noise, widened + "multiple shooting")
            if note:
                return steady, None, note
        if not consistent(steady, orbit, noise) and run.search == "global":
            steady = better(steady, fit_steady(orbit, model, fit, period, run, wide=True))
        if auto:
            note = _free_flight_note(steady, orbit, noise, "multiple shooting")
            if note:
                return steady, None, note
    if run.method == "shooting" or (
        auto and (steady is None or not consistent(steady, orbit, noise))
    ):
        shooting = fit_shooting(orbit, model, fit, run)
    return steady, shooting, ""


def _free_flight_note(steady: Outcome, orbit, noise: float, skipped: str) -> str:
    """Why the search ends at the periodic fit `steady` ('' where it goes on): the fit is
    inconsistent with the noise and its rotor cannot follow the record's arcs clear of the
    stator with any state (`free_flight_verdict`: no contact parameter, no window state
    mends that); `skipped` names what is not run."""
    if consistent(steady, orbit, noise):
        return ""
    verdict = free_flight_verdict(orbit, steady.params, steady.phase, steady.offset, noise)
    if verdict is None or not verdict["ratio"] > verdict["threshold"]:
        return ""
    return (
        f"{skipped} not run: the record repeats (period {steady.period}) but the "
        f"rotor cannot follow it out of contact, with any state: on its {verdict['arcs']} "
        f"arcs clear of the stator ({verdict['samples']} samples) the free motion's best "
        f"rms misfit is {verdict['rms']:.3g} delta, misfit / noise {verdict['ratio']:.3g} > "
        f"{verdict['threshold']:.3g} (the {1 - SIGNIFICANCE:.1%} quantile for a right "
        "model), and there no contact parameter acts: a wrong fixed input, likely the probe "
        "angles (a record turned against gravity and the keyphasor), the units, the speed, "
        "the imbalance phase (fit imbalance_phase) or the rotor's own parameters"
    )


def _with_profiles(outcome: Outcome, orbit, noise: float) -> Outcome:
    """The outcome with its profile likelihoods traced: only for a fit of the periodic
    orbit (`Outcome.trace`) consistent with the noise, where intervals mean something."""
    if outcome.trace is None or not consistent(outcome, orbit, noise):
        return outcome
    profiles, more = outcome.trace()
    return dataclasses.replace(outcome, profiles=profiles, revolutions=outcome.revolutions + more)


def _standard_errors(fit, labels, covariance):
    """The standard error of each fitted name (`probe_offset`: a pair; inf where the
    variance is not finite and non-negative), as a dict, and the correlation matrix."""
    variances = np.diag(covariance)
    errors = np.array([math.sqrt(v) if np.isfinite(v) and v >= 0 else math.inf for v in variances])
    stderr = {}
    for name in fit:
        if name == "probe_offset":
            i = labels.index("probe_offset_x")
            stderr[name] = jnp.asarray(errors[i : i + 2])
        else:
            stderr[name] = jnp.asarray(errors[labels.index(name)])
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(errors, errors)
    return stderr, correlation


def _problems(outcome: Outcome, fit, stderr, intervals, verdict, noise, delta) -> list:
    """Why the fit is not a success ([] when it is), as (`RESULTS` member, words) pairs in
    the order checked: the optimiser, the solves, the covariance, the method's own reasons,
    the plausibility checks and the misfit test."""
    finite, converged, covariance = outcome.finite, outcome.converged, outcome.covariance
    problems = []
    if not converged:
        problems.append((RESULTS.fit_not_converged, outcome.message))
    elif not finite:
        problems.append((RESULTS.fit_solve_failed, "a solve failed"))
    variances = np.diag(covariance)
    if finite and converged and not np.all(np.isfinite(covariance) & (variances >= 0)):
        problems.append((RESULTS.fit_undetermined, RESULTS[RESULTS.fit_undetermined]))
    elif finite:
        plausibility = outcome.problems + implausibilities(
            fit,
            outcome.params,
            stderr,
            intervals,
            outcome.x,
            outcome.box,
            outcome.window_rms,
            outcome.contact,
        )
        problems += [(RESULTS.fit_implausible, text) for text in plausibility]
    if finite and verdict["ratio"] > verdict["threshold"]:
        hint = diagnosis(
            outcome.residual,
            outcome.radius,
            delta,
            noise,
            verdict["base"],
            len(outcome.minima),
        )
        problems.append(
            (
                RESULTS.misfit_above_noise,
                f"the misfit is inconsistent with the noise: rms misfit / noise = "
                f"{verdict['ratio']:.3g} > {verdict['threshold']:.3g} (the "
                f"{1 - SIGNIFICANCE:.1%} quantile of its distribution for a right model; noise "
                f"estimated {noise:.2g} delta); this suggests {hint}",
            )
        )
    return problems


def _finish(orbit, model: AbstractModel, fit, outcome: Outcome, noise, note, wall_time) -> Fit:
    """The verdict and the `Fit`: standard errors, correlation, intervals, the misfit
    test (`_verdict`), the plausibility checks, the information criteria; its `params` and
    `start` what the user passed (`public`)."""
    delta = float(model.clearance)
    labels = unknown_labels(fit)
    stderr, correlation = _standard_errors(fit, labels, outcome.covariance)
    verdict = misfit_verdict(outcome, orbit, noise)
    intervals = {
        name: interval_from_profile(outcome.profiles[name], 0.95)
        for name in fit
        if name not in NUISANCE and name in outcome.profiles
    }
    found = _problems(outcome, fit, stderr, intervals, verdict, noise, delta)
    problems = [text for _, text in found]
    first = found[0][0] if found else RESULTS.successful
    message = outcome.message + (f"; {note}" if note else "")
    values = np.array(outcome.value_history).reshape(-1, len(labels))
    return Fit(
        params=outcome.params.public,
        start=outcome.start.public,
        stderr=stderr,
        covariance=jnp.asarray(outcome.covariance),
        correlation=jnp.asarray(correlation),
        imbalance_phase=jnp.asarray(math.remainder(float(outcome.phase), 2 * math.pi)),
        probe_offset=jnp.asarray(outcome.offset),
        minima=outcome.minima,
        speed=orbit.speed,
        success=jnp.asarray(not problems),
        loss_history=jnp.asarray(outcome.loss_history),
        value_history=jnp.asarray(values),
        revolution_history=jnp.asarray(outcome.revolution_history),
        rms=outcome.rms,
        noise=noise,
        t=jnp.asarray(outcome.t),
        measured=jnp.asarray(outcome.measured),
        model=jnp.asarray(outcome.model),
        window_states=jnp.asarray(outcome.window_states),
        contact=outcome.contact,
        misfit_ratio=verdict["ratio"],
        misfit_threshold=verdict["threshold"],
        intervals={k: tuple(v) for k, v in intervals.items()},
        profiles=outcome.profiles,
        **information_criteria(outcome.rss, outcome.n_residuals, outcome.unknowns, delta),
        fit=fit,
        labels=labels,
        reason="; ".join(problems + ([note] if note else [])) if problems else message,
        widths=outcome.widths,
        iterations=outcome.iterations,
        simulated_revolutions=outcome.revolutions,
        wall_time=wall_time,
        method=outcome.method,
        period=outcome.period,
        result=Fit.code(first),
    )
