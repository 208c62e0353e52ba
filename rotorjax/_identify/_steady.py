r"""Steady-state fitting of a periodic record: the model's periodic orbit against the whole
record.

A record of a machine running at constant speed on a period-$k$ attractor repeats every
$k$ revolutions. Its model is the fixed point $z^*(\theta)$ of the $k$-revolution
stroboscopic map, $P^k(z^*, \theta) = z^*$ (`periodic_orbit`'s problem), and the orbit
from it: the residual of every sample $i$ is the model's $(u_x, u_y)$ at the sample's
phase $\tau_i \bmod 2\pi k$ less the measured one (less the probe offset), in units of
delta. Unlike multiple shooting no window state is free, so the probe noise is averaged
over the whole record instead of being fitted by hundreds of window states, and no
velocity is taken from noisy data.

**Alignment.** The record's time is keyphasor-aligned ($\tau = 0$ at a pulse), so the
fixed point is the state at the pulses $\tau \equiv 0 \pmod{2\pi k}$. Newton's method
starts from the record's own state there: a cubic fitted, over every repetition, to the
samples within a few samples' phase of those pulses gives the displacements and their
rates; each evaluation after the first starts from the last accepted fixed point.

**Derivatives.** One forward-mode solve over the $k$ revolutions from $z$ with $4 + p$
tangents gives the orbit at the sample phases, $P^k(z)$, and their Jacobians in $z$ and
the $p$ scaled unknowns $\theta$. Newton's iteration on $G(z) = P^k(z) - z$ uses
$\partial G/\partial z = M - I$ ($M$ the monodromy matrix); at its solution the implicit
function theorem gives $dz^*/d\theta = -(M - I)^{-1}\,\partial P^k/\partial\theta$ and the
residuals' Jacobian $\partial u/\partial\theta + \partial u/\partial z\; dz^*/d\theta$.
Newton's iterations are never differentiated.

**The law.** The orbit is integrated with the hard law the fit names (the law inside a
`SmoothContact`), stepping to the contact law's kink with the switching step control
(`_controller`), so that its derivatives are exact away from grazing; no smoothing width
biases a record whose penetrations are small next to any width.

**Period.** `record_period` finds the least $k$ for which the record repeats to within its
noise: the rms difference between each sample and the record $2\pi k$ later (linearly
interpolated) against what a repeating record leaves, $\sqrt 2$ times the noise and the
interpolation's error in quadrature. That error, $s(1-s)h^2u''/2$ at a fraction $s$ of a
sampling interval $h$, is estimated from the record's second differences; it is what a
low-noise record not sampled a whole number of times a revolution differs by (about
2e-3 of the orbit's radius at 30 samples a revolution), far above its noise.
"""

import math
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._analysis._periodic import settled_state
from .._custom_types import Array, Float, Scalar
from .._integrate._diffeqsolve import Span, integrate
from .._integrate._settings import Integration
from .._integrate._solve import TWO_PI, invalid_inputs
from .._model._contact import HardContact
from .._model._interface import AbstractModel
from ._record import as_record
from ._unknowns import build_contact, build_params, nuisance_values, unknown_labels

# The longest period a record is tested for (`record_period`).
PERIOD_LONGEST = 8
# A record repeats after k revolutions when the rms difference of samples 2 pi k apart is
# within this factor of what a repeating record leaves (sqrt(2) times the estimated noise
# and the linear interpolation's estimated error, in quadrature), plus PERIOD_FLOOR (in
# delta).
PERIOD_FACTOR = 1.5
PERIOD_FLOOR = 1e-4
# Newton's method on P^k(z) - z: its tolerance (max |G| in delta), iterations at most, and
# the longest step (in delta).
NEWTON_TOL = 1e-9
# Newton's method has also converged when its residual stops halving below this (in delta).
NEWTON_FLOOR = 1e-6
NEWTON_STEPS = 30
NEWTON_STEP = 0.5
# Applications of the k-revolution map that settle a start onto the stable orbit when
# Newton's method found an unstable one.
SETTLE = 20
# The screen settles a candidate's start by SCREEN_SETTLE applications of the map when its
# first Newton step is longer than SCREEN_STEP (in delta).
SCREEN_SETTLE = 5
SCREEN_STEP = 0.05
# What the steady-state model itself may leave on exact data (in delta): Newton's
# tolerance and the integrator's error, far below any probe noise.
STEADY_FLOOR = 1e-5
# Revolutions of the simulation at the guess behind the Newton start of a model whose record
# does not hold its whole state (an FERotor observed at one node).
FE_SETTLE = 100


def record_period(orbit, delta: float, noise: float, longest: int = PERIOD_LONGEST) -> int:
    """The least k <= `longest` after which the record repeats to within its noise and the
    interpolation's error (module docstring), or 0 when it does not (chaotic,
    quasiperiodic, a long period or a transient). `noise`: the record's noise estimate
    (delta). At least two repetitions of k revolutions are needed."""
    tau = np.asarray(orbit.tau)
    u = as_record(orbit).rows / delta
    span = tau[-1] - tau[0]
    step = tau[1] - tau[0]
    for k in range(1, longest + 1):
        if span < 2 * TWO_PI * k:
            break
        inside = tau + TWO_PI * k <= tau[-1] + 1e-9 * span
        later = tau[inside] + TWO_PI * k
        diff = np.stack([np.interp(later, tau, v) for v in u]) - u[:, inside]
        # A repeating record's difference is the noise of both samples (sqrt 2 sigma at
        # most, the interpolated one's less) and the interpolation's error.
        expected = math.sqrt(2.0 * noise * noise + _interpolation_error(u, tau, later, step) ** 2)
        if math.sqrt(float(np.mean(diff * diff))) <= PERIOD_FACTOR * expected + PERIOD_FLOOR:
            return k
    return 0


def _interpolation_error(u, tau, times, step) -> float:
    r"""The rms error of linear interpolation of the samples `u` (rows) at `times`: at a
    fraction $s$ of the interval its leading term is $s(1 - s)\,h^2 u''/2$, $h^2 u''$
    estimated by the mean of the second differences at the interval's two ends (the
    samples' noise enters it at most sigma/8). Zero where the times fall on samples."""
    j = np.clip(np.floor((times - tau[0]) / step + 1e-9).astype(int), 1, tau.size - 3)
    s = np.clip((times - tau[j]) / step, 0.0, 1.0)
    curvature = (u[:, j + 2] - u[:, j + 1] - u[:, j] + u[:, j - 1]) / 2
    error = s * (1 - s) / 2 * curvature
    return math.sqrt(float(np.mean(error * error)))


class _SteadyProblem(eqx.Module):
    """The periodic orbit of the k-revolution map at the record's sample phases."""

    guess: AbstractModel
    speed: Scalar
    phases: Float[Array, " phases"]
    rtol: Scalar
    atol: Scalar
    phase0: Scalar
    offset0: Float[Array, " 2"]
    fit: tuple[str, ...] = eqx.field(static=True)
    solver: diffrax.AbstractAdaptiveSolver = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    period: int = eqx.field(static=True)
    # The observed (x, y) of each probe pair as rows of a linear map of the whole state
    # (2 pairs, state size): the state's components 0 and 2 for the two-DOF rotor, an
    # FERotor's nodes' (x, y), which a reduced model (`modes`) reads as a combination of its
    # coordinates.
    observe: Float[Array, "pairs2 state"]

    def orbit(self, theta, z, contact):
        """States (scaled by delta) at the sample phases and at $2\\pi k$, from scaled
        state `z` at $\\tau = 0$; and whether the solve succeeded."""
        params = build_params(theta, self.guess, self.fit)
        contact = build_contact(theta, contact, self.fit)
        phase, _ = nuisance_values(theta, self.fit, self.phase0, self.offset0)
        end = TWO_PI * self.period
        delta = self.guess.clearance
        settings = Integration(contact, self.solver, self.rtol, self.atol, self.max_steps)
        sol, code = integrate(
            params.with_imbalance_phase(phase),
            settings,
            self.speed,
            z * delta,
            Span(0.0, end, self.period),
            diffrax.SaveAt(ts=jnp.append(self.phases, end)),
        )
        ys = sol.ys / delta
        ok = (code == 0) & jnp.all(jnp.isfinite(ys))
        ok = ok & ~invalid_inputs(params, contact, self.speed, z, self.rtol, self.atol)
        return ys, ok


@eqx.filter_jit
def _linearise(problem: _SteadyProblem, theta, z, contact):
    """The orbit from `z` and its Jacobians in theta and z (forward mode, s + p
    tangents, s the state's size): (ys, d ys/d theta, d ys/d z, ok); the last row is
    $P^k(z)$."""

    def orbit(theta, z):
        ys, ok = problem.orbit(theta, z, contact)
        return ys, (ys, ok)

    (j_theta, j_z), (ys, ok) = jax.jacfwd(orbit, argnums=(0, 1), has_aux=True)(theta, z)
    ok = ok & jnp.all(jnp.isfinite(j_theta)) & jnp.all(jnp.isfinite(j_z))
    return ys, j_theta, j_z, ok


@eqx.filter_jit
def _advance(problem: _SteadyProblem, theta, z, contact, times):
    """$P^k$ applied `times` (traced) times from `z`, each application the orbit solve of
    `_linearise` without its tangents, stopping at the first failed one: (the state, ok)."""

    def apply(carry):
        i, z, _ = carry
        ys, ok = problem.orbit(theta, z, contact)
        return i + 1, jnp.where(ok, ys[-1], z), ok

    _, z, ok = jax.lax.while_loop(
        lambda carry: (carry[0] < times) & carry[2], apply, (jnp.asarray(0), z, jnp.asarray(True))
    )
    return z, ok


class SteadySetup(NamedTuple):
    """The steady-state problem of a record (`steady_problem`)."""

    problem: "_SteadyProblem"
    index: np.ndarray  # each sample's phase index
    data: np.ndarray  # (samples, 2 pairs), in delta
    z0: np.ndarray  # the start state (scaled) from the data

    def evaluations(self, law, z, template, free=None, progress=None):
        """The `SteadyEvaluations` of this problem from fixed point `z`."""
        return SteadyEvaluations(
            self.problem, self.index, self.data, law, z, template, free, progress=progress
        )


def steady_problem(
    orbit, guess, fit, period, *, rtol, atol, solver, max_steps, phase0, offset0, contact=None
) -> SteadySetup:
    """The steady-state problem of a record: the `_SteadyProblem`, each sample's phase
    index, the data (samples, 2 pairs: each probe pair's x, y) in delta, and the start state (scaled) from the data
    (`guess`: a model, observed at the record's node); for a model whose record does not
    give the whole state (not `output_is_state`: an `FERotor`), from a simulation at the guess
    with the hard law `contact` (default `HardContact()`; `FE_SETTLE` revolutions,
    `periodic_orbit`'s `settled_state`)."""
    orbit = as_record(orbit)
    tau = np.asarray(orbit.tau)
    end = TWO_PI * period
    phase = np.mod(tau, end)
    # Samples on a pulse read 0, not end - ulp.
    phase = np.where(end - phase < 1e-12 * end, 0.0, phase)
    phases, index = np.unique(np.round(phase, 12), return_inverse=True)
    delta = float(guess.clearance)
    data = orbit.xy / delta
    problem = _SteadyProblem(
        guess=guess,
        speed=orbit.speed,
        phases=jnp.asarray(phases),
        rtol=jnp.asarray(float(rtol)),
        atol=jnp.asarray(float(atol)),
        phase0=jnp.asarray(float(phase0)),
        offset0=jnp.asarray(np.asarray(offset0, dtype=np.float64) / delta),
        fit=fit,
        solver=solver,
        max_steps=int(max_steps),
        period=int(period),
        observe=jnp.asarray(observation_matrix(guess, orbit.nodes)),
    )
    if guess.output_is_state:
        z0 = _start_state(tau, data, end) - _offset_state(offset0, delta)
    else:
        law = HardContact() if contact is None else contact
        settled = settled_state(guess, orbit.speed, int(period), law, FE_SETTLE)
        z0 = np.full(guess.state_size, np.nan) if settled is None else np.asarray(settled) / delta
    return SteadySetup(problem, index, data, z0)


def output_matrix(guess: AbstractModel, nodes=(None,)) -> np.ndarray:
    """The probe pairs' nodes' $(u_x, u_x', u_y, u_y') = H_4 s$ of a whole state $s$ of the
    model: $H_4$ (4 pairs, state size), four rows a node of `nodes` (None: the node `guess`
    is observed at); `output` is linear in the state."""
    size = guess.state_size
    blocks = []
    for node in nodes:
        seen = guess if node is None else guess.observed_at(node)
        unit = np.asarray(seen.output(np.eye(size))) - np.asarray(seen.output(np.zeros(size)))
        blocks.append(unit.T)
    return np.concatenate(blocks)


def observation_matrix(guess: AbstractModel, nodes=(None,)) -> np.ndarray:
    """The probe pairs' observed $(u_x, u_y) = H s$ of a whole state $s$: $H$ (2 pairs,
    state size), the rows of each node's `output` components 0 and 2 (the state's
    components 0 and 2 for the two-DOF rotor)."""
    rows = output_matrix(guess, nodes)
    return rows[np.concatenate([[4 * k, 4 * k + 2] for k in range(len(nodes))])]


def _offset_state(offset, delta):
    o = np.asarray(offset, dtype=np.float64) / delta
    return np.array([o[0], 0.0, o[1], 0.0])


def _start_state(tau, data, end, half: int = 3) -> np.ndarray:
    """The record's state (scaled) at the pulses $\\tau \\equiv 0 \\pmod{end}$: a cubic in
    the phase through every sample within `half` sampling intervals of a pulse."""
    h = float(np.median(np.diff(tau)))
    wrapped = np.mod(tau + 0.5 * end, end) - 0.5 * end
    near = np.abs(wrapped) <= (half + 0.5) * h
    state = []
    for k in range(2):
        coef = np.polyfit(wrapped[near], data[near, k], 3)
        state += [coef[-1], coef[-2]]
    return np.array(state)


class OrbitEvaluations:
    """What the steady fits' evaluations share (`SteadyEvaluations`, the frequency-domain
    `HarmonicEvaluations`): the unknowns, the probe offset's columns of the Jacobian, the
    histories and the progress bar, and `residual`, `residual_and_jacobian` and `record`
    on top of a subclass's `evaluate(x)` -> (r, J over the free unknowns, ok, ...), which
    keeps its last result in `cache` as (r, J, ok, orbit, its matrix, theta, dz/dtheta),
    and its `accept(orbit, matrix, theta, dz)`.

    `free`: the indices of the scaled unknowns being optimised (all but those a profile
    holds); `template`: the full unknowns, the held ones at their values; `z0`: the first
    orbit (a fixed point, or coefficients); `fit`: the unknowns' names; `pairs`: the
    record's probe pairs. `progress`: None, or a (tqdm bar, stage label) pair that each
    accepted step updates."""

    failure = "the periodic orbit was not found"

    def __init__(self, fit, pairs: int, z0, template, free=None, progress=None):
        self.template = np.asarray(template, dtype=np.float64)
        self.free = np.arange(self.template.size) if free is None else np.asarray(free)
        self.z = np.asarray(z0, dtype=np.float64)
        # The accepted point's unknowns and dz/dtheta there: a Newton start predicted to
        # first order for the next evaluation.
        self.accepted, self.dz = None, None
        labels = unknown_labels(fit)
        self.p = len(labels)
        offsets = np.zeros((2, self.p))
        if "probe_offset_x" in labels:
            i = labels.index("probe_offset_x")
            offsets[0, i] = offsets[1, i + 1] = 1.0
        # Every probe pair reads the stator centre's offset alike.
        self.pairs = pairs
        self.offset_columns = np.tile(offsets, (pairs, 1))
        self.revolutions = 0.0
        self.cache: dict = {}
        self.loss_history: list[float] = []
        self.value_history: list[np.ndarray] = []
        self.revolution_history: list[float] = []
        self.bar, self.stage = progress if progress is not None else (None, "")

    def theta(self, x) -> np.ndarray:
        theta = self.template.copy()
        theta[self.free] = x
        return theta

    def evaluate(self, x):
        raise NotImplementedError

    def accept(self, orbit, matrix, theta, dz):
        """Keep an accepted step's orbit as the next evaluations' start."""
        self.z, self.accepted, self.dz = orbit, theta, dz

    def residual(self, x):
        r, _, ok = self.evaluate(x)[:3]
        return r, ok

    def residual_and_jacobian(self, x):
        return self.evaluate(x)[:3]

    def record(self, x, loss):
        """An accepted step: the next evaluations start Newton from its orbit."""
        if self.evaluate(x)[2]:
            _, _, _, orbit, matrix, theta, dz = self.cache[
                np.asarray(x, dtype=np.float64).tobytes()
            ]
            self.accept(orbit, matrix, theta, dz)
        self.loss_history.append(loss)
        self.value_history.append(self.theta(np.asarray(x)))
        self.revolution_history.append(self.revolutions)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{self.stage}, loss {loss:.4g}", refresh=False)


class SteadyEvaluations(OrbitEvaluations):
    """The residuals of one steady-state fit: each evaluation solves for the fixed point
    (warm-started from the last accepted one) and returns the residuals and their
    Jacobian by the implicit function theorem (module docstring). `OrbitEvaluations`'
    interface, the one the multiple-shooting evaluations have too; `monodromy`: the
    accepted fixed point's."""

    failure = (
        "the periodic orbit was not found (Newton's method did not converge, the orbit "
        "near the record's state is unstable even after settling, or a solve failed: "
        "step budget of max_steps, divergence)"
    )

    def __init__(self, problem, index, data, contact, z0, template, free=None, *, progress=None):
        pairs = np.shape(problem.observe)[0] // 2
        super().__init__(problem.fit, pairs, z0, template, free, progress)
        self.problem, self.index, self.data, self.contact = problem, index, data, contact
        self.monodromy = None

    def accept(self, orbit, matrix, theta, dz):
        super().accept(orbit, matrix, theta, dz)
        self.monodromy = matrix

    def solve(self, theta, z):
        """The stable fixed point near `z`: (z*, ys, d ys/d theta, d ys/d z) at it, or None.

        Newton's method from `z`; when it ends on an unstable orbit (a Floquet multiplier
        outside the unit circle: a period-doubled attractor's parent orbit, say), the map
        is iterated `SETTLE` times from `z`, as the machine itself would settle, and
        Newton's method is run again from there. An orbit still unstable is no model of a
        record (None)."""
        start = z
        for attempt in range(2):
            solved = self._newton(theta, z)
            if solved is not None and np.max(np.abs(np.linalg.eigvals(solved[3][-1]))) < 1.0:
                return solved
            if attempt == 0:
                # Newton's method diverged or found an unstable orbit: a start near the
                # contact boundary (a record's noisy state at the pulses) can leave the
                # orbit's basin of Newton convergence, never the attractor's.
                z = self._settle(theta, start)
                if z is None:
                    return None
        return None

    def _settle(self, theta, z, times=None):
        """`z` after `times` (default `SETTLE`) applications of the k-revolution map (None
        on a failure)."""
        times = SETTLE if times is None else times
        out = _advance(
            self.problem, jnp.asarray(theta), jnp.asarray(z), self.contact, jnp.asarray(times)
        )
        self.revolutions += self.problem.period * times
        z, ok = (np.asarray(a) for a in out)
        return z if bool(ok) else None

    def _newton(self, theta, z):
        """Newton's method for the fixed point from `z`: (z*, ys, d ys/d theta,
        d ys/d z) at it, or None when it fails."""
        problem, contact = self.problem, self.contact
        theta_j = jnp.asarray(theta)
        eye = np.eye(z.size)
        last = math.inf
        for _ in range(NEWTON_STEPS + 1):
            out = _linearise(problem, theta_j, jnp.asarray(z), contact)
            self.revolutions += problem.period * (5 + self.p)
            ys, j_theta, j_z, ok = (np.asarray(a) for a in out)
            if not bool(ok):
                return None
            g = ys[-1] - z
            residual = float(np.max(np.abs(g)))
            # Converged; or stalled at the map's own accuracy (a law whose force is not
            # twice differentiable at the kink, Hertz's, moves the discretised map by
            # about the tolerance from one start to the next).
            if residual <= NEWTON_TOL or (residual <= NEWTON_FLOOR and residual > 0.5 * last):
                return z, ys, j_theta, j_z
            if residual > last and math.isfinite(last):
                return None  # diverging: leave it to the settled start
            last = residual
            try:
                step = -np.linalg.solve(j_z[-1] - eye, g)
            except np.linalg.LinAlgError:
                return None
            size = float(np.max(np.abs(step)))
            if size > NEWTON_STEP:
                step *= NEWTON_STEP / size
            z = z + step
        return None

    def evaluate(self, x):
        """(r, J over the free unknowns, ok, z*, monodromy) at free unknowns `x`."""
        key = np.asarray(x, dtype=np.float64).tobytes()
        if key in self.cache:
            return self.cache[key][:5]
        theta = self.theta(np.asarray(x, dtype=np.float64))
        z = self.z
        if self.accepted is not None:
            z = z + self.dz @ (theta - self.accepted)
        solved = self.solve(theta, z)
        if solved is None and self.accepted is not None:
            solved = self.solve(theta, self.z)
        if solved is None:
            n = self.data.size
            out = (
                np.full(n, np.nan),
                np.full((n, self.free.size), np.nan),
                False,
                None,
                None,
                None,
                None,
            )
        else:
            z, ys, j_theta, j_z = solved
            monodromy = j_z[-1]
            try:
                dz = -np.linalg.solve(monodromy - np.eye(z.size), j_theta[-1])
            except np.linalg.LinAlgError:
                dz = np.full((z.size, self.p), np.nan)
            j_orbit = j_theta[:-1] + np.einsum("nab,bp->nap", j_z[:-1], dz)
            _, offset = nuisance_values(
                jnp.asarray(theta), self.problem.fit, self.problem.phase0, self.problem.offset0
            )
            observe = np.asarray(self.problem.observe)
            model = ys[:-1][self.index] @ observe.T
            r = (model - (self.data - np.tile(np.asarray(offset), self.pairs))).ravel()
            observed = np.einsum("ba,nap->nbp", observe, j_orbit[self.index])
            jac = (observed + self.offset_columns).reshape(r.size, -1)
            ok = bool(np.all(np.isfinite(jac)))
            out = (r, jac[:, self.free], ok, z, monodromy, theta, dz)
        self.cache = {key: out}
        return out[:5]

    def screen(self, x) -> float:
        """The loss $\\frac12\\|r\\|^2$ of a candidate after one Newton step from the
        start state (inf where a solve fails): enough to rank candidates, at two solves.
        A start the linearisation does not reach (a first step longer than `SCREEN_STEP`)
        is settled by `SCREEN_SETTLE` applications of the map first."""
        theta = jnp.asarray(self.theta(np.asarray(x, dtype=np.float64)))

        def newton_step(z):
            ys, j_z = self._map(theta, z)
            if ys is None:
                return None
            try:
                return -np.linalg.solve(j_z - np.eye(z.size), ys[-1] - z)
            except np.linalg.LinAlgError:
                return None

        z = self.z
        step = newton_step(z)
        if step is not None and np.max(np.abs(step)) > SCREEN_STEP:
            z = self._settle(theta, z, SCREEN_SETTLE)
            step = None if z is None else newton_step(z)
        if step is None:
            return math.inf
        ys, _ = self._map(theta, z + step)
        if ys is None:
            return math.inf
        _, offset = nuisance_values(
            theta, self.problem.fit, self.problem.phase0, self.problem.offset0
        )
        observed = ys[:-1][self.index] @ np.asarray(self.problem.observe).T
        r = observed - (self.data - np.tile(np.asarray(offset), self.pairs))
        return 0.5 * float(np.sum(r * r))

    def _map(self, theta, z):
        """The orbit from `z` (its last row $P^k(z)$) and the monodromy there, or
        (None, None) when the solve fails."""
        out = _linearise(self.problem, jnp.asarray(theta), jnp.asarray(z), self.contact)
        self.revolutions += self.problem.period * (5 + self.p)
        ys, _, j_z, ok = (np.asarray(a) for a in out)
        return (ys, j_z[-1]) if bool(ok) else (None, None)
