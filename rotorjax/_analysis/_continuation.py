r"""Pseudo-arclength continuation of periodic orbits, with bifurcation detection.

A branch of period-k orbits is the curve $G(z, \lambda) = P^k_\lambda(z) - z = 0$ in the
five unknowns $y = (z, \lambda/\lambda_s)$ — the state scaled by the clearance and the control
parameter scaled by $\lambda_s = |\lambda_\text{start}|$. Each step predicts along the unit
tangent $t$ (the null vector of $\partial G/\partial y$) and corrects by Newton's method on
$G(y) = 0$, $t\cdot(y - y_\text{pred}) = 0$, so the branch is followed through folds, and its
unstable parts are kept. The Jacobians come from forward-mode autodiff through the integrator
(`rotorjax.periodic_orbit`'s kernel).

Events are sign changes of test functions of the monodromy $M$ between accepted points,
located by regula falsi on the arclength:

- fold: $\det(M - I)$ (a multiplier through +1);
- period doubling: $\det(M + I)$ (a multiplier through -1);
- Neimark-Sacker: $\prod_{i<j}(\mu_i\mu_j - 1)$ (the bialternate product), kept only where a
  complex pair sits on the unit circle (not a neutral saddle);
- grazing: a change in the number of separate contact episodes per orbit (an extremum of
  $r$ crossing $\delta$: first contact, a second episode appearing, or one splitting),
  located by bisection.

With the hard contact law the force's slope jumps at $r = \delta$; the map stays $C^1$
through grazing, but the correction a shallow episode of penetration $d$ makes to it grows
as $d^{3/2}$, so its Jacobian changes as $\sqrt d$ — with $k_c/k = 400$, very fast. A fold
can then sit within a hair of a grazing point (see `continuation`), and a shallow episode
lasts less than an integrator step; the map's integrations are forced to step finely
around extrema of $r$ near $\delta$ (`rotorjax._analysis._periodic._grazing_windows`) so that the
discretised map does not jump there.

At a period-doubling point the doubled branch is entered by solving the period-2k problem on
the hyperplane a distance $\epsilon$ from the event along the critical eigenvector (made
orthogonal to the period-k branch, which therefore does not cross it).

The tracer asks its setup for everything that depends on how an orbit is written
(`MapSetup.linearise`, `stability`, `points`, `state`, `unknowns`, `doubled`,
`embed_doubled`, `doubling_direction`, `accepts`): `MapSetup` for shooting, `BalanceMap`
(`rotorjax._analysis._harmonic_map`) for harmonic balance, whose unknowns are the Fourier
coefficients, whose multipliers are Hill's and whose fold test is $\det(\partial R/\partial Z)$.
"""

import math
import warnings
from typing import NamedTuple

import diffrax
import jax.numpy as jnp
import numpy as np

from .._custom_types import State
from .._integrate._settings import integration
from .._model._contact import AbstractContact, HardContact
from .._model._controls import set_control
from .._model._interface import AbstractModel
from .._model._misc import check_int, check_tolerance, check_tolerances, resolve_speed
from .._model._params import ParameterError, RotorParams
from .._model._rigid import as_model
from .._results import RESULTS
from ._branch import EVENT_KINDS, Branch, BranchEvent
from ._harmonic import default_samples
from ._harmonic_map import BalanceMap
from ._periodic import (
    MapSetup,
    contact_episodes,
    settled_state,
)


METHODS = ("shooting", "harmonic_balance")
"""How `continuation` writes a periodic orbit: a fixed point of the stroboscopic map, or
the Fourier coefficients of harmonic balance."""


class _Point(NamedTuple):
    """An accepted point of the branch, numpy: y = (z, value/scale)."""

    y: np.ndarray
    tangent: np.ndarray
    jacobian: np.ndarray  # dG/dz there
    multipliers: np.ndarray
    tests: dict  # the test functions' values (`MapSetup.stability`)
    points: np.ndarray
    max_radius: float
    radius: np.ndarray  # r/delta samples over the orbit
    episodes: int  # contact episodes per orbit
    iterations: int


def _value_axis(length: int) -> np.ndarray:
    """The unit vector along the control value, the last of `length` unknowns (z, value)."""
    return np.eye(length)[-1]


def _null_vector(jz, jv_scaled):
    a = np.concatenate([jz, jv_scaled[:, None]], axis=1)
    t = np.linalg.svd(a)[2][-1]
    return t / np.linalg.norm(t)


def _test_functions(p: "_Point") -> dict:
    return p.tests


def _changed(kind: str, a: "_Point", b: "_Point", fa: dict, fb: dict) -> bool:
    if kind == "grazing":
        return a.episodes != b.episodes
    return bool(np.isfinite(fa[kind]) and np.isfinite(fb[kind]) and fa[kind] * fb[kind] < 0)


def _is_neimark_sacker(mu: np.ndarray) -> bool:
    complex_pair = np.abs(mu.imag) > 1e-6
    return bool(np.any(complex_pair & (np.abs(np.abs(mu) - 1.0) < 1e-2)))


class _Tracer:
    """Continues one branch. Python control flow around the compiled kernels of
    `_periodic`: each corrector iteration is one kernel call."""

    def __init__(self, setup: MapSetup, scale: float, tol: float, max_corrector: int):
        self.setup = setup
        self.scale = scale
        self.tol = tol
        self.max_corrector = max_corrector

    def value(self, y) -> float:
        return float(y[-1] * self.scale)

    def linearise(self, y):
        g, jz, jv, ok = self.setup.linearise(y[:-1], y[-1] * self.scale)
        return g, jz, jv * self.scale, ok

    def correct(self, y_pred, normal, offset=0.0):
        """Newton on G(y) = 0, normal . (y - y_pred) = offset, damped by backtracking on the
        residual. Gives up as soon as the iteration stops contracting (from the third
        iteration, a Newton step more than half the previous one; or no decrease of the
        residual along it): a shorter predictor step is then cheaper than more iterations. Returns
        (y, jz, jv, iterations) or None."""
        y = np.array(y_pred, dtype=np.float64)
        g, jz, jv, ok = self.linearise(y)
        if not ok:
            return None
        h = float(normal @ (y - y_pred)) - offset
        previous = math.inf
        for iteration in range(self.max_corrector + 1):
            if np.max(np.abs(g)) <= self.tol and abs(h) <= self.tol:
                return y, jz, jv, iteration
            if iteration == self.max_corrector:
                return None
            a = np.vstack([np.concatenate([jz, jv[:, None]], axis=1), normal[None, :]])
            try:
                dy = -np.linalg.solve(a, np.concatenate([g, [h]]))
            except np.linalg.LinAlgError:
                return None
            dy_norm = float(np.linalg.norm(dy))
            # Across a contact's onset the first steps may grow (the Jacobian of one side
            # predicts the other poorly); after that they must shrink.
            if iteration >= 2 and dy_norm > 10.0 * self.tol and dy_norm > 0.5 * previous:
                return None
            previous = dy_norm
            size = np.linalg.norm(np.concatenate([g, [h]]))
            alpha = 1.0
            while True:
                trial = y + alpha * dy
                g_t, jz_t, jv_t, ok = self.linearise(trial)
                h_t = float(normal @ (trial - y_pred)) - offset
                if ok and np.linalg.norm(np.concatenate([g_t, [h_t]])) < (1 - 1e-4 * alpha) * size:
                    break
                alpha *= 0.5
                if alpha < 1.0 / 8:
                    return None
            y, g, jz, jv, h = trial, g_t, jz_t, jv_t, h_t
        return None

    def point(self, y, jz, jv, tangent_hint, iterations) -> _Point:
        t = _null_vector(jz, jv)
        if t @ tangent_hint < 0:
            t = -t
        multipliers, tests = self.setup.stability(jz)
        points, peak, r, ok = self.setup.points(y[:-1], y[-1] * self.scale)
        if not ok:
            peak = np.nan
        episodes = contact_episodes(r) if ok else -1
        return _Point(y, t, jz, multipliers, tests, points, peak, r, episodes, iterations)

    def locate(self, a: _Point, b: _Point, kind: str, max_iterations: int = 24):
        """The point between accepted points `a` and `b` where test function `kind`
        vanishes, by regula falsi (Illinois), or for grazing the first point whose number
        of contact episodes differs from a's, by bisection. Each trial point lies on the
        chord between the bracket's ends and is corrected on the hyperplane normal to that
        chord: as the bracket shrinks the chord follows the branch, however sharply it
        bends (at first contact against a stiff stator it turns within ~1e-4 in the
        control). Returns a `_Point` or None."""
        grazing = kind == "grazing"
        f_lo = 0.0 if grazing else _test_functions(a)[kind]
        f_hi = 0.0 if grazing else _test_functions(b)[kind]
        lo, hi = a, b
        found, best = b, math.inf
        side = 0
        for _ in range(max_iterations):
            chord = hi.y - lo.y
            length = float(np.linalg.norm(chord))
            if length < (1e-7 if grazing else 1e-6):
                break
            sigma = 0.5 if grazing else f_lo / (f_lo - f_hi)
            if not 0.0 < sigma < 1.0:
                sigma = 0.5
            guess = lo.y + sigma * chord
            result = self.correct(guess, chord / length)
            if result is None:
                return None
            y, jz, jv, its = result
            p = self.point(y, jz, jv, a.tangent, its)
            if grazing:
                if p.episodes == a.episodes:
                    lo = p
                else:
                    hi = found = p
                continue
            f = _test_functions(p)[kind]
            # The test functions carry noise of the monodromy (~1e-4 near contact onsets);
            # keep the point closest to the zero rather than the last one.
            if found is b or abs(f) < best:
                found, best = p, abs(f)
            if f == 0.0:
                break
            if np.sign(f) == np.sign(f_lo):
                lo, f_lo = p, f
                if side == -1:
                    f_hi *= 0.5
                side = -1
            else:
                hi, f_hi = p, f
                if side == 1:
                    f_lo *= 0.5
                side = 1
        return found


def _event(tracer: _Tracer, p: _Point, kind: str) -> BranchEvent:
    delta = float(tracer.setup.at(tracer.value(p.y))[0].clearance)
    return BranchEvent(
        value=jnp.asarray(tracer.value(p.y)),
        state=jnp.asarray(tracer.setup.state(p.y[:-1]) * delta),
        multipliers=jnp.asarray(p.multipliers),
        max_radius=jnp.asarray(p.max_radius),
        kind=kind,
        period=tracer.setup.period,
    )


def _trace(tracer: _Tracer, first: _Point, lo, hi, step, min_step, max_step, max_points):
    """Follow the branch from `first` along its tangent until the value leaves [lo, hi] (the
    last point is then solved at the boundary), the step size underflows, or `max_points`
    are taken. Returns (points, events as (index, kind, point), termination in words, its
    `RESULTS` member: successful when the end of the range was reached)."""
    points = [first]
    events = []
    h = step
    termination = f"max_points={max_points} reached"
    outcome = RESULTS.max_points_reached
    while len(points) < max_points:
        a = points[-1]
        result = tracer.correct(a.y + h * a.tangent, a.tangent)
        if result is not None and np.linalg.norm(result[0] - a.y) > 2.0 * h:
            result = None  # jumped to another branch
        if result is None:
            h *= 0.5
            if h < min_step:
                termination = (
                    f"the corrector failed at {tracer.setup.name} = {tracer.value(a.y):.6g} "
                    f"with the step size below min_step={min_step}"
                )
                outcome = RESULTS.corrector_failed
                break
            continue
        y, jz, jv, its = result
        b = tracer.point(y, jz, jv, a.tangent, its)
        value = tracer.value(b.y)
        outside = value < lo or value > hi
        if outside:
            boundary = lo if value < lo else hi
            # Land exactly on the boundary: predict there along a's tangent and hold the
            # value fixed in the corrector.
            s = (boundary / tracer.scale - a.y[-1]) / a.tangent[-1]
            result = tracer.correct(a.y + s * a.tangent, _value_axis(len(a.y)))
            if result is None:
                termination = f"the corrector failed at the boundary {boundary:.6g}"
                outcome = RESULTS.boundary_failed
                break
            y, jz, jv, its = result
            b = tracer.point(y, jz, jv, a.tangent, its)
            h = float(np.linalg.norm(b.y - a.y))
        fa = _test_functions(a)
        fb = _test_functions(b)
        found = []
        for kind in EVENT_KINDS:
            if _changed(kind, a, b, fa, fb):
                e = tracer.locate(a, b, kind)
                if e is None:
                    continue
                if kind == "neimark_sacker" and not _is_neimark_sacker(e.multipliers):
                    continue
                if not tracer.setup.accepts(kind, e.multipliers):
                    continue
                found.append((float(a.tangent @ (e.y - a.y)), kind, e))
        for _, kind, e in sorted(found, key=lambda f: f[0]):
            if e is b:  # located at the step's end (bisection never left a's side)
                events.append((len(points), kind, e))
                continue
            points.append(e)
            events.append((len(points) - 1, kind, e))
        points.append(b)
        if b.episodes >= 0:
            tracer.setup = tracer.setup.with_windows(b.radius)
        if outside:
            termination = f"reached {tracer.setup.name} = {tracer.value(b.y):.6g}"
            outcome = RESULTS.successful
            break
        if its <= 2:
            h = min(1.5 * h, max_step)
        elif its >= 5:
            h = max(0.6 * h, min_step)
    return points, events, termination, outcome


def _branch(tracer, points, events, children, termination, outcome, base_params, base_speed):
    values = np.array([tracer.value(p.y) for p in points])
    deltas = np.array([float(tracer.setup.at(v)[0].clearance) for v in values])
    mus = np.stack([p.multipliers for p in points])
    return Branch(
        values=jnp.asarray(values),
        states=jnp.asarray(
            np.stack([tracer.setup.state(p.y[:-1]) for p in points]) * deltas[:, None]
        ),
        poincare=jnp.asarray(np.stack([p.points for p in points]) * deltas[:, None, None]),
        multipliers=jnp.asarray(mus),
        stable=jnp.asarray(np.max(np.abs(mus), axis=1) < 1.0),
        max_radius=jnp.asarray([p.max_radius for p in points]),
        contacts=jnp.asarray([p.episodes for p in points]),
        events=tuple(_event(tracer, e, kind) for _, kind, e in events),
        children=tuple(children),
        params=base_params,
        speed=jnp.asarray(base_speed),
        success=jnp.asarray(outcome is RESULTS.successful),
        name=tracer.setup.name,
        period=tracer.setup.period,
        termination=termination,
        contact=tracer.setup.contact,
        result=Branch.code(outcome),
    )


def _failed(tracer: _Tracer, params, speed, reason: str) -> Branch:
    """The empty `Branch` of a continuation that found no orbit to start from."""
    warnings.warn(f"rotorjax.continuation: {reason}", RuntimeWarning, stacklevel=3)
    period = tracer.setup.period
    size = as_model(params).state_size
    return Branch(
        values=jnp.zeros(0),
        states=jnp.zeros((0, size)),
        poincare=jnp.zeros((0, period, size)),
        multipliers=jnp.zeros((0, size), dtype=jnp.complex128),
        stable=jnp.zeros(0, dtype=bool),
        max_radius=jnp.zeros(0),
        contacts=jnp.zeros(0, dtype=int),
        events=(),
        children=(),
        params=params,
        speed=jnp.asarray(speed),
        success=jnp.asarray(False),
        name=tracer.setup.name,
        period=period,
        termination=reason,
        contact=tracer.setup.contact,
        result=Branch.code(RESULTS.no_start_orbit),
    )


def _switch(tracer: _Tracer, event: _Point, epsilon: float):
    """The first point of the period-doubled branch born at `event`, or None."""
    parent = tracer.setup
    doubled = _Tracer(parent.doubled(event.radius), tracer.scale, tracer.tol, tracer.max_corrector)
    # The event point and its tangent in the doubled problem's unknowns (the same for
    # shooting; for harmonic balance the harmonics spread over the doubled basis, which
    # keeps the tangent's norm).
    y = np.concatenate([parent.embed_doubled(event.y[:-1]), event.y[-1:]])
    tangent = np.concatenate([parent.embed_doubled(event.tangent[:-1]), event.tangent[-1:]])
    normal = np.concatenate(
        [parent.doubling_direction(event.y[:-1], tracer.value(event.y), event.jacobian), [0.0]]
    )
    normal = normal - (normal @ tangent) * tangent
    normal /= np.linalg.norm(normal)
    for eps in (epsilon, epsilon / 3, epsilon / 10):
        result = doubled.correct(y + eps * normal, normal)
        if result is None:
            continue
        y, jz, jv, its = result
        first = doubled.point(y, jz, jv, normal, its)
        # A genuine doubled orbit has two distinct Poincaré points.
        if np.max(np.abs(first.points[1] - first.points[0])) > 0.1 * eps:
            # The event point itself (the period-k orbit traversed twice) starts the
            # doubled branch, so that a plot joins it to its parent.
            _, jz, jv, ok = doubled.linearise(y)
            origin = doubled.point(y, jz, jv, normal, 0) if ok else None
            return doubled, first, origin
    return None


def _check_name(model: AbstractModel, name) -> None:
    """`name` must be one of `model.controls` (the speed or one of its parameters)."""
    if name not in model.controls:
        raise ValueError(
            f"continuation: name must be one of the controls of this "
            f"{type(model.public).__name__}: it is continued in one of speed, speed_ratio, "
            f"{', '.join(c for c in model.controls if c not in ('speed', 'speed_ratio'))}; "
            f"got {name!r}"
        )


def _validate_value(name, value, model: AbstractModel, what):
    """`value` of the control `name` must be finite and in its range: the speed > 0, a
    parameter as the model validates it (naming the parameter and its range)."""
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"continuation: {what} must be finite, got {value}")
    if name in ("speed", "speed_ratio"):
        if v <= 0:
            raise ValueError(f"continuation: {what} ({name}) must be > 0, got {v}")
        return
    try:
        model.with_control(name, v)
    except ParameterError as error:
        parameter = model.parameters.get(name)
        bound = f" must be {parameter.range}" if parameter is not None else " is out of range"
        kind = type(model.public).__name__
        article = "an" if kind.startswith(("A", "E", "I", "O", "U", "FE")) else "a"
        raise ParameterError(
            error.name,
            f"continuation: {what} ({name}){bound} for {article} {kind}, got {v} ({error})",
        ) from None


def continuation(
    params: RotorParams | AbstractModel,
    name: str,
    start,
    stop,
    *,
    speed_ratio=None,
    speed=None,
    period: int = 1,
    x0: State | None = None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-11,
    atol=1e-17,
    newton_tol=1e-8,
    step: float = 0.02,
    min_step: float = 1e-6,
    max_step: float = 0.1,
    max_points: int = 200,
    max_corrector_steps: int = 12,
    switch: int = 1,
    settle: int = 300,
    max_steps: int | None = None,
    method: str = "shooting",
    harmonics: int = 10,
    samples: int | None = None,
) -> Branch:
    r"""Continue a branch of period-`period` orbits in the control parameter `name`.

    Pseudo-arclength continuation of $P^k_\lambda(x) = x$ (k = `period`; with
    `method="harmonic_balance"`, of the harmonic balance equations $R(X, \lambda) = 0$) from
    `start` towards `stop`, through folds, unstable parts kept, with fold, period-doubling,
    Neimark-Sacker and grazing points located (see the module docstring), and, at each
    period-doubling point, the doubled branch continued as a child.

    **Arguments:**

    - `params`: the base `RotorParams`, or an `FERotor` (continued in `"speed"`,
      `"speed_ratio"` or one of its scalar fields `"delta"`, `"kc"`, `"mu"`, `"g"`; its
      states and multipliers have its whole state's size).
    - `name`: the control: a `RotorParams` field ("c", "kc", "mu", ...), "speed_ratio",
      "speed" (rad/s), "kxx/kyy" (kxx varied, kyy fixed) or "kxy/kyy".
    - `start`, `stop`: the control's range; the branch starts at `start` and ends at `stop`
      or where it leaves the range.
    - `speed_ratio` or `speed`: the shaft speed, unless it is the control. Varying a support
      stiffness keeps the speed in rad/s.
    - `period`: k of the branch.
    - `x0`: a state (m) near the orbit at `start` (an `FERotor`'s whole state $(q, q')$);
      None: from a simulation of `settle` revolutions.
    - `contact`, `solver`, `rtol`, `atol`, `newton_tol`, `max_steps`: as for `periodic_orbit`
      (None: the larger of the defaults at `start` and at `stop`).
    - `step`, `min_step`, `max_step`: arclength step sizes in the scaled unknowns
      ($x/\delta$, $\lambda/|\lambda_\text{start}|$); a fold next to a grazing point
      may need a small `min_step` (docs/periodic_orbits.md).
    - `max_points`: points per branch at most; `max_corrector_steps`: Newton iterations per
      corrector.
    - `switch`: levels of period-doubling branch switching (0: none; 1: the doubled branches
      of this branch; 2: theirs too ...).
    - `method`: `"shooting"` (the stroboscopic map, integrated) or `"harmonic_balance"`
      (the Fourier coefficients of the whole state, `rotorjax.harmonic_balance`'s
      residual, its multipliers by Hill's method; `solver`, `rtol`, `atol` and
      `max_steps` then serve only the simulation behind the start). A doubled branch of
      harmonic balance keeps the frequencies: 2H harmonics of $\tau/(2k)$.
    - `harmonics`, `samples`: H and the AFT samples a period of `"harmonic_balance"` (as
      `harmonic_balance`'s); ignored by shooting.

    **Returns:** a `Branch`, whose `children` are the doubled branches. When no orbit is
    found at `start` (Newton's method from the guess fails, or the simulation behind the
    default guess does) it has no points, `success=False` and a `reason` (and a warning
    is issued); a branch that stops short of `stop` keeps the points it found.

    **Raises:** `ValueError`/`TypeError` for a bad argument, before any integration.
    """
    caller = "continuation"
    if method not in METHODS:
        raise ValueError(f"{caller}: method must be one of {METHODS}, got {method!r}")
    model = as_model(params, caller)
    _check_name(model, name)
    size = model.state_size
    period = check_int(caller, "period", period)
    max_points = check_int(caller, "max_points", max_points, 2)
    max_corrector_steps = check_int(caller, "max_corrector_steps", max_corrector_steps)
    switch = check_int(caller, "switch", switch, 0)
    settle = check_int(caller, "settle", settle)
    check_tolerances(caller, rtol, atol)
    check_tolerance(caller, "newton_tol", newton_tol, 1.0)
    if not 0 < min_step <= step <= max_step:
        raise ValueError(
            f"{caller}: need 0 < min_step <= step <= max_step, got {min_step}, {step}, {max_step}"
        )
    if name in ("speed", "speed_ratio"):
        if speed_ratio is not None or speed is not None:
            raise TypeError(
                f"{caller}: the speed is the control {name!r}; give no speed_ratio/speed"
            )
        base_speed = model.omega_bar
    else:
        base_speed = resolve_speed(model, speed_ratio, speed, caller)
    _validate_value(name, start, model, "start")
    _validate_value(name, stop, model, "stop")
    start, stop = float(start), float(stop)
    if start == stop:
        raise ValueError(f"{caller}: start and stop must differ, got {start}")
    if max_steps is None:
        # The larger of the two ends' budgets (each grows with the speed's inverse, kc, ...).
        ends = (set_control(model, base_speed, name, jnp.asarray(v)) for v in (start, stop))
        max_steps = max(m.default_max_steps(n) for m, n in ends)
    options = dict(contact=contact, solver=solver, max_steps=max_steps)
    settings = integration(caller, rtol=rtol, atol=atol, **options)
    if method == "harmonic_balance":
        harmonics = check_int(caller, "harmonics", harmonics)
        samples = default_samples(harmonics) if samples is None else samples
        samples = check_int(caller, "samples", samples, 2 * harmonics + 1)
        speed_array = jnp.asarray(base_speed, dtype=jnp.float64)
        setup = BalanceMap(model, speed_array, contact, name, period, harmonics, samples)
    else:
        setup = MapSetup(model, base_speed, settings, name, period)
    scale = abs(start) if start != 0 else abs(stop - start)
    tracer = _Tracer(setup, scale, newton_tol, max_corrector_steps)

    p0, n0 = setup.at(start)
    if x0 is None:
        x0 = settled_state(p0, n0, period, contact, settle)
        if x0 is None:
            return _failed(
                tracer,
                params,
                base_speed,
                (
                    f"the simulation for the default start at {name} = {start} failed; pass "
                    "x0= explicitly"
                ),
            )
    z = np.asarray(x0, dtype=np.float64) / float(p0.clearance)
    if z.shape != (size,) or not np.all(np.isfinite(z)):
        raise ValueError(f"{caller}: x0 must be a finite state of shape ({size},), got {x0!r}")
    y0 = np.concatenate([setup.unknowns(z, start), [start / scale]])
    result = tracer.correct(y0, _value_axis(len(y0)))
    if result is None:
        return _failed(
            tracer,
            params,
            base_speed,
            (
                f"no period-{period} orbit found at {name} = {start} from x0; pass x0= "
                "(a Poincaré point of a simulation near the orbit), or raise max_steps"
            ),
        )
    direction = _value_axis(len(y0)) * np.sign(stop - start)
    first = tracer.point(*result[:3], direction, result[3])
    tracer.setup = tracer.setup.with_windows(first.radius)
    if tracer.setup.windows is not None:
        # Near grazing, polish on the map with the orbit's shallow contacts resolved.
        result = tracer.correct(first.y, _value_axis(len(y0)))
        if result is None:
            return _failed(
                tracer,
                params,
                base_speed,
                (
                    f"the period-{period} orbit at {name} = {start} was lost when its shallow "
                    "contacts were resolved; start a little further from grazing"
                ),
            )
        first = tracer.point(*result[:3], direction, result[3])
    bounds = _Range(min(start, stop), max(start, stop), step, min_step, max_step, max_points)
    return _continue(tracer, first, bounds, switch, (params, base_speed))


class _Range(NamedTuple):
    """Where and how finely a branch is traced: the control's interval [lo, hi] and the
    arclength steps (`continuation`'s `step`, `min_step`, `max_step`, `max_points`)."""

    lo: float
    hi: float
    step: float
    min_step: float
    max_step: float
    max_points: int


def _continue(tracer, first, bounds: _Range, switch: int, base: tuple, origin=None):
    """The branch from `first` over `bounds`, with `switch` levels of period-doubled
    branches below it; `base`: the base (params, speed) the branch records."""
    points, events, termination, outcome = _trace(tracer, first, *bounds)
    if origin is not None:
        points = [origin] + points
        events = [(i + 1, kind, e) for i, kind, e in events]
    children = []
    if switch > 0:
        for _, kind, e in events:
            if kind != "period_doubling":
                continue
            entered = _switch(tracer, e, bounds.step)
            if entered is None:
                continue
            doubled, start_point, origin = entered
            children.append(_continue(doubled, start_point, bounds, switch - 1, base, origin))
    return _branch(tracer, points, events, children, termination, outcome, *base)
