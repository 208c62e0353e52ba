r"""Step-size control that keeps Runge-Kutta steps off the contact law's kink.

The hard contact force (Eqs. 3-9) is continuous at $r = \delta$ but its Jacobian jumps
there. A Runge-Kutta step whose stages lie on both sides integrates the solution itself
to high order (the solution is $C^2$ in $\tau$ there, the local error stays small), but
its *derivative* with respect to the initial state or a parameter, which is the
Runge-Kutta method applied to the variational equation $v' = J(x(\tau))\,v$, sees the
jump of $J$ as a discontinuous integrand: each straddling step commits an error
$\sim h\,b_i\,\Delta J$ in the tangent, first order in the step size $h$ and invisible to
the error estimate. Derivatives of a solve (forward or reverse mode) and the tangent
propagation behind Lyapunov exponents then carry an error that shrinks only like the step
size, not like the tolerance.

`SwitchingController` wraps a `diffrax.PIDController` and watches the contact law's
switching function $g$ (`AbstractContact.switching`, $g = r - \delta$ for the hard law)
at each step's end points, with its rate $g'$ from the state's velocities. A step across
which $g$ changes sign (or across which the cubic Hermite interpolant of $g, g'$ does,
so that a short contact hidden inside one step is seen too) is rejected and replaced by:

1. a step that ends *before* the crossing (the root of the Hermite cubic) by a margin
   that its stages cannot cross. Tsit5's sixth stage sits at $c = 1$ with weight
   $b_6 \approx 2.3$, but its state strays from the step's end point by about
   $10^{-3} L^3$ m for a step of length $L$ near contact (measured on Fig. 4); the margin
   is `stray` $L^3 |g'''/g'|$ in time ($g'''$ from the Hermite cubic), at least a quarter
   sliver and at most the fraction `widest` (0.1) of the distance to the crossing. A
   margin above a quarter sliver is closed by a short probe step (rejected; its estimate
   of the crossing is precise) and a second, shorter landing. (The cubic's $g'''$ spans
   the kink, where $g'''$ jumps, and overstates the straying; the margin is then often
   the cap, and each landing and probe cuts the distance by the cap's factor, so a tight
   cap saves landings. The stages' actual straying stays far inside it:
   `benchmarks/hard_derivatives.py` prints it.);
2. a *sliver*: a step of `sliver` times the step size the PID controller wanted (default
   $10^{-7}$) that straddles the crossing; its tangent error is of the order of its length;
3. a step of the size the PID controller wanted, starting just *past* the crossing.
   Tsit5 reuses the last stage of the previous step as its first stage (FSAL), evaluated
   at the sliver's end point; landing just past makes that stage's Jacobian the one of
   this step's side. (Ending the crossing there directly, with one step, would put that
   step's stages at $c = 1$ on the far side: the same $O(h)$ error; ending just before
   would hand the next step's first stage the near side's Jacobian.)

Every step's stages then lie on one side of $r = \delta$ except the slivers'. The
decisions (accept, the next step's end) are taken under `stop_gradient`, as diffrax's PID
controller does, so derivatives are those of the Runge-Kutta map with frozen steps. The
wrapped controller's history is left as it was before the crossing.

The cost is a few steps per crossing, against the rejections the PID controller makes
at the kink without it: on the Fig. 4 case the solve takes *fewer* steps
(`benchmarks/hard_derivatives.py`).

Grazing ($r$ touching $\delta$ with $r' \approx 0$) can make the crossing estimates
converge slowly; after `max_rejections` consecutive rejections for one crossing the
controller accepts the PID controller's decision (the tangent is then first-order
accurate there, as without this controller). The wrapper composes inside
`diffrax.ClipStepSizeController`, which `rotorjax` uses to land on whole revolutions.
**Solves that are not differentiated** (sweeps without exponents, the transients before
them) use `LandingController` instead: a rejected step across the surface is tried again
ending just before the crossing, which cuts the PID controller's rejections there at the
cost of two evaluations of $g$ a step; steps may still straddle the kink, which only a
derivative would notice.
"""

from collections.abc import Callable
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

# Hermite samples per step at which a hidden sign change of g is looked for.
_SAMPLES = 8
_NEWTON_ITERATIONS = 3
# What the step being tried is: a normal step; a landing well before a crossing (a probe
# follows it); a landing just before (a sliver follows); a sliver or a probe (the saved
# step size follows either).
_NORMAL, _LANDED_FAR, _LANDED_CLOSE, _SLIVER, _PROBE = range(5)


def _cubic(g0, g1, m0, m1):
    """The cubic Hermite interpolant on [0, 1] of end values g0, g1 and slopes m0, m1 (per
    unit s), as its coefficients in powers of s: evaluated by Horner's rule (`_hermite`),
    three multiply-adds a sample, the cost of the sign test at every step."""
    return g0, m0, 3.0 * (g1 - g0) - 2.0 * m0 - m1, 2.0 * (g0 - g1) + m0 + m1


def _hermite(s, cubic):
    """The cubic (`_cubic`'s coefficients) and its derivative at s."""
    a, b, c, d = cubic
    return a + s * (b + s * (c + s * d)), b + s * (2.0 * c + 3.0 * s * d)


def _samples(g0, g1, cubic, hidden: bool):
    """The first of `_SAMPLES` points of (0, 1] (the end point alone when `hidden` is
    False) at which the Hermite cubic lies on the other side from g0, or 1.0; and whether
    there is one."""
    # One array of the samples and two reductions: under a sweep's vmap XLA then computes
    # the test once per step; written out as scalars, it was fused into, and recomputed
    # in, each of the controller's outputs.
    # The cubic is g1 at s = 1 exactly.
    samples = _SAMPLES if hidden else 1
    a, b, c, d = (jnp.asarray(x)[..., None] for x in cubic)
    s = jnp.arange(1, samples + 1, dtype=jnp.float64) / samples
    p = jnp.concatenate(
        [a + s[:-1] * (b + s[:-1] * (c + s[:-1] * d)), jnp.asarray(g1)[..., None]], axis=-1
    )
    changed = (p > 0) != (jnp.asarray(g0) > 0)[..., None]
    crossed = jnp.any(changed, axis=-1)
    first = jnp.where(crossed, s[jnp.argmax(changed, axis=-1)], 1.0)
    return first, crossed


def _first_crossing(cubic, hi, hidden: bool):
    """The fraction s in [0, 1] of the step where the Hermite cubic first changes side:
    in the bracket ending at `hi`, the first sample on the other side (`_samples`), by a
    secant and a few Newton steps kept inside it."""
    samples = _SAMPLES if hidden else 1
    lo = hi - 1.0 / samples
    p_lo, _ = _hermite(lo, cubic)
    p_hi, _ = _hermite(hi, cubic)
    denominator = p_lo - p_hi
    frac = jnp.where(denominator != 0, p_lo / jnp.where(denominator != 0, denominator, 1.0), 0.5)
    root = lo + jnp.clip(frac, 0.0, 1.0) * (hi - lo)
    for _ in range(_NEWTON_ITERATIONS):
        value, slope = _hermite(root, cubic)
        step = jnp.where(slope != 0, value / jnp.where(slope != 0, slope, 1.0), 0.0)
        candidate = root - step
        ok = jnp.isfinite(candidate) & (candidate >= lo) & (candidate <= hi)
        root = jnp.where(ok, candidate, root)
    return _once(root)


def _once(x):
    """`x` itself (bit for bit), computed once a step however many outputs read it.

    XLA's CPU fusion copies a chain of cheap elementwise operations into every fusion
    that reads its result, so a value read by several of the controller's outputs (each
    a loop-carried array, with its own fusion) was recomputed in each: under a sweep's
    `vmap` the crossing logic cost several times its own arithmetic. A reduction is a
    fusion boundary that XLA does not copy; this is one that returns its input exactly
    (the max of x and -inf; the any of x and False). It changes the cost only, never a
    value (`benchmarks/regime_map.py` measures the cost)."""
    if x.dtype == jnp.bool_:
        return jnp.any(jnp.stack([x, jnp.zeros_like(x)]), axis=0)
    return jnp.max(jnp.stack([x, jnp.full_like(x, -jnp.inf)]), axis=0)


class _Step(NamedTuple):
    """A step as `SwitchingController` sees it: start `t0`, length `h`, the switching
    function and its rate at both ends, their Hermite `cubic`, the sign test's first
    sample past a crossing and whether one was seen, and the step size the wrapped
    controller wants next."""

    t0: object
    h: object
    g0: object
    g1: object
    dg0: object
    dg1: object
    cubic: object
    first: object
    crossed: object
    wanted: object


class _Proposal(NamedTuple):
    """The wrapped controller's decision on a step: accept it, the next step's ends, and
    its state before and after."""

    keep: object
    next_t0: object
    next_t1: object
    inner: object
    new_inner: object


class _Wrapping(diffrax.AbstractAdaptiveStepSizeController):
    """A controller that wraps another and takes its tolerances and norm (abstract)."""

    controller: eqx.AbstractVar[diffrax.AbstractAdaptiveStepSizeController]

    @property
    def rtol(self):
        return self.controller.rtol

    @property
    def atol(self):
        return self.controller.atol

    @property
    def norm(self):  # pyright: ignore[reportIncompatibleMethodOverride]
        return self.controller.norm

    def wrap(self, direction):
        return eqx.tree_at(lambda c: c.controller, self, self.controller.wrap(direction))


class SwitchingController(_Wrapping):
    """Wraps an adaptive step-size controller so that no step straddles the zero set of a
    switching function except slivers (see the module notes).

    **Arguments:**

    - `controller`: the controller wrapped (a `diffrax.PIDController`).
    - `switching`: state -> $(g, dg/d\\tau)$, e.g. `VectorField.switching`.
    - `sliver`: length of the straddling step, relative to the step size the wrapped
      controller asked for.
    - `stray`: safety factor of the landing margin against the straying of the stages
      at $c = 1$ (see the module notes).
    - `max_rejections`: consecutive rejections for one crossing after which the wrapped
      controller decides alone.
    - `hidden`: also look for a sign change inside a step (a short contact whose entry and
      exit fall in one step), on the Hermite cubic of $g, g'$.
    - `widest`: the largest landing margin, as a fraction of the distance to the
      crossing (see the module notes).
    """

    controller: diffrax.AbstractAdaptiveStepSizeController
    switching: Callable
    sliver: float = eqx.field(static=True, default=1e-7)
    stray: float = eqx.field(static=True, default=200.0)
    max_rejections: int = eqx.field(static=True, default=12)
    hidden: bool = eqx.field(static=True, default=True)
    widest: float = eqx.field(static=True, default=0.1)

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        t1, inner = self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)
        # (wrapped state, phase of the crossing, step size to resume with, length of the
        # probe step, consecutive rejections for this crossing)
        dt = jnp.asarray(t1 - t0)
        return t1, (inner, jnp.asarray(_NORMAL), dt, dt, jnp.asarray(0))

    def adapt_step_size(
        self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
    ):
        inner, phase, saved, probe, rejections = controller_state
        keep, next_t0, next_t1, made_jump, new_inner, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, inner
        )
        h = jax.lax.stop_gradient(t1 - t0)
        g0, dg0 = jax.lax.stop_gradient(self.switching(y0))
        g1, dg1 = jax.lax.stop_gradient(self.switching(y1_candidate))
        # Read by most of the outputs: computed once (`_once`).
        g0, dg0, g1, dg1 = _once(jnp.stack([g0, dg0, g1, dg1]))
        wanted = jax.lax.stop_gradient(next_t1 - next_t0)
        cubic = _cubic(g0, g1, h * dg0, h * dg1)
        first, crossed = _samples(g0, g1, cubic, self.hidden)
        # Most steps see no crossing and are not part of one: they take the wrapped
        # controller's decision at the cost of the sign test alone (under `vmap` the
        # `cond` becomes a `select` and both branches run).
        busy = _once(crossed | (phase != _NORMAL) | (rejections != 0))

        def plain(_):
            t1_next = jnp.where(keep, next_t0 + wanted, next_t1)
            return keep, next_t0, t1_next, (new_inner, phase, wanted, probe, rejections)

        def crossing(_):
            step = _Step(t0, h, g0, g1, dg0, dg1, cubic, first, crossed, wanted)
            proposal = _Proposal(keep, next_t0, next_t1, inner, new_inner)
            return self._crossing(step, proposal, (phase, saved, probe, rejections))

        keep, next_t0, next_t1, state = jax.lax.cond(busy, crossing, plain, None)
        next_t1 = jax.lax.stop_gradient(next_t1)
        return keep, next_t0, next_t1, made_jump, state, result

    def _crossing(self, step: "_Step", proposal: "_Proposal", sequence: tuple):
        """`adapt_step_size` for a step that crosses the switching surface or belongs to a
        crossing's sequence (landing, probe, sliver): `step` the step's switching values,
        its Hermite cubic of g and sign test (`_samples`); `proposal` the wrapped
        controller's decision; `sequence` the crossing's (phase, saved step size, probe
        length, rejections)."""
        t0, h, g0, g1, dg0, dg1, cubic, first, crossed, wanted = step
        keep, next_t0, next_t1, inner, new_inner = proposal
        phase, saved, probe, rejections = sequence
        s = _first_crossing(cubic, first, self.hidden)
        distance = s * h
        # The step size to come back to after the crossing, fixed when it is first seen.
        saved = jnp.where((rejections == 0) & (phase == _NORMAL), wanted, saved)
        sliver = self.sliver * saved
        is_sliver = h <= 1.01 * sliver
        intervene = crossed & ~is_sliver & (rejections < self.max_rejections)
        given_up = crossed & ~is_sliver & ~intervene
        # Rejected: step across the crossing by a sliver when already there; else to
        # before it, by a margin that the step's stages at c = 1 cannot cross: they stray
        # from its end point by ~ L^3 g'''  for a step of length L (Tsit5's sixth stage),
        # so the margin is `stray * L^3 |g''' / g'|` (g''' of the Hermite cubic), at least a
        # quarter sliver and at most `widest` of the distance. A margin above a quarter sliver is
        # closed by a probe step (rejected, from close by, so precise) and another landing.
        at_crossing = distance <= 0.5 * sliver
        third = 6.0 * jnp.abs(2.0 * (g0 - g1) + h * (dg0 + dg1)) / h**3
        rate = jnp.maximum(jnp.abs(dg0), jnp.abs(dg1))
        stray = self.stray * distance**3 * third / jnp.where(rate > 0, rate, 1.0)
        stray = jnp.where(rate > 0, stray, self.widest * distance)
        margin = jnp.clip(stray, 0.25 * sliver, self.widest * distance)
        close = margin <= 0.25 * sliver
        target = jnp.where(at_crossing, distance + 0.5 * sliver, distance - margin)
        target_phase = jnp.where(at_crossing, _SLIVER, jnp.where(close, _LANDED_CLOSE, _LANDED_FAR))
        probe = jnp.where(intervene, 2.0 * margin, probe)
        # Accepted: the next step of the sequence, or the wrapped controller's proposal.
        accepted_dt = jnp.select(
            [given_up | (phase == _NORMAL), phase == _LANDED_FAR, phase == _LANDED_CLOSE],
            [wanted, probe, sliver],
            saved,
        )
        accepted_phase = jnp.select(
            [given_up | (phase == _NORMAL), phase == _LANDED_FAR, phase == _LANDED_CLOSE],
            [_NORMAL, _PROBE, _SLIVER],
            _NORMAL,
        )
        special = phase != _NORMAL
        keep = keep & ~intervene
        next_t0 = jnp.where(intervene, t0, next_t0)
        next_t1 = jnp.where(intervene, t0 + target, jnp.where(keep, next_t0 + accepted_dt, next_t1))
        next_t1 = jax.lax.stop_gradient(next_t1)
        new_phase = jnp.where(intervene, target_phase, jnp.where(keep, accepted_phase, phase))
        new_rejections = jnp.where(intervene, rejections + 1, jnp.where(keep, 0, rejections))
        # The wrapped controller's history is left as it was before the crossing: landing
        # steps and slivers say nothing about the step size the solution needs.
        frozen = intervene | (keep & special)
        new_inner = jax.tree.map(
            lambda old, new: new if isinstance(new, bool) else jnp.where(frozen, old, new),
            inner,
            new_inner,
        )
        state = (new_inner, new_phase, saved, probe, new_rejections)
        return keep, next_t0, next_t1, state


class LandingController(_Wrapping):
    """Wraps an adaptive step-size controller for derivative-free solves (sweeps): a step
    rejected with the switching function's sign changed across it is tried again ending
    just *before* the crossing (the secant root of $g$ between the step's end points,
    less the fraction `before` of it) instead of at the wrapped controller's shorter
    proposal; the next step then starts at the crossing.

    Why: a Runge-Kutta step across the hard law's kink has a large error estimate (the
    solution's third derivative jumps there), and the PID controller meets it by shrinking
    and retrying, several rejections per crossing. Landing next to the crossing takes
    about one. The solution keeps the wrapped controller's error control on every
    accepted step (a step across the kink is still accepted when its error estimate
    allows); unlike `SwitchingController`, steps may straddle the kink, so derivatives
    through such a solve keep the first-order error described in the module notes: it is
    for solves that are not differentiated. Its test is two evaluations of $g$ and a few
    selects a step, with no branch (under `vmap` a branch's both sides run).

    **Arguments:**

    - `controller`: the controller wrapped (a `diffrax.PIDController`).
    - `switching`: state -> $(g, dg/d\\tau)$, e.g. `VectorField.switching` (only $g$ is
      used).
    - `before`: how far before the secant root the retried step ends, as a fraction of the
      distance to it.
    """

    controller: diffrax.AbstractAdaptiveStepSizeController
    switching: Callable
    before: float = eqx.field(static=True, default=1e-3)

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        # (wrapped state, g at the start of the next step): g at a step's start is g at the
        # end of the last accepted one, carried rather than evaluated again.
        t1, inner = self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)
        return t1, (inner, jax.lax.stop_gradient(self.switching(y0)[0]))

    def adapt_step_size(
        self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
    ):
        inner, g0 = controller_state
        keep, next_t0, next_t1, made_jump, inner, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, inner
        )
        g1 = jax.lax.stop_gradient(self.switching(y1_candidate)[0])
        crossed = (g0 > 0) != (g1 > 0)
        denominator = jnp.where(crossed, g0 - g1, 1.0)
        root = jnp.clip(g0 / denominator, 0.0, 1.0)
        target = t0 + jax.lax.stop_gradient(t1 - t0) * root * (1.0 - self.before)
        land = ~keep & crossed & (target > t0)
        next_t1 = jax.lax.stop_gradient(jnp.where(land, target, next_t1))
        return keep, next_t0, next_t1, made_jump, (inner, jnp.where(keep, g1, g0)), result


def _watching(wrapper, controller, field, y0):
    """`controller` wrapped in `wrapper` watching `field.switching` (a model's vector field,
    of any state size), or `controller` itself when the field has no switching function
    (`field.switching` returns None for a state like `y0`: no force of the model has a
    kink, for a smooth law or a model without a rub). Only `y0`'s shape is read."""
    if eqx.filter_eval_shape(field.switching, y0) is None:
        return controller
    return wrapper(controller, field.switching)


def landing_controller(
    controller: diffrax.AbstractAdaptiveStepSizeController, field, y0
) -> diffrax.AbstractAdaptiveStepSizeController:
    """`controller` wrapped in a `LandingController` for `field` at states like `y0`
    (`_watching`)."""
    return _watching(LandingController, controller, field, y0)


def switching_controller(
    controller: diffrax.AbstractAdaptiveStepSizeController, field, y0
) -> diffrax.AbstractAdaptiveStepSizeController:
    """`controller` wrapped in a `SwitchingController` for `field` at states like `y0`
    (`_watching`)."""
    return _watching(SwitchingController, controller, field, y0)
