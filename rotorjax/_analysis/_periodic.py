r"""Periodic orbits of the forced rotor as fixed points of the stroboscopic map.

The imbalance forcing of Eqs. (12)-(13) is $2\pi$-periodic in $\tau = n t$, so the
once-per-revolution (stroboscopic, Poincaré) map $P: x(2\pi j) \mapsto x(2\pi (j+1))$ does not
depend on $j$. A period-$k$ orbit is a fixed point of $P^k$, and because the forcing fixes the
period no phase condition is needed: Newton's method on $P^k(x) - x = 0$ in the model's whole
state (the four states of the paper's rotor; $(q, q')$, `state_size` of them, of an `FERotor`).

The Jacobian $\partial P^k/\partial x$ — the monodromy matrix, whose eigenvalues are the
Floquet multipliers — is computed by forward-mode automatic differentiation through the
integrator (`diffrax.ForwardMode`): the derivative of the discretised map, with step sizes held
fixed (diffrax stops gradients through the step-size controller), never a finite difference.

With the hard contact law the force is continuous with a jump in its slope at $r = \delta$, so
the flow is $C^1$ wherever the orbit crosses the clearance transversally and the monodromy is
well defined. At grazing, where a contact episode appears or disappears, the map stays $C^1$
but its Jacobian changes as the square root of the penetration; near there the integrator is
made to step finely around the shallow episode (`_grazing_windows`), which it could otherwise
step over.

Unknowns are scaled by the clearance ($z = x/\delta$): tolerances and residuals below are
relative to $\delta$, and the monodromy of $z$ equals that of $x$.
"""

import dataclasses

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex, Float

from .._custom_types import BoolScalar, IntScalar, Scalar, State
from .._integrate._diffeqsolve import Span, integrate
from .._integrate._settings import Integration, integration
from .._integrate._solve import TWO_PI, flow_map, simulate
from .._layout import Layout, register, scalars
from .._model._contact import AbstractContact, HardContact
from .._model._controls import set_control
from .._model._dataset import AbstractSavable
from .._model._interface import AbstractModel
from .._model._misc import check_int, check_tolerance, resolve_speed
from .._model._params import RotorParams
from .._model._rigid import as_model, each_omega_bar
from .._results import RESULTS, AbstractCodedResult

Monodromy = Float[Array, "size size"]
Multipliers = Complex[Array, " size"]

# Waveform samples per revolution used for the orbit's largest excursion (grazing test).
_SAMPLES_PER_REVOLUTION = 256


def refined_peak(r):
    """The largest value of the periodic samples `r`, refined by a parabola through the
    largest sample and its neighbours (the largest sample itself where they do not curve
    down)."""
    n = r.shape[0]
    i = jnp.argmax(r)
    r0, r1, r2 = r[(i - 1) % n], r[i], r[(i + 1) % n]
    curvature = r0 - 2.0 * r1 + r2
    safe = jnp.where(curvature < 0, curvature, -1.0)
    return jnp.where(curvature < 0, r1 - 0.125 * (r2 - r0) ** 2 / safe, r1)


def _orbit_points(
    z: State,
    params: RotorParams,
    speed: Scalar,
    settings: Integration,
    revolutions: int,
    refine=None,
):
    """The orbit's Poincaré points $P^j(z)$, j = 0..k-1 (scaled), its largest radial
    excursion $\\max r/\\delta$ over the k revolutions (sampled, refined by a parabola through
    the largest sample and its neighbours), the samples of $r/\\delta$ (256 per
    revolution, from $\\tau = 0$), whether the solve succeeded, and whether it diverged:
    a watched node's deflection beyond its bound (`model.beyond_bounds`: the rub node's, or
    each element's) at the start or during the k revolutions (the integrated state is in
    m, so the divergence event's scale is 1)."""
    n = _SAMPLES_PER_REVOLUTION * revolutions
    taus = TWO_PI * jnp.arange(n + 1) / _SAMPLES_PER_REVOLUTION
    ends = TWO_PI * jnp.arange(1, revolutions + 1, dtype=jnp.float64)
    step_ts = ends if refine is None else jnp.concatenate([ends, refine])
    settings = dataclasses.replace(
        settings, control="switching", adjoint=diffrax.RecursiveCheckpointAdjoint()
    )
    model = as_model(params)
    delta = model.clearance
    sol, _ = integrate(
        model,
        settings,
        speed,
        z * delta,
        Span(0.0, TWO_PI * revolutions, revolutions),
        diffrax.SaveAt(ts=taus),
        step_ts,
    )
    ys = sol.ys / delta
    rub = model.contact_output(ys[:-1])
    r = jnp.hypot(rub[:, 0], rub[:, 2])
    peak = refined_peak(r)
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(ys))
    beyond = model.beyond_bounds(z * delta)
    diverged = (sol.result == diffrax.RESULTS.event_occurred) | beyond
    return ys[:-1:_SAMPLES_PER_REVOLUTION], peak, r, ok & ~beyond, diverged


# Grazing windows. Where the orbit's radius has an extremum close to the clearance, a contact
# episode is shallow: it lasts about 2 sqrt(2 d) in tau for a penetration d/delta, shorter
# than the integrator's steps (~0.03) once d < 1e-4, and an adaptive step can pass over it
# unseen. The discretised map is then discontinuous there (measured on PS1 at n = 1.54,
# zeta = 0.5002: a 1e-7 move changed P(x) - x by 1.3e-5 and a multiplier from 0.12 to 1.2),
# though the true map is C^1 (the correction to it grows as d^(3/2)). Steps forced onto a
# graded grid around each such extremum resolve episodes down to d ~ 1e-8, where the
# correction is below the Newton tolerances.
_GRAZING_BAND = 0.02
# The relative spread of r/delta over an orbit below which the orbit is a circle.
_ROUND_TOLERANCE = 1e-9
_WINDOW_OFFSETS = 2e-4 * 1.3 ** np.arange(22)  # out to ~0.05 rad either side
_WINDOWS_PER_REVOLUTION = 3


def _window_size(period: int) -> int:
    return _WINDOWS_PER_REVOLUTION * period * (2 * len(_WINDOW_OFFSETS) + 1)


def _no_windows(period: int):
    # Forced steps at the end time are no-ops: the unused part of the fixed-size grid.
    return jnp.full(_window_size(period), TWO_PI * period)


def _extrema(r: np.ndarray):
    """Local extrema of the periodic samples `r` refined by parabolas: (tau, value, is_max),
    numpy."""
    n = len(r)
    r0, r2 = np.roll(r, 1), np.roll(r, -1)
    is_max = (r > r0) & (r >= r2)
    is_min = (r < r0) & (r <= r2)
    i = np.flatnonzero(is_max | is_min)
    curvature = r0[i] - 2.0 * r[i] + r2[i]
    safe = np.where(curvature != 0, curvature, 1.0)
    shift = np.where(curvature != 0, 0.5 * (r0[i] - r2[i]) / safe, 0.0)
    value = r[i] - 0.125 * (r2[i] - r0[i]) ** 2 / safe * (curvature != 0)
    tau = (i + shift) * TWO_PI / _SAMPLES_PER_REVOLUTION
    return tau % (TWO_PI * n / _SAMPLES_PER_REVOLUTION), value, is_max[i]


def contact_episodes(r: np.ndarray) -> int:
    """The number of separate contact episodes ($r > \\delta$) of the periodic samples `r`
    (r/delta): maxima above the clearance less minima above it."""
    if np.ptp(r) <= _ROUND_TOLERANCE * np.max(np.abs(r)):
        # A circular orbit (an isotropic rotor's synchronous whirl): its extrema are
        # rounding noise; it is in contact all round or nowhere.
        return int(np.all(r > 1.0))
    _, value, is_max = _extrema(r)
    episodes = int(np.sum(is_max & (value > 1.0)) - np.sum(~is_max & (value > 1.0)))
    if episodes == 0 and np.all(r > 1.0):
        return 1  # permanent contact (a full annular rub): no maximum or minimum below
    return episodes


def _grazing_windows(r: np.ndarray, period: int):
    """The forced step times around the extrema of `r` (r/delta samples over `period`
    revolutions) within `_GRAZING_BAND` of the clearance, closest first, in a fixed-size
    array; None if there are none."""
    tau, value, _ = _extrema(r)
    order = np.argsort(np.abs(value - 1.0))
    order = order[np.abs(value[order] - 1.0) < _GRAZING_BAND][: _WINDOWS_PER_REVOLUTION * period]
    if len(order) == 0:
        return None
    offsets = np.concatenate([-_WINDOW_OFFSETS[::-1], [0.0], _WINDOW_OFFSETS])
    end = TWO_PI * period
    grid = np.full(_window_size(period), end)
    times = (tau[order, None] + offsets[None, :]).ravel() % end
    grid[: len(times)] = np.where(times > 0, times, end)
    return jnp.asarray(grid)


class PeriodicOrbit(AbstractCodedResult, AbstractSavable):
    r"""A periodic orbit of the rotor: a fixed point of the `period`-fold stroboscopic map.

    **Fields:**

    - `params`, `speed`: the `RotorParams` (or `FERotor`) and shaft speed $n$ (rad/s).
    - `state`: the fixed point $x^* = P^k(x^*)$, the state at $\tau = 0$ (mod $2\pi$), shape
      `(s,)`, in the units of `simulate` (m, primes $d/d\tau$); s = 4 for `RotorParams`,
      the whole state $(q, q')$ of s = `state_size` for an `FERotor` (a start that
      `simulate(..., x0=state)` continues from).
    - `poincare`: the orbit's Poincaré points $P^j(x^*)$, j = 0..period-1, whole states,
      shape `(period, s)`; for an `FERotor`, `params.output(poincare)` gives the observed
      node's $(u_x, u_x', u_y, u_y')$ (`Response.poincare`'s columns).
    - `period`: k, the number of revolutions after which the orbit repeats.
    - `monodromy`: $\partial P^k/\partial x$ at $x^*$ (s, s), by forward-mode autodiff.
    - `multipliers`: the Floquet multipliers, eigenvalues of `monodromy` (complex, (s,)),
      sorted by decreasing modulus.
    - `max_radius`: the orbit's largest excursion $\max r/\delta$ at the rub node; above 1
      the orbit rubs.
    - `residual`: $\max|P^k(x^*) - x^*|/\delta$.
    - `success`, `result`: Newton's method converged and every integration succeeded, and
      a code that `reason` explains. A failed orbit's `state`, `monodromy` and
      `multipliers` are NaN.
    - `num_newton_steps`: Newton iterations taken.
    - `contact`: the contact law the orbit is a solution for (`periodic_orbit`'s
      `contact`).
    """

    params: RotorParams
    speed: Scalar
    state: State
    poincare: Float[Array, "period 4"]
    monodromy: Monodromy
    multipliers: Multipliers
    max_radius: Scalar
    residual: Scalar
    success: BoolScalar
    result: IntScalar
    num_newton_steps: IntScalar
    period: int = eqx.field(static=True)
    contact: AbstractContact = HardContact()

    @property
    def stable(self) -> BoolScalar:
        """All Floquet multipliers strictly inside the unit circle (linearly stable)."""
        return self.success & (jnp.max(jnp.abs(self.multipliers), axis=-1) < 1.0)

    @property
    def speed_ratio(self) -> Scalar:
        r"""$n / \bar\omega_n$, each member's against its own model's $\bar\omega_n$ when
        the result is batched (`jax.vmap`)."""
        return self.speed / each_omega_bar(self.params, jnp.shape(self.speed))

    outcomes = (
        RESULTS.successful,
        RESULTS.newton_failed,
        RESULTS.map_failed,
        RESULTS.guess_failed,
        RESULTS.diverged,
    )
    failure = "no periodic orbit found"

    def detail(self) -> str:
        return f" (residual {np.asarray(self.residual)} of the clearance)"


register(
    PeriodicOrbit,
    Layout(
        dims={
            **scalars(
                "params", "speed", "max_radius", "residual", "success", "result", "num_newton_steps"
            ),
            "state": ("component",),
            "poincare": ("revolution", "component"),
            "monodromy": ("component", "component_in"),
            "multipliers": ("multiplier",),
        },
        states=("state",),
        units={
            "state": "m",
            "poincare": "m",
            "speed": "rad/s",
            "monodromy": "1",
            "multipliers": "1",
            "max_radius": "1",
            "residual": "1",
        },
        long_names={
            "state": "fixed point of the period-fold map, state at tau = 0",
            "monodromy": "d P^k / d x at the fixed point",
            "multipliers": "Floquet multipliers",
            "max_radius": "max r / delta",
            "residual": "max |P^k(x) - x| / delta",
        },
    ),
)


def sorted_eigvals(m) -> np.ndarray:
    mu = np.linalg.eigvals(np.asarray(m))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


@eqx.filter_jit
def _linearised_map(z, value, model, speed, name, settings: Integration, period, refine):
    r"""$G = P^k(z) - z$ at control value `value`, its Jacobians $\partial G/\partial z$ and
    $\partial G/\partial$`value` by forward-mode autodiff, and whether the solve succeeded.

    One compiled kernel serves the shooting Newton iteration, the continuation's corrector and
    its event location."""

    def residual(z, value):
        p, n = set_control(model, speed, name, value)
        end, ok = flow_map(z, p, n, settings, period, refine)
        g = end - z
        return g, (g, ok)

    (jac_z, jac_value), (g, ok) = jax.jacfwd(residual, argnums=(0, 1), has_aux=True)(z, value)
    ok = ok & jnp.all(jnp.isfinite(jac_z)) & jnp.all(jnp.isfinite(jac_value))
    return g, jac_z, jac_value, ok


@eqx.filter_jit
def _orbit_points_jit(z, value, model, speed, name, settings: Integration, period, refine):
    """`_orbit_points` at control value `value`."""
    p, n = set_control(model, speed, name, value)
    return _orbit_points(z, p, n, settings, period, refine)


class MapSetup(eqx.Module):
    """Everything that fixes the stroboscopic map but the state and the control value."""

    model: AbstractModel
    speed: Scalar
    settings: Integration
    name: str | None = eqx.field(static=True)
    period: int = eqx.field(static=True)
    windows: Float[Array, " w"] | None = None

    @property
    def contact(self) -> AbstractContact:
        return self.settings.contact

    def _args(self, value):
        value = jnp.asarray(0.0 if value is None else value, dtype=jnp.float64)
        windows = _no_windows(self.period) if self.windows is None else self.windows
        return (value, self.model, self.speed, self.name, self.settings, self.period, windows)

    def with_windows(self, r=None) -> "MapSetup":
        """This map with grazing windows placed from an orbit's r/delta samples `r` (over
        `period` revolutions); None: none."""
        windows = None if r is None else _grazing_windows(np.asarray(r), self.period)
        return dataclasses.replace(self, windows=windows)

    def linearise(self, z, value=None):
        """(G, dG/dz, dG/dvalue, ok) as numpy."""
        g, jz, jv, ok = _linearised_map(jnp.asarray(z), *self._args(value))
        return np.asarray(g), np.asarray(jz), np.asarray(jv), bool(ok)

    def points(self, z, value=None):
        """(Poincaré points (period, 4) scaled, max r/delta, r/delta samples, ok) as
        numpy."""
        pts, peak, r, ok, _ = _orbit_points_jit(jnp.asarray(z), *self._args(value))
        return np.asarray(pts), float(peak), np.asarray(r), bool(ok)

    def diverged(self, z, value=None) -> bool:
        """Whether the orbit from `z` (scaled) leaves the divergence bound within `period`
        revolutions (or starts beyond it)."""
        return bool(_orbit_points_jit(jnp.asarray(z), *self._args(value))[4])

    def stability(self, jz):
        r"""(Floquet multipliers by decreasing modulus, the continuation's test functions)
        from $\partial G/\partial z$ = `jz`: the monodromy is $M$ = `jz` + I; fold
        $\det(M - I)$, period doubling $\det(M + I)$, Neimark-Sacker the bialternate
        product $\prod_{i<j}(\mu_i\mu_j - 1)$."""
        m = jz + np.eye(len(jz))
        mu = sorted_eigvals(m)
        size = len(mu)
        pairs = [mu[i] * mu[j] - 1.0 for i in range(size) for j in range(i + 1, size)]
        eye = np.eye(size)
        return mu, {
            "fold": float(np.linalg.det(m - eye)),
            "period_doubling": float(np.linalg.det(m + eye)),
            "neimark_sacker": float(np.real(np.prod(pairs))),
        }

    def accepts(self, kind: str, multipliers) -> bool:
        """Whether an event of `kind` located where the multipliers are `multipliers` is
        one: every located sign change of the monodromy's test functions is."""
        return True

    def state(self, z):
        r"""The orbit's scaled state at $\tau = 0$ from the unknowns `z`: `z` itself."""
        return z

    def unknowns(self, z, value=None):
        r"""The unknowns of the orbit through the scaled state `z` at $\tau = 0$: `z`."""
        return z

    def doubled(self, r) -> "MapSetup":
        """The period-2k map, its grazing windows from the k-period orbit's r/delta
        samples `r`."""
        doubled = dataclasses.replace(self, period=2 * self.period, windows=None)
        return doubled.with_windows(np.tile(r, 2))

    def embed_doubled(self, z):
        """The period-k unknowns `z` as the period-2k problem's: the same state."""
        return z

    def doubling_direction(self, z, value, jz):
        """The direction in the period-2k unknowns along which the doubled branch leaves a
        period-doubling point: the monodromy's eigenvector at the multiplier nearest -1."""
        mu, vecs = np.linalg.eig(jz + np.eye(len(jz)))
        return np.real(vecs[:, np.argmin(np.abs(mu + 1.0))])

    def at(self, value):
        """(model, speed) at control value `value`."""
        if value is None:
            return self.model, self.speed
        return set_control(self.model, self.speed, self.name, jnp.asarray(value))


def _newton(setup: MapSetup, z, value, tol: float, max_iterations: int):
    """Newton's method on $P^k(z) - z = 0$ at fixed control value.

    **Returns:** (z, monodromy, residual, converged, iterations), numpy."""
    z = np.asarray(z, dtype=np.float64)
    eye = np.eye(z.size)
    for iteration in range(max_iterations + 1):
        g, jz, _, ok = setup.linearise(z, value)
        if not ok:
            return z, np.full_like(eye, np.nan), np.nan, False, iteration
        residual = float(np.max(np.abs(g)))
        if residual <= tol:
            return z, jz + eye, residual, True, iteration
        if iteration == max_iterations:
            break
        try:
            dz = -np.linalg.solve(jz, g)
        except np.linalg.LinAlgError:
            break
        dz_norm = float(np.max(np.abs(dz)))
        # A step longer than the clearance leaves the region where the linearisation means
        # anything; shorten it rather than jump across the phase space.
        if dz_norm > 0.5:
            dz *= 0.5 / dz_norm
        z = z + dz
    return z, jz + eye, residual, False, iteration


def _make_orbit(setup: MapSetup, z, value, monodromy, residual, converged, iterations, code=None):
    model, speed = setup.at(value)
    points, peak, _, ok = setup.points(z, value) if converged else (None, np.nan, None, False)
    success = bool(converged and ok)
    integrated = bool(np.isfinite(residual)) and (ok or not converged)
    if code is None:
        outcome = RESULTS.newton_failed if integrated else RESULTS.map_failed
        if not integrated and np.all(np.isfinite(z)) and setup.diverged(z, value):
            outcome = RESULTS.diverged  # the map failed because the orbit left the bound
        code = PeriodicOrbit.code(RESULTS.successful if success else outcome)
    size = model.state_size
    nan = np.full(size, np.nan)
    delta = float(model.clearance)
    return PeriodicOrbit(
        params=model.public,
        speed=jnp.asarray(speed),
        state=jnp.asarray(z * delta if success else nan),
        poincare=jnp.asarray(points * delta if success else np.full((setup.period, size), np.nan)),
        monodromy=jnp.asarray(monodromy if success else np.full((size, size), np.nan)),
        multipliers=jnp.asarray(sorted_eigvals(monodromy) if success else nan.astype(complex)),
        max_radius=jnp.asarray(peak if success else np.nan),
        residual=jnp.asarray(residual),
        success=jnp.asarray(success),
        result=jnp.asarray(code),
        num_newton_steps=jnp.asarray(iterations),
        period=setup.period,
        contact=setup.contact,
    )


def _detect_period(points: np.ndarray, tol: float, longest: int) -> int | None:
    """The smallest q <= longest with points[-1] == points[-1-q] (to tol), or None."""
    for q in range(1, longest + 1):
        if np.max(np.abs(points[-1] - points[-1 - q])) < tol:
            return q
    return None


def settled_state(
    params: RotorParams,
    speed: Scalar,
    period: int,
    contact: AbstractContact,
    revolutions: int,
) -> State:
    """A starting point for Newton's method from a simulation of `revolutions` revolutions.

    The simulation settles on an attractor. If its period q is a multiple of `period` (a
    period-doubled attractor next to the sought orbit, say) the guess is the mean of the q/k
    points $x_{-1}, x_{-1-k}, \\dots$ — the centre of the doubled orbit, near the orbit it
    doubled from; otherwise the last Poincaré point. For a model other than the paper's
    rotor (an `FERotor`), whose `Response.poincare` holds only the observed node's columns,
    the guess is the simulation's whole final state (a Poincaré point too). State in m;
    None when the simulation failed."""
    longest = 12
    model = as_model(params, "periodic_orbit")
    response = simulate(
        model,
        speed=speed,
        revolutions=revolutions + 2 * longest,
        keep=2 * longest + 1,
        samples_per_revolution=2,
        contact=contact,
    )
    points = np.asarray(response.poincare)
    if not np.all(np.isfinite(points)):
        return None
    if not model.output_is_state:
        # The Poincare points are the observed node's; the final state is a whole one.
        return response.final_state
    q = _detect_period(points / float(model.clearance), 1e-5, longest)
    if q is not None and q % period == 0:
        return jnp.asarray(points[-1::-period][: q // period].mean(axis=0))
    return jnp.asarray(points[-1])


def periodic_orbit(
    params: RotorParams | AbstractModel,
    speed_ratio=None,
    *,
    speed=None,
    period: int = 1,
    x0: State | None = None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-11,
    atol=1e-17,
    newton_tol=1e-8,
    max_steps: int | None = None,
    max_newton_steps: int = 40,
    settle: int = 300,
) -> PeriodicOrbit:
    r"""Find a period-`period` orbit and its Floquet multipliers by shooting.

    Solves $P^k(x) - x = 0$ (k = `period`, $P$ the once-per-revolution map of Eqs. (12)-(13))
    by Newton's method, the Jacobian by forward-mode differentiation
    through the integrator. The monodromy matrix $\partial P^k/\partial x$ at the solution
    gives the Floquet multipliers; the orbit is stable when all lie inside the unit circle.
    Unstable orbits are found as readily as stable ones, given a guess in their basin of
    Newton convergence.

    **Arguments:**

    - `params`: the `RotorParams`, or an `FERotor` (the shooting problem, the monodromy and
      the multipliers then have its whole state's size, `state_size`).
    - `speed_ratio`: shaft speed as $n/\bar\omega_n$; or `speed`: $n$ in rad/s. Exactly one.
    - `period`: k, the revolutions after which the orbit repeats (1 for synchronous P1).
    - `x0`: a state $(u_x, u_x', u_y, u_y')$ (m, primes $d/d\tau$) at $\tau = 0$ to start
      Newton's method from, e.g. a `Response.poincare` point; for an `FERotor` its whole
      state $(q, q')$, e.g. a `Response.final_state`. None: from a simulation of
      `settle` revolutions from the static deflection (`settled_state`).
    - `contact`: the contact law.
    - `solver`: a diffrax adaptive solver; default `Tsit5`.
    - `rtol`, `atol`: integrator tolerances (atol in m). Tighter than `simulate`'s defaults:
      the map's accuracy bounds how small the residual can get.
    - `newton_tol`: Newton's tolerance on the residual $\max|P^k(x) - x|/\delta$.
    - `max_steps`: the integrator's step budget per revolution (None: `simulate`'s
      default, 4000 or a stiff `FERotor`'s more).
    - `max_newton_steps`: Newton iterations at most.
    - `settle`: revolutions of the simulation behind the default guess.

    **Returns:** a `PeriodicOrbit`. A failed search (Newton's method not converging, a
    failed integration, a failed simulation behind the default guess) has `success=False`,
    a `reason` and NaN data; call `.check()` to raise instead.

    **Raises:** `ValueError`/`TypeError` for bad arguments, before any integration.
    """
    caller = "periodic_orbit"
    model = as_model(params, caller)
    size = model.state_size
    period = check_int(caller, "period", period)
    max_newton_steps = check_int(caller, "max_newton_steps", max_newton_steps)
    settle = check_int(caller, "settle", settle)
    options = dict(contact=contact, solver=solver, max_steps=max_steps)
    n = resolve_speed(model, speed_ratio, speed, caller)
    settings = integration(caller, rtol=rtol, atol=atol, model=model, speeds=n, **options)
    check_tolerance(caller, "newton_tol", newton_tol, 1.0)
    if x0 is not None:
        x0 = jnp.asarray(x0, dtype=jnp.float64)
        if x0.shape != (size,) or not np.all(np.isfinite(np.asarray(x0))):
            raise ValueError(
                f"{caller}: x0 must be a finite state {model.state_text} of shape ({size},), "
                f"got {x0!r}"
            )
    setup = MapSetup(model, n, settings, None, period)
    if x0 is None:
        x0 = settled_state(model, n, period, contact, settle)
        if x0 is None:
            nan = np.full(size, np.nan)
            failed = PeriodicOrbit.code(RESULTS.guess_failed)
            return _make_orbit(
                setup, nan, None, np.full((size, size), np.nan), np.nan, False, 0, failed
            )
    z, monodromy, residual, converged, iterations = _newton(
        setup, np.asarray(x0) / float(model.clearance), None, newton_tol, max_newton_steps
    )
    if converged:
        # Near grazing, polish on the map with the orbit's shallow contacts resolved.
        _, _, r, ok = setup.points(z)
        if ok:
            setup = setup.with_windows(r)
        if setup.windows is not None:
            z, monodromy, residual, converged, more = _newton(
                setup, z, None, newton_tol, max_newton_steps
            )
            iterations += more
    return _make_orbit(setup, z, None, monodromy, residual, converged, iterations)
