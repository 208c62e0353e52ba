r"""Multiple shooting of a record: the windows, their residuals and Jacobian.

The record is split into windows of a few revolutions. Each window is integrated
(Eqs. 12-13, all windows at once with `vmap`) from its own initial state, which is a free
variable: displacements start from the data, velocities (not measured) from a local
polynomial fit of the data. The residual vector holds the misfit at every sample,
$(H s_{model} - u_{measured})/\delta$ ($H$ the observed $(u_x, u_y)$ of the state $s$:
its components 0 and 2 for the two-DOF rotor), and the mismatch at every join between windows
(the whole end state of window $j$ minus the start state of window $j+1$, over $\delta$,
times a weight).
A single long trajectory would not do for chaotic data: its sensitivity to parameters
grows like $e^{\lambda t}$ with the largest Lyapunov exponent $\lambda > 0$, and so do its
gradients; within a window of a few revolutions the growth is modest.

**Derivatives.** Residuals are differentiated through diffrax and the smoothed contact law
(`SmoothContact`; the hard law's kink would make the Jacobian discontinuous). Each window
depends only on the parameters and its own initial state, so its Jacobian takes
`len(fit)` + the state's size forward-mode tangents (`diffrax.ForwardMode`), whatever the
number of windows.
The hard law may still be the final stage (`contact=HardContact()`, `anneal=()` from a close
start): its forward-mode derivative exists away from grazing, and on noise-free records it
removes the small bias of the smoothed law in kc, at more iterations than the smoothed law
needs from the same start; with probe noise that bias is far below the standard errors.

**A model observed at one node of many** (an `FERotor`, `identify(node=)`). A window's
state is the model's whole state (`state_size` entries); the record gives only the node's
$m = (u_x, u_x', u_y, u_y')$, $m = H_4 s$. The window states start from the guess's own
trajectory corrected to the record (`tracked_states`): window 0 from the static state,
each later one from the end of the one before integrated at the guess, each start moved by
the least-norm change $H_4^+(m - H_4 s)$ that gives the node its measured state, as an
observer would. The hidden part (the null space of $H_4$) is then refined with the
parameters held at the guess (`refined_states`: `FE_REFINE` Levenberg-Marquardt steps on
the data and join rows), the node's own state kept as measured: refining it too at the
guess's wrong parameters fits the windows to the wrong model, and for the one-node rotor
(whose node state is its whole state) started the joint fit in another minimum. The first
window's hidden state is seen by the record only through its weak effect on that window's
samples and end state (the heavily damped modes of the other nodes' slopes); unanchored
it drifts in those directions until a solve fails, so it is pulled toward its start by
anchor rows of weight `ANCHOR_WEIGHT` (`ShootingProblem.anchor`), at the price of a small
bias (measured on the exact record of five revolutions at a bearing probe of a three-node
rotor: 1.3e-5 relative in kc, 1.2e-4 in mu; with 1 % probe noise the standard errors are
1.4 % and 6.6 %).

**Stages.** The smoothing width is annealed toward the hard law over a few stages
(`annealing_stages`), each warm-started from the last: a wide law lets the gradient see
contacts that a trajectory narrowly misses.
"""

import dataclasses
import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._analysis._orbit import Orbit
from .._custom_types import Array, Float
from .._integrate._diffeqsolve import Span, integrate
from .._integrate._settings import Integration
from .._integrate._solve import default_solver
from .._model._contact import AbstractContact, SmoothContact
from .._model._interface import AbstractModel
from ._record import as_record
from ._steady import observation_matrix, output_matrix
from ._unknowns import (
    build_contact,
    build_params,
    fitted_values,
    nuisance_values,
    unknown_labels,
)

# Levenberg-Marquardt steps on the window states alone, the parameters at the guess, that
# refine the start of a model observed at one node (`refined_states`).
FE_REFINE = 5
# The weight of the first window's hidden state's pull toward its start (per delta, next to
# one sample's misfit in delta): the record bounds it only through its weak effect on the
# first window's samples and end state, and unanchored it drifts along the directions the
# record does not see until a solve fails.
ANCHOR_WEIGHT = 1e-4
# A window's solve fails on step budget, integrator failure or divergence beyond the bound.
SOLVE_FAILED = (
    "a window's solve failed (step budget of max_steps, integrator failure, or divergence: "
    "the deflection left the bound max(100 delta, 10 |static deflection|), e.g. a record in "
    "the wrong unit)"
)


def _initial_velocity(tau: np.ndarray, u: np.ndarray, index: int, half: int = 3) -> float:
    """du/dtau at a sample from a local cubic fit over +-`half` samples (robust to probe
    noise)."""
    lo, hi = max(0, index - half), min(u.size, index + half + 1)
    if hi - lo < 5:
        lo, hi = max(0, hi - 5), min(u.size, lo + 5)
    coef = np.polyfit(tau[lo:hi] - tau[index], u[lo:hi], 3)
    return float(coef[-2])


class ShootingProblem(eqx.Module):
    """The multiple-shooting residual of one record; traced pieces are fields."""

    guess: AbstractModel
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
    # The imbalance phase (rad) and the probe offset (in delta): the start, or the given
    # values where not fitted.
    phase0: Float[Array, ""] = 0.0
    offset0: Float[Array, " 2"] = (0.0, 0.0)
    # The observed (x, y) of each probe pair as rows of a linear map of the whole state
    # (2 pairs, state size): components 0 and 2 for the two-DOF rotor, an FERotor's probe
    # pairs' nodes' (x, y).
    observe: Float[Array, "pairs2 state"] = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0))
    # The two state components `observe` selects where its rows are unit vectors (the
    # two-DOF rotor's 0 and 2), read by slicing; None where (x, y) combine components.
    components: tuple[int, int] | None = eqx.field(static=True, default=(0, 2))
    # A model observed at one node of many: the anchor rows of the first window's hidden
    # state, `ANCHOR_WEIGHT` times its components outside the node's output map (hidden,
    # state), and the start they pull toward (`tracked_states`); None where the record
    # gives the whole state.
    anchor: Float[Array, "hidden state"] | None = None
    anchor_state: Float[Array, " state"] | None = None
    # The node of each probe pair (`Record.nodes`; None: the node `guess` is observed at).
    nodes: tuple = eqx.field(static=True, default=(None,))

    @property
    def state_size(self) -> int:
        """The length of a window's state, the model's `state_size`."""
        return np.shape(self.observe)[1]

    def observed(self, a, trailing: int = 0):
        """The observed $(u_x, u_y)$ of states `a` whose state axis is the one before the
        `trailing` last: the `components` where `observe` selects two (sliced), $H a$
        otherwise."""
        if self.components is not None:
            i, j = self.components
            return a[(..., slice(i, j + 1, j - i)) + (slice(None),) * trailing]
        axis = a.ndim - 1 - trailing
        return jnp.moveaxis(
            jnp.tensordot(jnp.asarray(self.observe), jnp.moveaxis(a, axis, 0), axes=1), 0, axis
        )

    def window(self, theta, z, taus, contact):
        """One window from scaled initial state `z` (state / delta): states / delta."""
        params = build_params(theta, self.guess, self.fit)
        contact = build_contact(theta, contact, self.fit)
        phase, _ = nuisance_values(theta, self.fit, self.phase0, self.offset0)
        delta = self.guess.clearance
        settings = Integration(contact, self.solver, self.rtol, self.atol, self.max_steps)
        sol, code = integrate(
            params.with_imbalance_phase(phase),
            settings,
            self.speed,
            z * delta,
            Span(taus[0], taus[-1]),
            diffrax.SaveAt(ts=taus),
        )
        ok = code == 0
        return sol.ys / delta, (sol.ys, ok)

    def residual_parts(self, ys, z, theta):
        """Data rows (windows, points, 2) and join rows (windows - 1, state size) from
        window states: the model's observed (x, y) against the measured displacements less
        the probe offset."""
        _, offset = nuisance_values(theta, self.fit, self.phase0, self.offset0)
        offset = jnp.tile(offset, len(self.nodes))  # every pair reads the stator centre alike
        data = (self.observed(ys) - (self.data - offset)) * self.mask[..., None]
        joins = (ys[:-1, -1, :] - z[1:]) * self.join_weight
        return data, joins

    def residual(self, x, contact):
        p = len(unknown_labels(self.fit))
        theta, z = x[:p], x[p:].reshape(-1, self.state_size)
        ys, (_, ok) = jax.vmap(self.window, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        data, joins = self.residual_parts(ys, z, theta)
        r = jnp.concatenate([data.ravel(), joins.ravel(), *self.anchor_rows(z)])
        return jnp.where(jnp.all(ok), r, jnp.nan), jnp.all(ok)

    def anchor_rows(self, z) -> list:
        """The first window's anchor rows (`anchor`), as a list of none or one array."""
        if self.anchor is None:
            return []
        return [self.anchor @ (z[0] - self.anchor_state)]

    def residual_and_jacobian(self, x, contact):
        labels = unknown_labels(self.fit)
        p, s = len(labels), self.state_size
        theta, z = x[:p], x[p:].reshape(-1, s)
        jac = jax.jacfwd(self.window, argnums=(0, 1), has_aux=True)
        (j_theta, j_z), (states, ok) = jax.vmap(jac, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        ys = states / self.guess.clearance
        data, joins = self.residual_parts(ys, z, theta)
        r = jnp.concatenate([data.ravel(), joins.ravel(), *self.anchor_rows(z)])
        w = self.windows
        eye = jnp.eye(w)
        # Data rows: a window's samples see theta and their own window's state only; the
        # probe offset (scaled: in delta) enters them with unit derivative.
        j_theta_xy = self.observed(j_theta, trailing=1)
        if "probe_offset" in self.fit:
            i = labels.index("probe_offset_x")
            unit = jnp.zeros((2, p)).at[0, i].set(1.0).at[1, i + 1].set(1.0)
            j_theta_xy = j_theta_xy + jnp.tile(unit, (len(self.nodes), 1))
        jd_theta = j_theta_xy * self.mask[..., None, None]
        jd_z = self.observed(j_z, trailing=1) * self.mask[..., None, None]
        rows = jd_theta.shape[1] * jd_theta.shape[2]
        jd = jnp.concatenate(
            [
                jd_theta.reshape(w * rows, p),
                jnp.einsum("jrk,jl->jrlk", jd_z.reshape(w, rows, s), eye).reshape(w * rows, w * s),
            ],
            axis=1,
        )
        # Join rows: end of window j (theta, z_j) minus start of window j + 1.
        je_theta = j_theta[:-1, -1] * self.join_weight
        je_z = j_z[:-1, -1] * self.join_weight
        shift = jnp.eye(w)[:-1]
        blocks = jnp.einsum("jab,jl->jalb", je_z, shift) - self.join_weight * jnp.einsum(
            "ab,jl->jalb", jnp.eye(s), jnp.eye(w, k=1)[:-1]
        )
        jj = jnp.concatenate([je_theta.reshape(-1, p), blocks.reshape((w - 1) * s, w * s)], axis=1)
        parts = [jd, jj]
        if self.anchor is not None:
            # Anchor rows: the first window's hidden state, nothing else.
            k = self.anchor.shape[0]
            parts.append(
                jnp.concatenate([jnp.zeros((k, p)), self.anchor, jnp.zeros((k, (w - 1) * s))], 1)
            )
        jacobian = jnp.concatenate(parts, axis=0)
        ok = jnp.all(ok) & jnp.all(jnp.isfinite(jacobian))
        return jnp.where(ok, r, jnp.nan), jacobian, ok

    @property
    def windows(self) -> int:
        return self.taus.shape[0]


@eqx.filter_jit
def shooting_residual(problem, x, contact):
    return problem.residual(x, contact)


@eqx.filter_jit
def shooting_residual_and_jacobian(problem, x, contact):
    return problem.residual_and_jacobian(x, contact)


class Tally:
    """What one start's fit has integrated and accepted, over all its stages: the
    revolutions, the history of accepted steps, and the progress bar they update."""

    def __init__(self, bar=None):
        self.bar = bar
        self.revolutions = 0.0
        self.loss_history: list[float] = []
        self.value_history: list[np.ndarray] = []
        self.revolution_history: list[float] = []

    def charge(self, revolutions: float) -> None:
        """Count `revolutions` more integrated."""
        self.revolutions += revolutions

    def accept(self, loss: float, values: np.ndarray, stage: str) -> None:
        """An accepted step: its loss and fitted values, and the revolutions until then."""
        self.loss_history.append(loss)
        self.value_history.append(values)
        self.revolution_history.append(self.revolutions)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{stage}, loss {loss:.4g}", refresh=False)


class ShootingEvaluations:
    """The residual evaluations of one stage of a fit: the problem at the stage's contact
    law, counted in the `Tally` the stages of one start share (`at` gives the next
    stage's evaluations, with the same tally)."""

    failure = SOLVE_FAILED

    def __init__(
        self,
        problem: ShootingProblem,
        window_revs: float,
        contact: AbstractContact | None = None,
        stage: str = "",
        tally: Tally | None = None,
    ):
        self.problem, self.window_revs = problem, window_revs
        self.contact, self.stage = contact, stage
        self.tally = Tally() if tally is None else tally
        self.tangents = 1 + len(unknown_labels(problem.fit)) + problem.state_size

    def at(self, contact: AbstractContact, stage: str) -> "ShootingEvaluations":
        """The evaluations of the same problem at another stage's law, the tally shared."""
        return ShootingEvaluations(self.problem, self.window_revs, contact, stage, self.tally)

    @property
    def revolutions(self) -> float:
        return self.tally.revolutions

    @property
    def loss_history(self) -> list[float]:
        return self.tally.loss_history

    @property
    def value_history(self) -> list[np.ndarray]:
        return self.tally.value_history

    @property
    def revolution_history(self) -> list[float]:
        return self.tally.revolution_history

    def charge(self, revolutions: float) -> None:
        """Count `revolutions` more integrated (a screen, a line search)."""
        self.tally.charge(revolutions)

    def residual(self, x):
        r, ok = shooting_residual(self.problem, jnp.asarray(x), self.contact)
        self.tally.charge(self.window_revs)
        return np.asarray(r), bool(ok)

    def residual_and_jacobian(self, x):
        r, jac, ok = shooting_residual_and_jacobian(self.problem, jnp.asarray(x), self.contact)
        self.tally.charge(self.window_revs * self.tangents)
        return np.asarray(r), np.asarray(jac), bool(ok)

    def record(self, x, loss):
        p = len(unknown_labels(self.problem.fit))
        problem = self.problem
        values = fitted_values(x[:p], problem.guess, problem.fit, problem, self.contact)
        self.tally.accept(loss, values, self.stage)


def reseed(x, r, p, windows, n_data, join_weight, factor=3.0):
    """Restart windows stuck in a local minimum from their predecessor's end state.

    A window whose misfit is `factor` times the median window's has usually missed or
    gained a contact event that the smoothed law gives no gradient to undo. When its
    predecessor fits, that predecessor's end state (recovered from the join residual) is a
    start on the measured trajectory.

    Returns (x, whether any window was restarted).
    """
    misfit = np.sqrt(np.mean(r[:n_data].reshape(windows, -1) ** 2, axis=1))
    stuck = misfit > factor * np.median(misfit)
    z = x[p:].reshape(windows, -1).copy()
    ends = r[n_data:].reshape(windows - 1, z.shape[1]) / join_weight + z[1:]
    reseeded = False
    for j in range(1, windows):
        if stuck[j] and not stuck[j - 1]:
            z[j] = ends[j - 1]
            reseeded = True
    return np.concatenate([x[:p], z.ravel()]), reseeded


def shooting_windows(orbit: Orbit, window_revolutions: float) -> tuple[int, int]:
    """Samples a shooting window and the number of windows; a record too short for two
    windows raises `ValueError`."""
    per_window = max(2, int(round(window_revolutions * orbit.samples_per_revolution)))
    windows = (np.asarray(orbit.tau).size - 1) // per_window
    if windows < 2:
        raise ValueError(
            f"identify: the record ({orbit.revolutions:.3g} revolutions) must hold at least "
            f"two windows of window_revolutions={window_revolutions}"
        )
    return per_window, windows


def shooting_problem(orbit, guess, fit, run):
    """The multiple-shooting problem of a record: windows, data, starting window states.

    `run`: a `Run`, or anything with the fields read here (`window_revolutions`,
    `join_weight`, `rtol`, `atol`, `solver`, `max_steps`, `phase0`, `offset0`).

    Returns (problem, z0, index, mask, window_revs): the `ShootingProblem`, the starting
    scaled states (windows, state size), the sample index of each window point, the data
    mask, and the revolutions one residual evaluation integrates.
    """
    orbit = as_record(orbit)
    # Windows of a whole number of samples, sharing their end samples.
    tau = np.asarray(orbit.tau)
    delta = float(guess.clearance)
    per_window, windows = shooting_windows(orbit, run.window_revolutions)
    index = per_window * np.arange(windows)[:, None] + np.arange(per_window + 1)[None, :]
    mask = np.ones(index.shape)
    mask[:-1, -1] = 0.0  # the shared end sample belongs to the next window
    data = orbit.xy[index] / delta
    pairs = len(orbit.pairs)
    measured = np.zeros((windows, 4 * pairs))
    # The cubic fit spans about 1/16 of a revolution (3 samples at 64 a revolution): at
    # finer sampling a fixed number of samples would amplify the probe noise.
    half = max(3, round(orbit.samples_per_revolution / 32))
    for i, pair in enumerate(orbit.pairs):
        x_meas, y_meas = np.asarray(pair.x), np.asarray(pair.y)
        for j in range(windows):
            k = index[j, 0]
            measured[j, 4 * i : 4 * i + 4] = [
                x_meas[k],
                _initial_velocity(tau, x_meas, k, half),
                y_meas[k],
                _initial_velocity(tau, y_meas, k, half),
            ]
    measured /= delta
    offset0 = np.asarray(run.offset0, dtype=np.float64) / delta
    measured[:, 0::4] -= offset0[0]
    measured[:, 2::4] -= offset0[1]
    observe = observation_matrix(guess, orbit.nodes)
    problem = ShootingProblem(
        guess=guess,
        speed=orbit.speed,
        taus=jnp.asarray(tau[index]),
        data=jnp.asarray(data),
        mask=jnp.asarray(mask),
        join_weight=jnp.asarray(float(run.join_weight)),
        rtol=jnp.asarray(float(run.rtol)),
        atol=jnp.asarray(float(run.atol)),
        fit=fit,
        solver=default_solver() if run.solver is None else run.solver,
        max_steps=int(run.max_steps * math.ceil(run.window_revolutions)),
        phase0=jnp.asarray(float(run.phase0)),
        offset0=jnp.asarray(offset0),
        observe=jnp.asarray(observe),
        components=_components(observe),
        nodes=orbit.nodes,
    )
    window_revs = windows * per_window / orbit.samples_per_revolution
    if guess.output_is_state:
        z0 = measured  # the record gives the whole state (the two-DOF rotor's disc)
    else:
        law = annealing_stages(run.contact, run.anneal)[0][0]
        z0 = tracked_states(problem, measured, law)
        hidden = _hidden_basis(guess, orbit.nodes)
        if hidden.shape[1]:
            problem = dataclasses.replace(
                problem,
                anchor=jnp.asarray(ANCHOR_WEIGHT * hidden.T),
                anchor_state=jnp.asarray(z0[0]),
            )
        z0 = refined_states(problem, z0, law, FE_REFINE)
    return problem, z0, index, mask, window_revs


def _components(observe: np.ndarray) -> tuple[int, int] | None:
    """The two state components the rows of `observe` select, ascending, where each row is
    a unit vector; None otherwise (several probe pairs among them)."""
    if len(observe) != 2:
        return None
    picked = []
    for row in observe:
        nonzero = np.flatnonzero(row)
        if nonzero.size != 1 or row[nonzero[0]] != 1.0:
            return None
        picked.append(int(nonzero[0]))
    i, j = picked
    return (i, j) if i < j else None


def _hidden_basis(guess, nodes=(None,)) -> np.ndarray:
    """An orthonormal basis (state, hidden) of the states the probe pairs' nodes' $(u_x,
    u_x', u_y, u_y')$ do not see: the null space of their output map."""
    _, sv, vt = np.linalg.svd(output_matrix(guess, nodes))
    return vt[int(np.sum(sv > 1e-12 * sv[0])) :].T


def tracked_states(problem: ShootingProblem, measured, contact) -> np.ndarray:
    r"""Window states (scaled) of a model observed at one node, whose record does not give
    the hidden states: the guess's trajectory corrected at each window's start to the
    measured node state.

    Window 0 starts from `initial_state()` (the static deflection); each later one from the
    end of the one before, integrated at the guess with `contact`. Each start $s$ is
    corrected by the least-norm change that gives the node the `measured` $(u_x, u_x',
    u_y, u_y')/\delta$ (windows, 4): $s + H^+(m - H s)$, $H$ the node's output map. The
    hidden states so follow the model driven by the record, as an observer's would.
    """
    guess = problem.guess
    out = output_matrix(guess, problem.nodes)
    pinv = np.linalg.pinv(out)
    theta = jnp.zeros(len(unknown_labels(problem.fit)))
    window = eqx.filter_jit(problem.window)
    z = np.asarray(guess.initial_state()) / float(guess.clearance)
    states = []
    for j in range(problem.windows):
        z = z + pinv @ (measured[j] - out @ z)
        states.append(z)
        if j + 1 < problem.windows:
            ys, (_, ok) = window(theta, jnp.asarray(z), problem.taus[j], contact)
            end = np.asarray(ys[-1])
            z = end if bool(ok) and np.all(np.isfinite(end)) else z
    return np.stack(states)


def refined_states(problem: ShootingProblem, z0, contact, iterations: int) -> np.ndarray:
    r"""Window states whose hidden part is refined with the parameters held at the guess:
    `iterations` Levenberg-Marquardt steps on the whole residual (data and join rows) in
    the components of each window's state that the observed node's $(u_x, u_x', u_y,
    u_y')$ does not see (the null space of its output map $H$), each step accepted where
    it lowers $\|r\|^2$. The node's own state stays the measured one: at the guess's wrong
    parameters, moving it too would fit the windows to the wrong model and may start the
    joint fit in another minimum. A model whose node state is its whole state (the
    Jeffcott rotor's one node) keeps `z0`."""
    hidden = _hidden_basis(problem.guess, problem.nodes)
    if hidden.shape[1] == 0 or iterations == 0:
        return np.asarray(z0)
    p = len(unknown_labels(problem.fit))
    windows = problem.windows
    z0 = np.asarray(z0, dtype=np.float64)

    def evaluate(w):
        z = z0 + w @ hidden.T
        x = jnp.asarray(np.concatenate([np.zeros(p), z.ravel()]))
        r, jac, ok = shooting_residual_and_jacobian(problem, x, contact)
        jac = np.asarray(jac)[:, p:].reshape(-1, windows, hidden.shape[0]) @ hidden
        return np.asarray(r), jac.reshape(jac.shape[0], -1), bool(ok)

    w = np.zeros((windows, hidden.shape[1]))
    r, jac, ok = evaluate(w)
    if not ok:
        return z0
    loss, damping = float(r @ r), 1e-3
    for _ in range(iterations):
        a, g = jac.T @ jac, jac.T @ r
        step = -np.linalg.solve(a + damping * np.diag(np.diag(a) + 1e-12), g)
        trial = w + step.reshape(w.shape)
        r_new, jac_new, ok = evaluate(trial)
        if ok and float(r_new @ r_new) < loss:
            w, r, jac, loss = trial, r_new, jac_new, float(r_new @ r_new)
            damping = max(damping / 10, 1e-9)
        else:
            damping *= 10
    return z0 + w @ hidden.T


def annealing_stages(contact: AbstractContact, anneal) -> tuple[list[AbstractContact], list[float]]:
    """The contact law of each stage and its width (0 for the hard law): the `anneal`
    widths wider than the final law's, then the final law. Every stage smooths the same
    hard law (`contact` itself, or the law `SmoothContact` wraps) by `SmoothContact`."""
    final_width = getattr(contact, "width", None)
    hard = contact.law if isinstance(contact, SmoothContact) else contact
    widths = [float(w) for w in anneal if final_width is None or float(w) > float(final_width)]
    stages: list[AbstractContact] = [SmoothContact(jnp.asarray(w), hard) for w in widths]
    if isinstance(contact, SmoothContact):
        stages.append(SmoothContact(jnp.asarray(float(contact.width)), hard))
        widths.append(float(contact.width))
    else:
        stages.append(contact)
        widths.append(0.0)
    return stages, widths


class MultipleShooting(eqx.Module):
    r"""`identify`'s multiple-shooting residual of one record (`multiple_shooting`), for an
    optimiser of one's own (SciPy's `least_squares`, optimistix, a derivative-free search).

    The unknowns `x` are the scaled fitted fields (`labels`: log(value / guess) for the
    positive fields, the nuisances as offsets from their given values) followed by each
    shooting window's starting state $(u_x, u_x', u_y, u_y')/\delta$ (windows, 4),
    flattened; for an `FERotor` its whole state over delta (windows, `state_size`). The
    residual is the windows' data rows (model minus measured displacement, in delta) and
    their join rows (each window's end state minus the next one's start, times
    `join_weight`), and for an `FERotor` observed at one node of many the first window's
    anchor rows (module docstring).

    **Fields:** `x0`: the start (the guess, window states from the data); `labels`: the
    fitted unknowns' names; `window_revolutions`: the revolutions one residual evaluation
    integrates (all windows together); `contact`: the law the residual uses by default.

    Derivatives: forward mode (`residual_and_jacobian`, `jax.jacfwd`, `jax.jvp`); reverse
    mode through the windows' adaptive solves is refused by JAX with a `ValueError`.
    """

    problem: ShootingProblem
    x0: Float[Array, " unknowns"]
    contact: AbstractContact
    labels: tuple[str, ...] = eqx.field(static=True)
    window_revolutions: float = eqx.field(static=True)

    @property
    def windows(self) -> int:
        """The number of shooting windows."""
        return self.problem.windows

    def residual(self, x, contact: AbstractContact | None = None):
        """(r, ok): the residual vector at unknowns `x` (NaN where a window's solve
        failed) and whether every solve succeeded; `contact`: None for `self.contact`."""
        return shooting_residual(self.problem, jnp.asarray(x), contact or self.contact)

    def residual_and_jacobian(self, x, contact: AbstractContact | None = None):
        """(r, J, ok): the residual, its Jacobian in `x` (forward mode, block-structured
        over the windows), and whether every solve succeeded."""
        return shooting_residual_and_jacobian(self.problem, jnp.asarray(x), contact or self.contact)

    def params(self, x):
        """The guess's `RotorParams` or `FERotor` at unknowns `x` (the fitted fields set,
        the others the guess's)."""
        return build_params(
            jnp.asarray(x)[: len(self.labels)], self.problem.guess, self.problem.fit
        ).public
