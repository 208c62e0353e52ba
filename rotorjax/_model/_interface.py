"""The model interface: what every analysis asks of a rotor model, and nothing else.

A model (`AbstractModel`) supplies its vector field in $\tau = n t$ for a contact law and a
speed, its state size, default start and equilibrium, the divergence bound, its outputs at
any node, the reference frequency of `speed_ratio`, its named scalar parameters with their
valid ranges (`parameters`: what `sweep` varies and `identify` fits) and its file layout.
`RotorModel` (the paper's rotor, `rotorjax._model._rigid`) and `FERotor`
(`rotorjax._model._fe`) implement it; the analyses never ask which one they hold.
"""

import abc
import dataclasses
import math
from collections.abc import Mapping

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._custom_types import Scalar, State
from .._results import RESULTS, message
from ._contact import AbstractContact, HardContact
from ._params import ParameterError, concrete_value

DEFAULT_MAX_STEPS = 4000
"""The integrator's default step budget per revolution (a leg of k revolutions gets k
times as many): every model's unless it needs more (`AbstractModel.default_max_steps`)."""


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A named scalar parameter of a model, with its valid range: what a sweep may vary and
    `identify` may fit.

    - `name`: the name a sweep's control and a fit's entry use (`"kc"`, `"seal_1.kc"`).
    - `low`, `high`: the valid range; `strict`: whether `low` itself is excluded.
    - `unit`: the SI unit, for messages.
    - `log`: whether `identify` fits it in log space (a positive parameter); otherwise it
      fits the increment over `scale` (e.g. a cross-coupling stiffness of either sign).
    - `scale`: the linear fit's scale; `fit`: whether `identify` may fit it.
    """

    name: str
    low: float = 0.0
    strict: bool = False
    high: float = math.inf
    unit: str = ""
    log: bool = True
    scale: float = 1.0
    fit: bool = True

    @property
    def range(self) -> str:
        """The valid range as text: "> 0", ">= 0", "any real", "in [a, b]"."""
        if self.low == -math.inf and self.high == math.inf:
            return "any real"
        if self.high == math.inf:
            return f"{'>' if self.strict else '>='} {self.low:g}"
        return f"in {'(' if self.strict else '['}{self.low:g}, {self.high:g}]"

    def check(self, caller: str, values) -> np.ndarray | None:
        """Refuse (a `ParameterError` naming the parameter and its range) concrete `values`
        that are not finite or outside the range; traced values pass. Returns the concrete
        values (None where traced)."""
        v = concrete_value(values)
        if v is None:
            return None
        low_ok = v > self.low if self.strict else v >= self.low
        if not np.all(np.isfinite(v) & low_ok & (v <= self.high)):
            unit = f" {self.unit}" if self.unit else ""
            raise ParameterError(
                self.name,
                f"{caller}: {self.name} must be finite and {self.range}{unit}, got {v}",
            )
        return v


class AbstractModel(eqx.Module):
    """What `rotorjax._integrate._diffeqsolve.integrate` integrates: a rotor model in $\tau = n t$.

    A model supplies its vector field for a contact law and a speed, the size of its
    state, its default start (the static deflection), the divergence bound of its rub
    node and the output map from its state to the four columns $(u_x, u_x', u_y, u_y')$ at
    the rub node that the analyses read. `RotorModel` (the paper's two-degree-of-freedom
    rotor) is the first; a finite-element rotor with a rub at one node is another."""

    state_size: eqx.AbstractClassVar[int]

    @abc.abstractmethod
    def vector_field(self, contact: AbstractContact, speed: Scalar, fast_forcing: bool):
        """The right-hand side `f(tau, x, args)` in $\tau = n t$, with a `switching(x)`
        method (the contact law's switching function at the rub node, or None)."""

    @abc.abstractmethod
    def initial_state(self):
        """The default start: the static deflection under gravity, zero velocity."""

    @abc.abstractmethod
    def divergence_bound(self) -> Scalar:
        """The radius (m) at the rub node beyond which a solve has diverged."""

    @property
    @abc.abstractmethod
    def omega_bar(self) -> Scalar:
        r"""The reference frequency $\bar\omega_n$ (rad/s) of `speed_ratio` $= n/\bar\omega_n$."""

    @abc.abstractmethod
    def output(self, states) -> State:
        """The observed node's $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`): the
        four columns a `Response` keeps and the analyses read (the rub node unless the
        model observes another)."""

    def check_reference_frequency(self, caller: str) -> None:
        """Refuse (a `ParameterError` naming the field and why) a model whose `omega_bar`,
        the reference of `speed_ratio`, is undefined for concrete values that the model
        holds because other analyses take them (an `FERotor`'s free-free K, which modal
        analysis reads). The entry points that resolve a `speed_ratio` call it before any
        work; traced values pass."""

    @property
    def invalid_inputs_message(self) -> str:
        """What a solve's failure for out-of-range traced inputs (`RESULTS.invalid_inputs`)
        means for this model: the ranges of its own fields."""
        return message(RESULTS.invalid_inputs)

    @property
    def member_count(self) -> int | None:
        """None for one model; for a batch of models stacked along a leading member axis
        (`FERotor.stack`, one model per member of a sweep of the speed), the number of
        members."""
        return None

    def equilibrium_solve(self, contact: AbstractContact = HardContact()):
        """The static equilibrium with contact, `x0="equilibrium"`: (the state, whether it
        was found, the residual). A model that has none refuses it (`TypeError`)."""
        raise TypeError(
            f"x0='equilibrium' is not available for a {type(self).__name__} (RotorParams and "
            "FERotor have it); pass x0, a state of the model"
        )

    def default_max_steps(self, speeds) -> int:
        """The step budget per revolution that `max_steps=None` means for solves of this
        model at the shaft speeds `speeds` (rad/s, a number or an array of them):
        `DEFAULT_MAX_STEPS`, unless the model is stiff enough to need more (an
        `FERotor`'s, scaled from its highest natural frequency)."""
        return DEFAULT_MAX_STEPS

    def rub_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ of `states`: what the divergence bound
        is checked against. The observed node's (`output`) unless a model observes
        another node than the rub node."""
        return self.output(states)

    def contact_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ relative to the stator's centre, of
        `states`: what the contact law acts on, and what the divergence bound and the
        analyses that measure contact or penetration read. The rub node's own
        (`rub_output`) unless the model's stator is offset or moves (an `FERotor`'s)."""
        return self.rub_output(states)

    # The named scalar parameters: what sweeps vary, identify fits, files and the CLI name.

    @property
    def parameters(self) -> dict[str, Parameter]:
        """The model's named scalar parameters (name -> `Parameter`), in a stable order:
        what `sweep` may vary (besides the speed) and `identify` may fit."""
        return {}

    def parameter(self, name: str) -> Scalar:
        """The value of the named parameter `name` (one of `parameters`)."""
        raise self.unknown_parameter("parameter", name)

    def with_parameters(self, values: Mapping[str, object]) -> "AbstractModel":
        """This model with the named parameters in `values` replaced (traceable; a value
        may carry a leading member axis when the model's leaves do)."""
        if values:
            raise self.unknown_parameter("with_parameters", next(iter(values)))
        return self

    def unknown_parameter(self, caller: str, name) -> ValueError:
        """The error for a name that is none of `parameters`, listing them."""
        known = ", ".join(self.parameters) or "none"
        return ValueError(
            f"{caller}: {name!r} is not a parameter of this {type(self).__name__} "
            f"(its parameters: {known})"
        )

    @property
    def controls(self) -> tuple[str, ...]:
        """What a sweep or a branch of this model may vary: the speed (`speed_ratio` or
        `speed`) and the named parameters."""
        return ("speed_ratio", "speed") + tuple(self.parameters)

    def with_control(self, name: str, value) -> "AbstractModel":
        """This model with the control `name` (one of `controls`, not the speed) set to
        `value` (traceable, batchable)."""
        return self.with_parameters({name: jnp.asarray(value, dtype=jnp.float64)})

    @property
    def public(self):
        """What a user passes for this model and reads back from a result's `params`: the
        model itself unless it wraps a parameter set (`RotorModel`: its `RotorParams`)."""
        return self

    def node_output(self, states, node: int) -> State:
        """Node `node`'s $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        raise ValueError(f"node_output: a {type(self).__name__} has one node; got node={node}")
