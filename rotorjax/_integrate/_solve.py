r"""Integration of Eqs. (12)-(13) and the `Response` it returns.

Time is the scaled $\tau = n t$ internally (one revolution is $2\pi$); the API takes and
reports SI quantities, and `Response.t` gives physical time. States are
$(u_x, u_x', u_y, u_y')$ with primes $d/d\tau$: multiply the velocity components by $n$ for
m/s.

A solve runs in two legs. The transient leg integrates the first `transient = revolutions - keep`
revolutions saving only its end point. The kept leg forces the step-size controller to
land exactly on every $\tau = 2\pi k$ (diffrax's `ClipStepSizeController(step_ts=...)`), so
the Poincaré points are step end points, never an interpolation across a contact kink;
the waveform samples in between come from the solver's dense output.

**Divergence bound.** A solve stops and fails (`success=False`, result code 5) as soon as
the deflection leaves

$$|u| = \sqrt{u_x^2 + u_y^2} > \max(100\,\delta,\ 10\,|u_s|),$$

where $u_s$ is the static deflection of the linear support under gravity
(`RotorParams.static_deflection`; taken as 0 where it is undefined). The stator holds a
rubbing rotor within a few clearances (a penetration of one clearance already needs a
contact force $k_c\delta$, far above the imbalance force $m e n^2$ of every case of the
paper), and a rotor off the stator moves about its static deflection, so a state 100
clearances out, or ten times the static sag where gravity alone puts the rotor far from
the centre, is no response of the model but a numerical blow-up (too loose tolerances)
or a unit slip (metres given for clearances). The test is a boolean diffrax `Event`
checked after every step (`_diffeqsolve.model_divergence_event`, which `integrate` adds to
every solve), at every node the model watches (`AbstractModel.divergence_bounds`: each
force element's node of an `FERotor`, against its own bound); `simulate`, `sweep`,
`periodic_orbit`, `lyapunov` and `identify` all integrate with it. An initial state beyond
$\max(10\,\delta, 10\,|u_s|)$ draws a warning (`check_initial_state`).

**Parameter values checked in the computation.** Concrete parameter values are checked
when a `RotorParams` is made (a `ValueError`); traced ones (under `jit`, `vmap`, `grad`)
are checked inside the solve (`invalid_inputs`): a non-finite value anywhere, m or
delta <= 0, a negative kxx, kyy, c, e, kc or mu, or a contact law's own parameter out of
range make the result fail with result code 6, NaN data.
"""

import dataclasses
import math
import warnings
from typing import Literal, NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import (
    Array,
    BoolScalar,
    Float,
    IntScalar,
    Poincare,
    Scalar,
    State,
    Taus,
    Waveform,
)
from .._layout import REVOLUTION_ATTRS, Layout, dims_for, layout_of, register, scalars
from .._model._contact import AbstractContact, HardContact
from .._model._dataset import AbstractSavable
from .._model._interface import AbstractModel, Parameter
from .._model._misc import check_int, resolve_speed, resolve_start
from .._model._params import RotorParams, concrete_value
from .._model._rigid import as_model, each_member, each_omega_bar
from .._model._rigid import DIVERGENCE_STATIC as DIVERGENCE_STATIC
from .._model._rigid import divergence_bound as divergence_bound
from .._results import RESULTS, AbstractCodedResult, message
from ._diffeqsolve import SOLVE_OUTCOMES, Span, integrate
from ._settings import Integration, integration
from ._settings import default_solver as default_solver

TWO_PI = 2.0 * math.pi


def solve_reasons(result, codes: np.ndarray, culprits: str = "") -> list[str]:
    """The words for the flat solve `codes` of `result` (a `Response` or `Sweep`, whose
    `outcomes` name them): a divergence names the bounds' values (m, one for each node the
    check watches, `AbstractModel.divergence_bounds`) unless they are traced
    (eager `jax.grad` with respect to delta); invalid inputs name the `culprits`, the inputs
    found out of range (empty where none can be named: traced tolerances are not kept)."""
    shape = np.shape(result.success)
    bound = concrete_value(each_member(result.params, shape, lambda m: m.divergence_bounds()))
    bounds = np.full(shape + (1,), np.nan) if bound is None else np.asarray(bound)
    words = []
    for c, b in zip(codes, bounds.reshape(-1, bounds.shape[-1])):
        outcome = result.outcomes[int(c)]
        text = message(outcome)
        if outcome is RESULTS.diverged and not np.any(np.isnan(b)):
            if b.size == 1:
                text = f"{text}; here the bound is {float(b[0]):.4g} m"
            else:
                values = ", ".join(f"{float(v):.4g}" for v in b)
                text = f"{text}; here the bounds at the elements' nodes are {values} m"
        elif outcome is RESULTS.invalid_inputs:
            text = as_model(result.params).invalid_inputs_message
            text = f"{text}; here {culprits}" if culprits else text
        words.append(text)
    return words


def _culprits(params, contact: AbstractContact, speed) -> str:
    """The inputs of a result that are out of range, as ``"speed = 0"``: a value that is
    not finite, a named parameter outside its range (`AbstractModel.parameters`), a speed
    <= 0; empty where they cannot be read (traced) or are in range."""
    model = as_model(params)
    values = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if value is None or f.metadata.get("static", False):
            continue
        if isinstance(value, tuple):  # a model's force elements: by their parameters' names
            values.update({n: concrete_value(model.parameter(n)) for n in model.parameters})
        else:
            values[f.name] = concrete_value(value)
    values["speed"] = concrete_value(speed)
    if any(v is None for v in values.values()):
        return ""
    ranges = {**model.parameters, "speed": Parameter("speed", 0.0, True)}
    bad = [
        f"{name} = {v.ravel()[0] if v.size == 1 else v}"
        for name, v in values.items()
        if not np.all(np.isfinite(v)) or (name in ranges and not np.all(ranges[name].contains(v)))
    ]
    valid = concrete_value(contact.valid())
    if valid is not None and not np.all(valid):
        bad.append(f"the contact law {contact!r}")
    return ", ".join(bad)


def invalid_inputs(
    params: RotorParams, contact: AbstractContact, speed, x0, rtol, atol
) -> BoolScalar:
    """True where a (traced) input is out of the model's range: a value that is not
    finite, a named parameter outside its range (`AbstractModel.parameters`), `speed` <= 0,
    `rtol` outside (0, 1), `atol` <= 0, or the contact law's own parameters out of range."""
    model = as_model(params)
    fields = jax.tree_util.tree_leaves(params)
    finite = [jnp.all(jnp.isfinite(jnp.asarray(v))) for v in fields]
    finite += [jnp.all(jnp.isfinite(jnp.asarray(v))) for v in (speed, x0, rtol, atol)]
    bad = ~jnp.all(jnp.stack(finite))
    for name, parameter in model.parameters.items():
        bad = bad | ~jnp.all(parameter.contains(model.parameter(name)))
    # A zero speed never reaches the end time; a zero rtol passes every step untested.
    bad = bad | jnp.any(jnp.asarray(speed) <= 0)
    bad = bad | jnp.any(jnp.asarray(rtol) <= 0) | jnp.any(jnp.asarray(rtol) >= 1)
    bad = bad | jnp.any(jnp.asarray(atol) <= 0)
    return bad | ~contact.valid()


def nan_unless(ok: BoolScalar, data, inputs):
    """`data` where `ok`, NaN where not, in value and in every derivative with respect to
    `inputs` (a pytree; its inexact arrays are the ones differentiated).

    A product `data * where(ok, 1, nan)` alone poisons the cotangent that reaches `data`,
    but the reverse pass of a solve that stopped early drops it (the steps after the stop
    carry no cotangent back), which would leave a reverse-mode derivative of 0. Each input
    is therefore also tied to the output by a term that is zero in value and derivative on
    success and NaN in both on failure: forward and reverse mode alike see NaN."""
    leaves = jax.tree_util.tree_leaves(eqx.filter(inputs, eqx.is_inexact_array))
    # 0 in value for every finite input, with derivative 0 in each (an infinite one is
    # invalid and fails the solve anyway).
    zero = sum(jnp.sum(jnp.where(jnp.isfinite(x), x, 0.0) * 0.0) for x in leaves)
    return data * jnp.where(ok, 1.0, jnp.nan) + jnp.where(ok, 0.0, jnp.nan) * zero


def check_initial_state(model: AbstractModel, x0: State, caller: str) -> None:
    """Warn (eagerly) when a concrete initial state lies far outside the clearance, beyond
    max(10 delta, 10 |static deflection|) at the rub node: most likely a unit slip."""
    x = concrete_value(x0)
    delta = concrete_value(model.clearance)
    bound = concrete_value(model.start_bound())
    if x is None or delta is None or bound is None:
        return
    u = np.asarray(model.contact_output(x))
    _warn_far_start(np.hypot(u[..., 0], u[..., 2]), bound, delta, caller)


def check_initial_states(members: AbstractModel, x0s, caller: str) -> None:
    """`check_initial_state` of each member of a batch of models (a sweep's), each start
    `x0s[i]` against its own model's bound."""
    batch = np.shape(x0s)[0]
    delta = np.asarray(each_member(members, (batch,), lambda m: m.clearance))
    bound = np.asarray(each_member(members, (batch,), lambda m: m.start_bound()))
    u = np.asarray(each_member(members, (batch,), lambda m, x: m.contact_output(x), x0s))
    r = np.hypot(u[:, 0], u[:, 2])
    _warn_far_start(r, bound, delta, caller)


def _warn_far_start(r, bound, delta, caller: str) -> None:
    if np.any(r > bound):
        warnings.warn(
            f"rotorjax.{caller}: the initial deflection |u| = {float(np.max(r)):.3g} m is "
            f"{float(np.max(r) / np.max(delta)):.3g} clearances (delta = {float(np.max(delta)):.3g} "
            "m), far outside the clearance: x0 is in metres, (ux, ux', uy, uy') with primes "
            "d/dtau; was it given in clearances, millimetres, or as a speed in m/s? A state "
            "beyond the divergence bound max(100 delta, 10 |static deflection|) fails at once.",
            RuntimeWarning,
            stacklevel=4,
        )


class Response(AbstractCodedResult, AbstractSavable):
    """The steady-state response of one simulation.

    **Fields:**

    - `params`: the `RotorParams` simulated; `contact`: the contact law; `speed`: shaft
      speed $n$ (rad/s).
    - `tau`: sample times of the kept revolutions in $\\tau = n t$ (rad), shape
      `(keep * samples_per_revolution,)`, uniformly spaced and starting at a whole revolution,
      so an FFT of the waveform sees whole revolutions.
    - `waveform`: the state at `tau`, shape `(keep * samples_per_revolution, 4)`.
    - `poincare`: the state at $\\tau = 2\\pi k$ for the last `keep` revolutions
      ($k = $ `revolutions - keep, ..., revolutions - 1`), shape `(keep, 4)`; each is a step end
      point of the integrator.
    - `final_state`: the state at $\\tau = 2\\pi\\,$`revolutions`, where a continuation starts
      (for an `FERotor`, its whole state $(q, q')$; `tau`, `waveform` and `poincare` hold its
      rub node's $(u_x, u_x', u_y, u_y')$).
    - `success`, `result`: whether the solve succeeded, and a code that `reason` explains
      (1 step budget, 2 integrator failure, 3 non-finite state, 4 no equilibrium, 5 divergence beyond
      $\\max(100\\delta, 10|u_s|)$, 6 invalid traced inputs; see the module docstring).
      A failed solve's `waveform`, `poincare` and `final_state` are NaN (their derivatives
      too), never a truncated orbit.
    - `num_steps`, `num_rejected`: integrator steps taken (accepted and rejected) and
      rejected.
    - `samples_per_revolution`: waveform samples per revolution.
    - `solver`, `rtol`, `atol`, `max_steps`: the integrator settings `simulate` ran with
      (its repr, tolerances, step budget per revolution), recorded for the result files;
      None for a solve run under a transformation with traced tolerances.
    - `states`: for a model whose state is more than the observed node's four columns (an
      `FERotor`), its whole state at `tau`, shape `(keep * samples_per_revolution,
      state_size)`, from which `at(node)` reads any node; None for `RotorParams` (whose
      state is the waveform).
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar
    tau: Taus
    waveform: Waveform
    poincare: Poincare
    final_state: State
    success: BoolScalar
    result: IntScalar
    num_steps: IntScalar
    num_rejected: IntScalar
    samples_per_revolution: int = eqx.field(static=True)
    solver: str | None = eqx.field(static=True, default=None)
    rtol: float | None = eqx.field(static=True, default=None)
    atol: float | None = eqx.field(static=True, default=None)
    max_steps: int | None = eqx.field(static=True, default=None)
    states: Float[Array, "tau state"] | None = None

    @property
    def speed_ratio(self) -> Scalar:
        r"""$n / \bar\omega_n$, each member's against its own model's $\bar\omega_n$ when
        the result is batched (`jax.vmap`)."""
        return self.speed / each_omega_bar(self.params, jnp.shape(self.speed))

    def at(self, node: int) -> "Response":
        """This response observed at `node`: the same solve, whose `waveform` and `poincare`
        hold `node`'s $(u_x, u_x', u_y, u_y')$ and whose `params` is the model observed
        there (`FERotor.observed_at`); what `simulate(rotor.observed_at(node), ...)` gives.

        **Arguments:** `node`: a node of the rotor, in [0, nodes - 1].

        **Returns:** a `Response`. `TypeError` for a response of `RotorParams`, which has
        one node (the disc), or of a model without nodes."""
        if self.states is None:
            raise TypeError(
                f"Response.at: only a response of a model with nodes (an FERotor) can be "
                f"observed at another node; this one is of {type(self.params).__name__}, "
                "whose one node (the disc) is the waveform already"
            )
        model = as_model(self.params).observed_at(node)
        out = model.output(self.states)
        return dataclasses.replace(
            self,
            params=model,
            waveform=out,
            poincare=out[..., :: self.samples_per_revolution, :],
        )

    @property
    def t(self) -> Taus:
        """Sample times in seconds."""
        return self.tau / self.speed

    @property
    def ux(self):
        return self.waveform[..., 0]

    @property
    def uy(self):
        return self.waveform[..., 2]

    @property
    def r(self):
        """Radial deflection $r = \\sqrt{u_x^2 + u_y^2}$ (m) at `tau`."""
        return jnp.hypot(self.waveform[..., 0], self.waveform[..., 2])

    @property
    def velocity(self):
        """$(\\dot u_x, \\dot u_y)$ in m/s at `tau`, shape `(samples, 2)`."""
        return self.waveform[..., 1::2] * self.speed[..., None, None]

    outcomes = SOLVE_OUTCOMES
    failure = "the solve failed"

    def describe(self, codes: np.ndarray) -> list[str]:
        """The words for `codes`, with the divergence bound's value and, for an unbatched
        result, the inputs found out of range."""
        culprits = _culprits(self.params, self.contact, self.speed) if codes.size == 1 else ""
        return solve_reasons(self, codes, culprits)


def _response_coords(response) -> dict:
    tau = np.asarray(response.tau)
    speed = np.asarray(response.speed)
    keep = np.shape(response.poincare)[-2]
    first = round(float(tau.ravel()[0]) / (2 * math.pi)) if tau.size else 0
    dims = ("tau",) if tau.ndim == 1 else dims_for("tau", tau.ndim, layout_of(Response))
    return {
        # The Response's own t (jax's division), so that the coordinate equals response.t.
        "time": (
            dims,
            np.asarray(response.tau / jnp.asarray(speed)[..., None]),
            {"long_name": "time t = tau / n", "units": "s"},
        ),
        "revolution": (("revolution",), first + np.arange(keep), REVOLUTION_ATTRS),
    }


register(
    Response,
    Layout(
        dims={
            **scalars("params", "speed", "success", "result", "num_steps", "num_rejected"),
            "tau": ("tau",),
            "waveform": ("tau", "component"),
            "poincare": ("revolution", "component"),
            "final_state": ("component",),
            "states": ("tau", "state"),
        },
        states=("final_state", "states"),
        units={
            "tau": "rad",
            "waveform": "m",
            "poincare": "m",
            "final_state": "m",
            "states": "m",
            "speed": "rad/s",
            "num_steps": "1",
            "num_rejected": "1",
        },
        long_names={
            "tau": "tau: shaft angle n t (rad)",
            "waveform": "state (ux, ux', uy, uy') over the kept revolutions; primes are d/dtau",
            "poincare": "state at tau = 2 pi k",
            "final_state": "state at the end of the last revolution",
            "states": "the model's whole state (q, q') at tau (an FERotor's); primes are d/dtau",
            "speed": "shaft speed n",
            "success": "the solve succeeded",
            "result": "failure code (0: success)",
        },
        coords=("tau",),
        derived=_response_coords,
    ),
)


class Window(NamedTuple):
    """What a solve keeps: `revolutions` integrated in all, the last `keep` of them
    sampled `samples_per_revolution` times each (static)."""

    revolutions: int
    keep: int
    samples_per_revolution: int


class _Stats(NamedTuple):
    """A solve's failure code and its steps taken (accepted and rejected) and rejected."""

    code: IntScalar
    steps: IntScalar
    rejected: IntScalar

    def after(self, sol: diffrax.Solution, code: IntScalar) -> "_Stats":
        """These stats followed by those of `sol` (result `code`): the first failure
        stands."""
        return _Stats(
            jnp.where(self.code == 0, code, self.code),
            self.steps + sol.stats["num_steps"],
            self.rejected + sol.stats["num_rejected_steps"],
        )


def _transient(model, settings: Integration, speed, x0, skip: int, opaque: bool = False):
    """The transient leg: `skip` revolutions from `x0` saving only the end. Returns the
    end state and the `_Stats` (all 0 when `skip` is 0). `opaque`: times opaque to XLA
    (`opaque_times`), for the switching controller."""
    y = jnp.asarray(x0, dtype=jnp.float64)
    zero = jnp.asarray(0)
    if skip == 0:
        return y, _Stats(zero, zero, zero)
    sol, code = integrate(model, settings, speed, y, Span(0.0, TWO_PI * skip, skip, opaque))
    return sol.ys[-1], _Stats(zero, zero, zero).after(sol, code)


def solve_window(
    params: RotorParams, speed: Scalar, x0: State, settings: Integration, window: Window
):
    """The traceable solve behind `simulate` (and every sweep member). Not jitted itself.

    `settings.max_steps` is the step budget per revolution: each leg gets it times its
    revolutions. `settings.control`: "switching" keeps steps off the contact law's kink,
    which derivatives need; "landing" only retries a rejected step across it to end next
    to the crossing, for solves that are not differentiated (both in
    `rotorjax._integrate._controller`). With "switching", the legs' start and end times are
    opaque to XLA (`opaque_times`). `params`: `RotorParams` or a model (`AbstractModel`)."""
    model = as_model(params)
    skip = window.revolutions - window.keep
    opaque = settings.control == "switching"
    y, stats = _transient(model, settings, speed, x0, skip, opaque)
    taus = _sample_times(window)
    ends = TWO_PI * (skip + jnp.arange(window.keep + 1, dtype=jnp.float64))
    span = Span(ends[0], ends[-1], window.keep, opaque)
    sol, code = integrate(model, settings, speed, y, span, diffrax.SaveAt(ts=taus), ends)
    return _response(params, speed, x0, settings, window, sol.ys, stats.after(sol, code))


def max_contact_radius(
    params: RotorParams, speed: Scalar, x0: State, settings: Integration, samples: int
) -> Scalar:
    """The largest radius (m) of the primary rub's node relative to its stator's centre
    (`AbstractModel.contact_output`) at `samples` points a revolution, over the one
    revolution from `x0` (at a whole revolution: the forcing's phase 0): `solve_window`
    of `Window(1, 1, samples)`, the same solve and samples, its states reduced to their
    radius as they are saved; NaN where that solve's `Response` fails.

    Why not `solve_window`: under `vmap` a solve copies its saved samples at every step,
    and the radius is one number a sample against the whole state."""
    model = as_model(params)
    window = Window(1, 1, samples)
    taus = _sample_times(window)
    ends = TWO_PI * jnp.arange(2, dtype=jnp.float64)

    def radius(t, y, args):
        w = model.contact_output(y)
        return jnp.hypot(w[0], w[2])

    y = jnp.asarray(x0, dtype=jnp.float64)
    span = Span(ends[0], ends[-1], 1, settings.control == "switching")
    sol, code = integrate(model, settings, speed, y, span, diffrax.SaveAt(ts=taus, fn=radius), ends)
    # As `_response`: a solve that failed, a non-finite sample, a start beyond the bounds,
    # invalid inputs.
    failed = (code != 0) | ~jnp.all(jnp.isfinite(sol.ys)) | model.beyond_bounds(y)
    failed = failed | invalid_inputs(
        model.public, settings.contact, speed, x0, settings.rtol, settings.atol
    )
    return jnp.where(failed, jnp.nan, jnp.max(sol.ys[:-1]))


def _sample_times(window: Window):
    """The kept leg's sample times in tau: `window.samples_per_revolution` a revolution
    from the end of the transient, and the end."""
    skip = window.revolutions - window.keep
    n_samples = window.keep * window.samples_per_revolution
    return TWO_PI * (skip + jnp.arange(n_samples + 1) / window.samples_per_revolution)


def _response(params, speed, x0, settings: Integration, window: Window, ys, stats) -> Response:
    """The `Response` of a solve whose kept leg sampled `ys` at `_sample_times(window)`
    (the last sample at the end; `stats` its `_Stats`), with the failure checks every solve
    shares: a non-finite state, a start beyond the divergence bound, invalid traced
    inputs; NaN data on failure."""
    contact, rtol, atol = settings.contact, settings.rtol, settings.atol
    samples_per_revolution = window.samples_per_revolution
    taus = _sample_times(window)
    code = jnp.where(
        (stats.code == 0) & ~jnp.all(jnp.isfinite(ys)), Response.code(RESULTS.nonfinite), stats.code
    )
    model = as_model(params)
    beyond = model.beyond_bounds(jnp.asarray(x0, dtype=jnp.float64))
    code = jnp.where(beyond, Response.code(RESULTS.diverged), code)
    invalid = invalid_inputs(model.public, contact, speed, x0, rtol, atol)
    code = jnp.where(invalid, Response.code(RESULTS.invalid_inputs), code)
    success = code == 0
    ys = nan_unless(success, ys, (model, contact, speed, x0, rtol, atol))
    # The observed node's columns; the last sample is the whole state, where a solve
    # continues. A model with more than those four keeps its whole trajectory (`states`,
    # for `Response.at`): keep * samples_per_revolution * state_size floats, which a sweep
    # member drops (it returns only the Poincare points and the final state).
    out = model.output(ys)
    states = None if model.output_is_state else ys[:-1]
    return Response(
        params=model.public,
        contact=contact,
        speed=jnp.asarray(speed, dtype=jnp.float64),
        tau=taus[:-1],
        waveform=out[:-1],
        poincare=out[:-1:samples_per_revolution],
        final_state=ys[-1],
        success=success,
        result=code,
        num_steps=stats.steps,
        num_rejected=stats.rejected,
        samples_per_revolution=samples_per_revolution,
        states=states,
    )


def member_settings(settings: Integration) -> Integration:
    """The derivative-free settings of a vmapped member (sweeps): `LandingController`,
    `diffrax.ForwardMode()`, the fast forcing (see `solve_by_revolution`)."""
    return dataclasses.replace(
        settings, control="landing", fast_forcing=True, adjoint=diffrax.ForwardMode()
    )


def solve_by_revolution(
    params: RotorParams, speed: Scalar, x0: State, settings: Integration, window: Window
) -> Response:
    """`solve_window` for vmapped members (sweeps): the same transient leg, then the kept leg as
    a `lax.scan` of one-revolution solves, each from the state the last one ended at.

    Why: under `jax.vmap` a while loop whose members stop at different steps runs its
    body on all of them and selects, every step, the new or the old value of its whole
    carry, so a kept leg saving `keep * samples_per_revolution` samples copies that buffer
    at every step (its cost grew with `keep`). Here each solve saves at most one
    revolution's samples and the scan stacks them. Every revolution's end is a step end,
    as with `solve_window`'s clipped steps; each solve picks its first step afresh (diffrax's
    initial step selection, two evaluations of the vector field). Derivative-free
    (`member_settings`): the PID control with `LandingController` (a rejected step across
    the hard law's kink is retried ending next to it; keeping steps off the kink is for
    derivatives, and vmapped it costs more per step than the steps it saves),
    `diffrax.ForwardMode()` (plain while loops; a sweep is never reverse-differentiated),
    the fast forcing.

    `settings.max_steps` is the step budget per revolution: the transient leg gets it
    times its revolutions, every kept revolution it once. A revolution that fails ends
    the solve: the later revolutions take no steps (their interval is empty) and the
    result is failed, its data NaN."""
    model = as_model(params)
    settings = member_settings(settings)
    skip = window.revolutions - window.keep
    per_revolution = window.samples_per_revolution
    y, stats = _transient(model, settings, speed, x0, skip)
    # Sample offsets within a revolution, the last at its end.
    offsets = TWO_PI * jnp.arange(1, per_revolution + 1) / per_revolution

    def revolution(carry, k):
        y, stats = carry
        t0 = TWO_PI * (skip + k)
        # After a failure every later interval is empty: no steps, the state kept.
        span = jnp.where(stats.code == 0, 1.0, 0.0)
        # The samples inside the revolution, then its end: the end is the step's own end
        # point (not the dense output there), so that keeping samples adds no step.
        saveat = (
            diffrax.SaveAt(t1=True)
            if per_revolution == 1
            else diffrax.SaveAt(ts=t0 + span * offsets[:-1], t1=True)
        )
        sol, code = integrate(model, settings, speed, y, Span(t0, t0 + span * TWO_PI), saveat)
        # This revolution's samples: its start, then all but its end.
        return (sol.ys[-1], stats.after(sol, code)), jnp.concatenate([y[None], sol.ys[:-1]])

    (y, stats), samples = jax.lax.scan(
        revolution, (y, stats), jnp.arange(window.keep, dtype=jnp.float64)
    )
    ys = jnp.concatenate([samples.reshape(-1, model.state_size), y[None]])
    return _response(params, speed, x0, settings, window, ys, stats)


_solve_jit = eqx.filter_jit(solve_window)


def flow_map(
    z: State,
    params: RotorParams,
    speed: Scalar,
    settings: Integration,
    revolutions: int,
    refine=None,
):
    """$P^k(z\\delta)/\\delta$ for k = `revolutions`, from $\\tau = 0$: the k-fold
    once-per-revolution map in clearance units (Floquet analysis, Lyapunov exponents), and
    whether the solve succeeded. Forward-mode differentiable: the steps are kept off the
    contact kink (`SwitchingController`), the adjoint is `diffrax.ForwardMode()`.
    `settings.max_steps`: the step budget per revolution. `refine`: extra times (in
    [0, 2πk]) the integrator must step to.

    The steps land on every revolution's end (`ClipStepSizeController`) only where there is
    more than one revolution or a `refine`: one revolution ends where the solve does
    (under `vmap` the clipping controller made each step of a one-revolution solve
    costlier). The times are opaque to XLA (`opaque_times`). `params`: `RotorParams` or a
    model (`AbstractModel`, e.g. an `FERotor`; `z` its whole state)."""
    settings = dataclasses.replace(settings, control="switching", adjoint=diffrax.ForwardMode())
    ends = TWO_PI * jnp.arange(1, revolutions + 1, dtype=jnp.float64)
    step_ts = None
    if revolutions > 1 or refine is not None:
        step_ts = ends if refine is None else jnp.concatenate([ends, refine])
    span = Span(0.0, ends[-1], revolutions, opaque=True)
    model = as_model(params)
    delta = model.clearance
    sol, _ = integrate(model, settings, speed, z * delta, span, step_ts=step_ts)
    out = sol.ys[-1] / delta
    ok = (sol.result == diffrax.RESULTS.successful) & jnp.all(jnp.isfinite(out))
    beyond = model.beyond_bounds(z * delta)
    bad = invalid_inputs(model.public, settings.contact, speed, z, settings.rtol, settings.atol)
    return out, ok & ~beyond & ~bad


def _without_equilibrium(response: Response, found) -> Response:
    """`response` marked failed (code 4, NaN data) where no equilibrium was `found`."""

    def nan(a):
        return nan_unless(found, a, (response.params, response.contact, response.speed))

    if response.states is not None:
        response = eqx.tree_at(lambda r: r.states, response, nan(response.states))
    return eqx.tree_at(
        lambda r: (r.waveform, r.poincare, r.final_state, r.success, r.result),
        response,
        (
            nan(response.waveform),
            nan(response.poincare),
            nan(response.final_state),
            response.success & found,
            jnp.where(found, response.result, Response.code(RESULTS.no_equilibrium)),
        ),
    )


def simulate(
    params: RotorParams | AbstractModel,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int,
    keep: int,
    samples_per_revolution: int = 128,
    x0: State | Literal["equilibrium"] | None = None,
    contact: AbstractContact = HardContact(),
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol=1e-9,
    atol=1e-13,
    max_steps: int | None = None,
    adjoint: diffrax.AbstractAdjoint = diffrax.RecursiveCheckpointAdjoint(),
) -> Response:
    r"""Simulate the rotor for `revolutions` revolutions and keep the last `keep`.

    Integrates Eqs. (12)-(13) from $\tau = 0$ to $2\pi\,$`revolutions` with an adaptive
    Runge-Kutta method at the paper's tolerances (rtol $10^{-9}$, atol $10^{-13}$ m).

    **Arguments:**

    - `params`: the `RotorParams`, or an `FERotor` (the `Response` then holds its rub
      node's columns, and `final_state` its whole state $(q, q')$).
    - `speed_ratio`: shaft speed as $n/\bar\omega_n$; or `speed`: $n$ in rad/s. Exactly one.
    - `revolutions`: revolutions to integrate in all (the paper uses 500, or 1500 at low
      damping); `keep`: the last revolutions to return, 1 <= keep <= revolutions (the
      first `revolutions - keep` are the transient).
    - `samples_per_revolution`: waveform samples per kept revolution.
    - `x0`: initial state $(u_x, u_x', u_y, u_y')$ (m, primes $d/d\tau$); None for the
      paper's static deflection with zero velocity; "equilibrium" for the static
      equilibrium including contact (`equilibrium_state`); where none is found the
      `Response` reports it (`success=False`, a `reason`, NaN data), it does not raise.
      For an `FERotor`: None (its static deflection), "equilibrium" (`K q = f_g + f_c`
      with the contact at the rub node) or its whole state $(q, q')$.
    - `contact`: `HardContact()` (the paper's law) or `SmoothContact(width)`.
    - `solver`: a diffrax adaptive solver; default `Tsit5(scan_kind="bounded")`.
    - `rtol`, `atol`: tolerances of the PID step-size controller (atol in metres).
    - `max_steps`: the integrator's step budget per revolution; the transient leg gets
      `max_steps * (revolutions - keep)`, the kept one `max_steps * keep`. None (default):
      4000 for `RotorParams`; for an `FERotor`, scaled from its highest natural frequency
      against the speed where that needs more (`FERotor.default_max_steps`).
    - `adjoint`: diffrax adjoint; `diffrax.ForwardMode()` for forward-mode derivatives.

    **Returns:** a `Response`. A failed solve (step budget exhausted, divergence beyond
    $|u| > \max(100\delta, 10|u_s|)$, invalid traced parameter values) has
    `success=False`, a `reason`, and NaN data; a warning is issued when called eagerly. An
    initial state beyond $\max(10\delta, 10|u_s|)$ warns (a likely unit slip).

    Jitted once per (revolutions, keep, samples_per_revolution, solver, contact type); parameter
    values, speed and x0 are traced, so new values do not recompile.
    """
    caller = "simulate"
    revolutions = check_int(caller, "revolutions", revolutions)
    keep = check_int(caller, "keep", keep, 1, revolutions)
    samples_per_revolution = check_int(caller, "samples_per_revolution", samples_per_revolution)
    model = as_model(params, caller)
    n = resolve_speed(model, speed_ratio, speed, caller)
    settings = integration(
        caller,
        contact=contact,
        solver=solver,
        rtol=rtol,
        atol=atol,
        max_steps=max_steps,
        model=model,
        speeds=n,
        adjoint=adjoint,
    )
    # A failed equilibrium is a numerical failure: reported in the Response, not raised.
    state, found = resolve_start(model, x0, contact, caller, n)
    check_initial_state(model, state, caller)
    window = Window(revolutions, keep, samples_per_revolution)
    response = _solve_jit(model, n, state, settings, window)
    if found is not True:
        response = _without_equilibrium(response, found)
    tolerances = concrete_value(rtol), concrete_value(atol)
    if all(t is not None and t.ndim == 0 for t in tolerances):
        response = dataclasses.replace(
            response,
            solver=repr(settings.solver),
            rtol=float(tolerances[0]),
            atol=float(tolerances[1]),
            max_steps=settings.max_steps,
        )
    ok = concrete_value(response.success)
    if ok is not None and not np.all(ok):
        warnings.warn(
            f"rotorjax.simulate: the solve failed: {response.reason}", RuntimeWarning, stacklevel=2
        )
    return response
