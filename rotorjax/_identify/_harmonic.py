r"""Steady-state fitting of a periodic record in the frequency domain
(`identify(method="harmonic_balance")`).

The model of a record that repeats every $k$ revolutions is its periodic orbit written as
a truncated Fourier series of the whole state, $x(\tau) = E(\tau)\,Z\,\delta$, the scaled
coefficients $Z(\theta)$ solving the harmonic balance equations $R(Z, \theta) = D Z -
P f(\tau_j, E Z\delta)/\delta = 0$ (`rotorjax._analysis._harmonic`, alternating
frequency-time on `samples` points a period). The residual of every sample $i$ is the
model's observed $(u_x, u_y) = H\,E(\tau_i)\,Z$ less the measured one (less the probe
offset), in delta: the periodic method's (`_steady`) with the orbit from the balance
equations instead of the $k$-revolution map, so that no time integration enters a fit.

**Derivatives.** One linearisation gives $R$, $\partial R/\partial Z$ (from the field's
Jacobian at the AFT samples, `balance_jacobian`) and $\partial R/\partial\theta$
(forward mode in the $p$ scaled unknowns $\theta$, through the model built from them,
`build_params`). Newton's method on $R = 0$ (warm-started from the last accepted orbit,
predicted to first order) uses the first, and at its solution the implicit function
theorem gives $dZ/d\theta = -(\partial R/\partial Z)^{-1}\partial R/\partial\theta$ from
the same LU factors (lineax). The residuals are linear in $Z$, so their Jacobian is
$H E(\tau_i)\, dZ/d\theta$ plus the offset's columns. Newton's iterations are never
differentiated.

**The law and H.** The balance is solved with the hard law the fit names (the law inside
a `SmoothContact`), as the periodic method integrates it: a smoothing width large enough
to speed the convergence in H biases the orbit by more than a probe's noise. The hard
law's harmonics decay slowly (its force's slope jumps at $r = \delta$), and its AFT
residual is piecewise smooth: Newton's method can cycle between two pieces (given up after
`NEWTON_STALL` iterations without progress). H by default is `harmonics_for(period,
state_size)`: many harmonics on a large model, whose time-domain polish is dear, fewer on
a small one, whose polish (below) removes the coarser series' bias at little cost.

**Start.** The harmonics of `period` revolutions simulated from the periodic method's
start state (the record's own state at the pulses; an `FERotor`'s from a settled
simulation at the guess); each polished start, and any evaluation whose Newton's method
fails from the last orbit, from the harmonics of `SETTLE_PERIODS` periods simulated at its
own parameters (`HarmonicEvaluations.settled`). The candidates are ranked by the periodic
method's screen (`screen_periodic`).

**Solves.** On models of at least `4 * LOW_RANK_WIDTH` states the solves with
$\partial R/\partial Z$ go through its low-rank split (`low_rank_solve`: the mean sample
Jacobian, one block a harmonic, and deviations of rank `LOW_RANK_WIDTH`, by Woodbury's
identity), never forming the matrix; where the split does not hold, dense LU from then on.

**Defect correction.** The series' truncation biases the orbit near the kink, where kc
acts (by 2-3 standard errors of kc on PS1, with a sensitivity to kc several times the
orbit's). The optimum is polished by a few iterations on the periodic method's residuals,
started from the balance orbit, and the balance residuals are corrected about the result
(`defect_corrected`): the outcome's residuals and Jacobian are the time-domain ones at the
optimum; its profiles are traced on the corrected series (low-rank solves) or on the
k-revolution map (dense solves: a small model). A fit whose time-domain orbit is not found
from the balance orbit is reported against (`UNCORRECTED`).

**Stability.** The corrected fit's orbit is reported against the fit when the monodromy of
its time-domain orbit has a multiplier outside the unit circle, as the periodic method
does; an uncorrected one, when its Hill multipliers (`hill_exponents`) do.
"""

import math
import warnings
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import lineax as lx
import numpy as np

from .._analysis._harmonic import (
    balance_jacobian,
    balance_residual,
    default_samples,
    hill_exponents,
    low_rank_solve,
    series,
    simulated_coefficients,
)
from .._custom_types import Array, Float, Scalar
from .._integrate._solve import simulate
from .._model._interface import AbstractModel
from ._methods import (
    hard_law,
    monodromy_unstable,
    screen_periodic,
    steady_outcome,
    steady_setup,
)
from ._optimise import levenberg_marquardt
from ._run import Outcome, Run
from ._starts import best_polished, polished, steady_candidates
from ._steady import OrbitEvaluations, SteadySetup
from ._unknowns import (
    build_contact,
    build_params,
    nuisance_values,
    project,
    search_box,
)

# The harmonics of the shaft speed a revolution kept by default (H = this times the
# period): on a model whose balance is solved by the low-rank split (an FE rotor), whose
# time-domain polish integrates every state's tangent, a series close enough that the
# polish takes a step or none; on a smaller model, solved dense, the series that reaches
# the optimum's basin, the polish (cheap there) removing its bias (on PS1, 4 a revolution
# leave the hard law's balance without a solution from the start, 8 reach it).
HARMONICS_PER_REVOLUTION = 32
DENSE_HARMONICS_PER_REVOLUTION = 12
# Newton's method on R(Z) = 0: its tolerance (max |R|, scaled), iterations at most, the
# longest step (scaled, as the periodic method's) and the step halvings.
NEWTON_TOL = 1e-9
# Newton's method has also converged when its residual stops halving below this: the hard
# law's AFT residual is piecewise smooth, and a sample next to the kink can stall it.
NEWTON_FLOOR = 1e-7
NEWTON_STEPS = 30
NEWTON_STEP = 0.5
BACKTRACKS = 6
# Newton's method has failed when its residual has not halved its least value in this many
# iterations (a start from which it cycles between two pieces of the hard law's residual).
NEWTON_STALL = 10
# The rank of the sample Jacobians' variation that the balance's solves assume on models of
# at least 4 times as many states (`low_rank_solve`): one rub whose friction reads its
# node's velocity, or two displacement-only rubs; a larger one falls back to dense solves.
LOW_RANK_WIDTH = 4
# Levenberg-Marquardt iterations at most on the periodic method's residuals from the
# balance fit's optimum (`defect_corrected`; and at most the fit's `max_iterations`): its
# truncation moves it a few standard errors, a few iterations.
CORRECTION_ITERATIONS = 50
# The time-domain polish is skipped where its first Gauss-Newton step is below this many
# standard errors in every unknown (a series that the truncation leaves unbiased).
SETTLED_STEP = 1e-3
# The reason against a fit whose defect correction failed.
UNCORRECTED = (
    "the time-domain periodic orbit at the fitted values was not found from the harmonic "
    "balance orbit, so the series' truncation is not corrected (kc may be off by a few %)"
)
# The screen settles a candidate by up to this many Newton steps from the start.
SCREEN_STEPS = 3
# Periods simulated at a candidate's parameters from the start state when Newton's method
# fails from the last orbit and from the start coefficients (a start outside the hard
# law's basin of Newton convergence); the harmonics of the last period start it again.
SETTLE_PERIODS = 20


def harmonics_for(period: int, state_size: int) -> int:
    """The default harmonics of $\\tau/k$ for a period-`period` record of a model of
    `state_size` states: `HARMONICS_PER_REVOLUTION` harmonics of the shaft speed where its
    solves are low-rank (`low_rank_width`), `DENSE_HARMONICS_PER_REVOLUTION` where dense."""
    dense = low_rank_width(state_size) is None
    per_revolution = DENSE_HARMONICS_PER_REVOLUTION if dense else HARMONICS_PER_REVOLUTION
    return per_revolution * int(period)


class _HarmonicProblem(eqx.Module):
    """The harmonic balance residual of the model built from the scaled unknowns."""

    guess: AbstractModel
    speed: Scalar
    phase0: Scalar
    offset0: Float[Array, " 2"]
    fit: tuple[str, ...] = eqx.field(static=True)
    period: int = eqx.field(static=True)
    samples: int = eqx.field(static=True)

    def _at(self, theta, contact):
        params = build_params(theta, self.guess, self.fit)
        contact = build_contact(theta, contact, self.fit)
        phase, _ = nuisance_values(theta, self.fit, self.phase0, self.offset0)
        return params.with_imbalance_phase(phase), contact

    def balance(self, theta, z, contact):
        """$R(Z, \\theta)$, scaled by the guess's clearance."""
        model, contact = self._at(theta, contact)
        scale = self.guess.clearance
        return balance_residual(model, self.speed, contact, z, self.period, self.samples, scale)

    def jacobian(self, theta, z, contact):
        """$\\partial R/\\partial Z$ (`balance_jacobian`)."""
        model, contact = self._at(theta, contact)
        scale = self.guess.clearance
        return balance_jacobian(model, self.speed, contact, z, self.period, self.samples, scale)

    def solve(self, theta, z, contact, rhs, width: int):
        """$(\\partial R/\\partial Z)^{-1}$ `rhs` by the low-rank split (`low_rank_solve`):
        (Y, captured, finite)."""
        model, contact = self._at(theta, contact)
        scale = self.guess.clearance
        return low_rank_solve(
            model, self.speed, contact, z, self.period, self.samples, scale, rhs, width
        )


@eqx.filter_jit
def _linearise(problem: _HarmonicProblem, theta, z, contact):
    """(R, dR/dZ as a matrix, the Newton step, dZ/dtheta by the implicit function theorem,
    ok) at (theta, z): dR/dZ from the field's Jacobian at the samples (`balance_jacobian`),
    dR/dtheta by forward mode, one LU factorisation for both solves."""

    def residual(theta):
        r = problem.balance(theta, z, contact)
        return r, r

    j_theta, r = jax.jacfwd(residual, has_aux=True)(theta)
    size = r.size
    matrix = problem.jacobian(theta, z, contact)
    operator = lx.MatrixLinearOperator(matrix)
    solver = lx.LU()
    state = solver.init(operator, {})

    def solve(b):
        return lx.linear_solve(operator, b, solver, state=state, throw=False)

    newton = solve(-jnp.ravel(r))
    dz = jax.vmap(lambda b: solve(b).value, in_axes=1, out_axes=1)(
        -jnp.reshape(j_theta, (size, -1))
    )
    ok = (
        (newton.result == lx.RESULTS.successful)
        & jnp.all(jnp.isfinite(matrix))
        & jnp.all(jnp.isfinite(newton.value))
        & jnp.all(jnp.isfinite(dz))
    )
    step = jnp.reshape(newton.value, r.shape)
    return r, matrix, step, jnp.reshape(dz, (*r.shape, -1)), ok


@eqx.filter_jit
def _balance(problem: _HarmonicProblem, theta, z, contact):
    """R at (theta, z) alone: what a step's acceptance needs, without tangents."""
    return problem.balance(theta, z, contact)


@eqx.filter_jit
def _linearise_low_rank(problem: _HarmonicProblem, theta, z, contact, width: int):
    """`_linearise`'s (R, the Newton step, dZ/dtheta, ok) and whether the low-rank split
    holds (`low_rank_solve`, `width` static), without the dense dR/dZ: both solves in one
    call, the Newton right-hand side beside dR/dtheta's columns."""

    def residual(theta):
        r = problem.balance(theta, z, contact)
        return r, r

    j_theta, r = jax.jacfwd(residual, has_aux=True)(theta)
    size = r.size
    rhs = -jnp.concatenate([jnp.ravel(r)[:, None], jnp.reshape(j_theta, (size, -1))], axis=1)
    y, captured, finite = problem.solve(theta, z, contact, rhs, width)
    ok = finite & jnp.all(jnp.isfinite(r)) & jnp.all(jnp.isfinite(j_theta))
    return r, jnp.reshape(y[:, 0], r.shape), jnp.reshape(y[:, 1:], (*r.shape, -1)), ok, captured


@eqx.filter_jit
def _dense_jacobian(problem: _HarmonicProblem, theta, z, contact):
    """dR/dZ as a matrix (Hill's method at a fit's optimum, after low-rank solves)."""
    return problem.jacobian(theta, z, contact)


def low_rank_width(state_size: int) -> int | None:
    """The rank the balance Jacobian's split assumes (`low_rank_solve`) for a model of
    `state_size` states, or None (dense solves) where the state is too small to gain."""
    return LOW_RANK_WIDTH if state_size >= 4 * LOW_RANK_WIDTH else None


class HarmonicSetup(NamedTuple):
    """The frequency-domain problem of a record (`harmonic_problem`)."""

    problem: _HarmonicProblem
    index: np.ndarray  # each sample's phase index
    data: np.ndarray  # (samples, 2 pairs), in delta
    z0: np.ndarray  # the start coefficients (2H + 1, s), scaled; NaN when none was found
    x0: np.ndarray  # the start state (m) they were simulated from
    basis: np.ndarray  # E at the unique phases, (phases, 2H + 1)
    observe: np.ndarray  # the probe pairs' (x, y) of a whole state, (2 pairs, s)
    steady: SteadySetup  # the periodic method's problem of the record, whose screen ranks
    width: int | None  # the low-rank solves' rank (`low_rank_width`), None: dense solves
    # (c, C, theta_k): c + C (theta - theta_k) added to the residuals, C to their Jacobian
    # over all the unknowns (`defect_corrected`); None: none.
    correction: tuple | None = None

    def corrections(self, theta):
        """(what the correction adds to the residuals at `theta`, to their Jacobian)."""
        if self.correction is None:
            return 0.0, 0.0
        c, jac, at = self.correction
        return c + jac @ (np.asarray(theta) - at), jac

    def evaluations(self, law, z, template, free=None, progress=None):
        """The `HarmonicEvaluations` of this problem from coefficients `z`."""
        return HarmonicEvaluations(self, law, z, template, free, progress=progress)


def harmonic_problem(orbit, guess, fit, period, harmonics, run: Run) -> HarmonicSetup:
    """The frequency-domain problem of a record: the periodic method's phases, data and
    start state (`steady_problem`), the balance residual at `harmonics` harmonics of
    $\\tau/k$ and `default_samples(harmonics)` AFT samples, and the start coefficients
    (module docstring) with the hard law of `run.contact`."""
    law = hard_law(run.contact)
    steady = steady_setup(orbit, guess, fit, period, run)
    source = steady.problem
    problem = _HarmonicProblem(
        guess=guess,
        speed=source.speed,
        phase0=source.phase0,
        offset0=source.offset0,
        fit=fit,
        period=int(period),
        samples=default_samples(harmonics),
    )
    delta = float(guess.clearance)
    size = guess.state_size
    z0 = np.full((2 * harmonics + 1, size), np.nan)
    x0 = np.asarray(steady.z0) * delta
    if np.all(np.isfinite(x0)):
        start = simulated_coefficients(
            guess, source.speed, jnp.asarray(x0), int(period), harmonics, law
        )
        if start is not None:
            z0 = np.asarray(start)
    basis = np.asarray(series(np.eye(2 * harmonics + 1), source.phases, int(period)))
    return HarmonicSetup(
        problem,
        steady.index,
        steady.data,
        z0,
        x0,
        basis,
        np.asarray(source.observe),
        steady,
        low_rank_width(size),
    )


class HarmonicEvaluations(OrbitEvaluations):
    """The residuals of one frequency-domain fit: each evaluation solves the balance
    equations by Newton's method (warm-started from the last accepted orbit) and returns
    the residuals and their Jacobian by the implicit function theorem (module docstring).

    The interface of `SteadyEvaluations` (`OrbitEvaluations`); `z` the last accepted
    coefficients; `revolutions`: those simulated for the settled starts (`settled`)."""

    failure = (
        "the harmonic balance orbit was not found (Newton's method on its equations did "
        "not converge from the last orbit or the start, or met a singular Jacobian)"
    )

    def __init__(self, setup: HarmonicSetup, contact, z0, template, free=None, *, progress=None):
        pairs = setup.observe.shape[0] // 2
        super().__init__(setup.problem.fit, pairs, z0, template, free, progress)
        self.setup, self.contact = setup, contact
        self.problem, self.index, self.data = setup.problem, setup.index, setup.data
        self.width = setup.width
        self.jacobian = None

    def accept(self, orbit, matrix, theta, dz):
        super().accept(orbit, matrix, theta, dz)
        self.jacobian = matrix

    def _linearise(self, theta, z):
        """(R, dR/dZ or None, the Newton step, dZ/dtheta, ok): by the low-rank split while
        it holds (`width`), else dense (and dense from then on)."""
        theta, z = jnp.asarray(theta), jnp.asarray(z)
        if self.width is not None:
            out = _linearise_low_rank(self.problem, theta, z, self.contact, self.width)
            r, step, dz, ok, captured = (np.asarray(a) for a in out)
            if bool(captured):
                return r, None, step, dz, bool(ok)
            self.width = None
        out = _linearise(self.problem, theta, z, self.contact)
        r, matrix, step, dz, ok = (np.asarray(a) for a in out)
        return r, matrix, step, dz, bool(ok)

    def hill_jacobian(self):
        """dR/dZ at the last accepted orbit (None before one): Hill's matrix."""
        if self.accepted is None:
            return None
        if self.jacobian is None:
            self.jacobian = np.asarray(
                _dense_jacobian(
                    self.problem, jnp.asarray(self.accepted), jnp.asarray(self.z), self.contact
                )
            )
        return self.jacobian

    def newton(self, theta, z, steps=NEWTON_STEPS):
        r"""Newton's method on $R(Z) = 0$ from `z`, the step limited to `NEWTON_STEP` and
        halved until $\|R\|_2$ decreases (trial steps by the residual alone): (Z, dR/dZ,
        dZ/dtheta) at the solution, or None."""
        z = np.asarray(z, dtype=np.float64)
        if not np.all(np.isfinite(z)):
            return None
        theta_j = jnp.asarray(theta)
        last, least, since = math.inf, math.inf, 0
        for _ in range(steps + 1):
            r, matrix, step, dz, ok = self._linearise(theta, z)
            residual = float(np.max(np.abs(r)))
            if not ok or not math.isfinite(residual):
                return None
            if residual <= NEWTON_TOL or (residual <= NEWTON_FLOOR and residual > 0.5 * last):
                return z, matrix, dz
            least, since = (residual, 0) if residual <= 0.5 * least else (least, since + 1)
            if since >= NEWTON_STALL:
                return None
            last = residual
            size = float(np.max(np.abs(step)))
            if size > NEWTON_STEP:
                step = step * (NEWTON_STEP / size)
            norm = float(np.linalg.norm(r))
            for _ in range(BACKTRACKS):
                trial = np.asarray(
                    _balance(self.problem, theta_j, jnp.asarray(z + step), self.contact)
                )
                if float(np.linalg.norm(trial)) < norm:
                    break
                step = 0.5 * step
            z = z + step
        return None

    def settled(self, theta):
        """The start coefficients at `theta`: the harmonics of the last of `SETTLE_PERIODS`
        periods simulated from the start state (NaN when the simulation failed)."""
        problem, setup = self.problem, self.setup
        if not np.all(np.isfinite(setup.x0)):
            return np.full(setup.z0.shape, np.nan)
        theta_j = jnp.asarray(theta)
        model = build_params(theta_j, problem.guess, problem.fit)
        phase, _ = nuisance_values(theta_j, problem.fit, problem.phase0, problem.offset0)
        model = model.with_imbalance_phase(phase)
        contact = build_contact(theta_j, self.contact, problem.fit)
        period, harmonics = problem.period, (setup.z0.shape[0] - 1) // 2
        with warnings.catch_warnings():  # a failed settle is handled: NaN, the next start
            warnings.simplefilter("ignore", RuntimeWarning)
            response = simulate(
                model,
                speed=problem.speed,
                revolutions=SETTLE_PERIODS * period,
                keep=1,
                samples_per_revolution=2,
                x0=jnp.asarray(setup.x0),
                contact=contact,
            )
        self.revolutions += SETTLE_PERIODS * period
        final = np.asarray(response.final_state)
        start = None
        if bool(response.success) and np.all(np.isfinite(final)):
            start = simulated_coefficients(
                model, problem.speed, jnp.asarray(final), period, harmonics, contact
            )
            self.revolutions += period
        return np.full(setup.z0.shape, np.nan) if start is None else np.asarray(start)

    def _misfit(self, theta, z):
        """The data residuals at coefficients `z` (flat), numpy."""
        _, offset = nuisance_values(
            jnp.asarray(theta), self.problem.fit, self.problem.phase0, self.problem.offset0
        )
        model = (self.setup.basis @ z)[self.index] @ self.setup.observe.T
        r = (model - (self.data - np.tile(np.asarray(offset), self.pairs))).ravel()
        return r + self.setup.corrections(theta)[0]

    def evaluate(self, x):
        """(r, J over the free unknowns, ok, Z) at free unknowns `x`."""
        key = np.asarray(x, dtype=np.float64).tobytes()
        if key in self.cache:
            return self.cache[key][:4]
        theta = self.theta(np.asarray(x, dtype=np.float64))
        z = self.z
        if self.accepted is not None:
            z = z + self.dz @ (theta - self.accepted)
        solved = self.newton(theta, z)
        if solved is None and self.accepted is not None:
            solved = self.newton(theta, self.z)
        if solved is None:
            solved = self.newton(theta, self.settled(theta))
        if solved is None:
            n = self.data.size
            out = (np.full(n, np.nan), np.full((n, self.free.size), np.nan), False, None)
            out += (None, None, None)
        else:
            z, matrix, dz = solved
            r = self._misfit(theta, z)
            # dZ/dtheta (c, s, p) to the observed samples: H E dZ/dtheta.
            per_phase = np.einsum("fc,csp->fsp", self.setup.basis, dz)
            observed = np.einsum("bs,fsp->fbp", self.setup.observe, per_phase)[self.index]
            jac = (observed + self.offset_columns).reshape(r.size, -1)
            jac = jac + self.setup.corrections(theta)[1]
            ok = bool(np.all(np.isfinite(jac)) and np.all(np.isfinite(r)))
            out = (r, jac[:, self.free], ok, z, matrix, theta, dz)
        self.cache = {key: out}
        return out[:4]

    def screen(self, x) -> float:
        """The loss $\\frac12\\|r\\|^2$ of a candidate after at most `SCREEN_STEPS` Newton
        steps from the start (inf where the linearisation fails): enough to rank
        candidates."""
        theta = self.theta(np.asarray(x, dtype=np.float64))
        z = self.z
        if not np.all(np.isfinite(z)):
            return math.inf
        for _ in range(SCREEN_STEPS):
            r, _, step, _, ok = self._linearise(theta, z)
            if not ok:
                return math.inf
            size = float(np.max(np.abs(step)))
            z = z + (step * (NEWTON_STEP / size) if size > NEWTON_STEP else step)
            if float(np.max(np.abs(r))) <= NEWTON_FLOOR:
                break
        r = self._misfit(theta, z)
        return 0.5 * float(r @ r) if np.all(np.isfinite(r)) else math.inf


def fit_harmonic(orbit, guess, fit, period: int, run: Run, wide: bool = False) -> Outcome:
    """The frequency-domain fit: the periodic fit's candidates (`steady_candidates`; `wide`
    the widened search) ranked by the periodic fit's screen (`screen_periodic`: one Newton
    step of the k-revolution map each, the misfit of a balance orbit far from converged
    ranks badly), the `run.polish` best distinct ones polished by Levenberg-Marquardt on
    the balance residuals, each from the harmonics of its own settled orbit (`settled`),
    the outcome at the best."""
    size = guess.state_size
    harmonics = harmonics_for(period, size) if run.harmonics is None else run.harmonics
    setup = harmonic_problem(orbit, guess, fit, period, harmonics, run)
    law = hard_law(run.contact)
    box = search_box(fit, guess, run.estimate)
    candidates = steady_candidates(fit, guess, orbit, run, wide)
    candidates = np.array([project(c, box) for c in candidates])
    chosen, revolutions = screen_periodic(setup.steady, law, candidates, box, run.polish)
    runs = []
    for k in chosen:
        label = f"harmonic balance fit, start {len(runs) + 1}/{len(chosen)}"
        seed = setup.evaluations(law, setup.z0, candidates[k])
        start = seed.settled(candidates[k])
        revolutions += seed.revolutions
        if not np.all(np.isfinite(start)):
            start = setup.z0
        ev = setup.evaluations(law, start, candidates[k], progress=(run.bar, label))
        end = levenberg_marquardt(ev, candidates[k], box, run.max_iterations, run.ftol)
        runs.append(polished(end, ev, candidates[k]))
    revolutions += sum(r["ev"].revolutions for r in runs)
    best = best_polished(runs)
    corrected = defect_corrected(setup, law, best, box, run)
    if corrected is not None:
        setup, fixed, orbit_state, monodromy, more = corrected
        revolutions += more
        runs = [fixed if r is best else r for r in runs]

        def state(ev):
            return orbit_state

        def unstable(ev):
            return monodromy_unstable(monodromy)

        # Profiles: on the k-revolution map where the balance is solved dense (a small
        # model, whose orbit costs little to integrate: the periodic method's own
        # intervals) or has no correction (no balance orbit at x*), on the corrected
        # series where its solves are low-rank.
        on_map = setup.width is None or setup.correction is None
        profile = (setup.steady, orbit_state) if on_map else None
    else:  # the uncorrected fit, reported against (UNCORRECTED)

        def state(ev):
            return series(ev.z, 0.0, setup.problem.period)  # at the optimum

        def unstable(ev):
            hill = [] if ev.accepted is None else _unstable(setup, ev.hill_jacobian())
            return [UNCORRECTED] + hill

        profile = None

    return steady_outcome(
        orbit,
        setup,
        box,
        runs,
        revolutions,
        run,
        method="harmonic_balance",
        state=state,
        unstable=unstable,
        profile=profile,
    )


def _settled(r, jac, ok) -> bool:
    """Whether the Gauss-Newton step of residuals `r` (Jacobian `jac`) is below
    `SETTLED_STEP` standard errors in every unknown."""
    if not ok or r.size <= jac.shape[1]:
        return False
    try:
        inverse = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return False
    step = -inverse @ (jac.T @ r)
    stderr = np.sqrt(np.diag(inverse) * float(r @ r) / (r.size - jac.shape[1]))
    return bool(np.all(np.abs(step) <= SETTLED_STEP * stderr))


def defect_corrected(setup: HarmonicSetup, law, best: dict, box, run: Run):
    r"""The balance fit's optimum $x_h$ corrected for the truncation of its series: the
    periodic method's residuals $r_t$ (the $k$-revolution map's fixed point, Newton's
    method from the balance orbit's state at tau = 0), polished by at most
    `CORRECTION_ITERATIONS` (and `run.max_iterations`) Levenberg-Marquardt iterations from
    $x_h$ to their optimum
    $x^*$, a few standard errors away; then the balance residuals $r_h$ are corrected about
    $x^*$ (defect correction), $r_h(x) + c + C(x - x^*)$ with $c = r_t(x^*) - r_h(x^*)$,
    $C = J_t(x^*) - J_h(x^*)$, so that at $x^*$ the residuals and their Jacobian are the
    time-domain ones (the misfit, covariance and verdict those of the orbit the record came
    from).

    The time-domain orbit at $x_h$ is solved from the balance orbit's state, else from the
    record's state at the pulses. Where the balance has no orbit at $x^*$, the run is the
    time-domain fit at $x^*$ itself (the setup left without a correction).

    **Returns:** (the setup, corrected or not, the best run at $x^*$, the fixed point
    (scaled) and monodromy at $x^*$, revolutions integrated), or None where the
    time-domain orbit is not found."""
    ev, x = best["ev"], np.asarray(best["x"], dtype=np.float64)
    if not np.all(np.isfinite(best["r"])):
        return None
    start = np.asarray(series(ev.z, 0.0, setup.problem.period))
    steady = setup.steady.evaluations(law, start, ev.theta(x))
    first = steady.residual_and_jacobian(x)
    if not first[2] and np.all(np.isfinite(setup.steady.z0)):
        # Not found from the balance orbit (a coarse series far from the orbit): from the
        # record's own state at the pulses, as the periodic method starts.
        steady = setup.steady.evaluations(law, setup.steady.z0, ev.theta(x))
        first = steady.residual_and_jacobian(x)
    iterations = min(CORRECTION_ITERATIONS, run.max_iterations)
    settled = _settled(*first)
    if settled:
        iterations = 0  # the balance optimum is the time-domain one already
    end = levenberg_marquardt(steady, x, box, iterations, run.ftol)
    if settled:
        end = end._replace(converged=True, message=best["message"])
    if not np.all(np.isfinite(end.r)) or steady.monodromy is None:
        return None
    revolutions = steady.revolutions
    end = end._replace(
        converged=best["converged"] and end.converged,
        iterations=best["iterations"] + end.iterations,
    )
    x_star = np.asarray(end.x)
    balance = setup.evaluations(law, ev.z, x_star)
    r_h, j_h, ok = balance.residual_and_jacobian(x_star)
    revolutions += balance.revolutions
    if not ok:
        # No balance orbit at x* (the hard law's AFT residual is piecewise smooth, and
        # Newton's method can cycle between two pieces next to a sample at the kink):
        # the time-domain fit at x* itself, uncorrected series left out (its profiles are
        # traced on the k-revolution map).
        fixed = polished(end, steady, best["start"])
        return setup, fixed, steady.z, steady.monodromy, revolutions
    theta = balance.theta(x_star)
    setup = setup._replace(correction=(end.r - r_h, end.jac - j_h, theta))
    label = "harmonic balance fit, corrected"
    corrected = setup.evaluations(law, balance.z, x_star, progress=(run.bar, label))
    final = levenberg_marquardt(corrected, x_star, box, 0, run.ftol)  # records x*: no step
    if not np.all(np.isfinite(final.r)):
        return None
    final = final._replace(converged=end.converged, message=end.message, iterations=end.iterations)
    return (
        setup,
        polished(final, corrected, best["start"]),
        steady.z,
        steady.monodromy,
        revolutions + corrected.revolutions,
    )


def _unstable(setup: HarmonicSetup, jacobian) -> list[str]:
    """The reason against a fit whose balance orbit is unstable by Hill's method ([] when
    stable)."""
    problem = setup.problem
    harmonics = (setup.z0.shape[0] - 1) // 2
    _, multipliers = hill_exponents(jacobian, setup.z0.shape[1], problem.period, harmonics)
    largest = float(np.max(np.abs(multipliers)))
    if largest < 1.0:
        return []
    return [
        f"the fitted periodic orbit is unstable (largest Floquet multiplier by Hill's method "
        f"{largest:.6g}): a machine cannot run on it; a local minimum"
    ]
