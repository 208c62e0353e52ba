"""The model interface: what every analysis asks of a rotor model, and nothing else.

A model (`AbstractModel`) supplies its vector field in $\tau = n t$ for a contact law and a
speed, its state size, default start and equilibrium, the divergence bound, its outputs at
any node, the reference frequency of `speed_ratio`, its named scalar parameters with their
valid ranges (`parameters`: what `sweep` varies and `identify` fits) and its file layout;
and it answers what an analysis would otherwise learn from its type: its clearance, whether
its output is its whole state (`output_is_state`), its nodes, its damping ratio and
eccentricity where it has one, whether it has a modal analysis, how a refusal writes its
state, and what a sweep store records of it (`describe`). `RotorModel` (the paper's rotor, `rotorjax._model._rigid`) and `FERotor`
(`rotorjax._model._fe`) implement it; the analyses never ask which one they hold.
"""

import abc
import dataclasses
import hashlib
import math
from collections.abc import Mapping

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Scalar, State
from .._results import RESULTS, message
from ._contact import AbstractContact, HardContact
from ._entries import (
    batch_axes,
    check_parameters,
    file_root,
    file_type,
    module_entries,
    module_from_entries,
)
from ._params import ParameterError, concrete_value

DIVERGENCE_CLEARANCES = 100.0
"""The divergence bound in clearances: |u| > max(100 delta, 10 |static deflection|)."""
DIVERGENCE_STATIC = 10.0
"""The divergence bound's multiple of the linear static deflection's magnitude."""


def model_type(name, key: str) -> type:
    """The model class (a subclass of `AbstractModel`, defined and imported) that a file's
    entry `key` names `name`; an `EntryError` naming `key` otherwise."""
    return file_type(name, key, AbstractModel)


DEFAULT_MAX_STEPS = 4000
"""The integrator's default step budget per revolution (a leg of k revolutions gets k
times as many): every model's unless it needs more (`AbstractModel.default_max_steps`)."""

CONTACT_STIFFNESS, FRICTION, CLEARANCE = "contact_stiffness", "friction", "clearance"
ROLES = ("", CONTACT_STIFFNESS, FRICTION, CLEARANCE)
r"""What a parameter is to the analyses that treat every contact's parameters alike
(`Parameter.role`): a contact law's stiffness $k_c$ (in the law's units), its friction
coefficient $\mu$, its clearance $\delta$, or "" (anything else)."""


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A named scalar parameter of a model, with its valid range: what a sweep may vary and
    `identify` may fit.

    - `name`: the name a sweep's control and a fit's entry use (`"kc"`, `"seal_1.kc"`).
    - `low`, `high`: the valid range; `strict`: whether `low` itself is excluded.
    - `unit`: the SI unit, for messages.
    - `log`: whether `identify` fits it in log space (a positive parameter); otherwise it
      fits the increment over `scale` (e.g. a cross-coupling stiffness of either sign).
    - `scale`: the linear fit's scale, a traced scalar where it depends on traced
      values of the model; `fit`: whether `identify` may fit it.
    - `role`: one of `ROLES`: `"contact_stiffness"`, `"friction"`, `"clearance"` for a
      contact's (a rub's `kc`, `mu`, `delta`, whatever the element's name), `""` for any
      other. `identify` reads it for its default search bounds, its widened search and
      the free-flight test, `compare_contact_laws` to carry a stiffness to another law's
      units.

    **Raises:** `ValueError` for a `role` not in `ROLES`.
    """

    name: str
    low: float = 0.0
    strict: bool = False
    high: float = math.inf
    unit: str = ""
    log: bool = True
    scale: float = 1.0
    fit: bool = True
    role: str = ""

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError(
                f"Parameter {self.name!r}: role must be one of {ROLES}, got {self.role!r}"
            )

    @property
    def contact_only(self) -> bool:
        """Whether the parameter acts only in contact (a contact's stiffness or friction):
        the rotor's motion clear of the stator does not depend on it."""
        return self.role in (CONTACT_STIFFNESS, FRICTION)

    @property
    def range(self) -> str:
        """The valid range as text: "> 0", ">= 0", "any real", "in [a, b]"."""
        if self.low == -math.inf and self.high == math.inf:
            return "any real"
        if self.high == math.inf:
            return f"{'>' if self.strict else '>='} {self.low:g}"
        return f"in {'(' if self.strict else '['}{self.low:g}, {self.high:g}]"

    def contains(self, values):
        """Whether `values` lie in the range (traceable: a boolean array; NaN is outside)."""
        v = jnp.asarray(values)
        low_ok = v > self.low if self.strict else v >= self.low
        return low_ok & (v <= self.high)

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
                f"{caller}: {self.name!r} must be finite and {self.range}{unit}, got {v}",
            )
        return v


@file_root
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
        r"""The right-hand side `f(tau, x, args)` in $\tau = n t$, with a `switching(x)`
        method: $(g, dg/d\tau)$ of a function whose sign changes where a force's kink is
        crossed (a rub's contact, every element's where several have one), or None where
        no force has a kink (a smooth law, no rub). The step controller watches it
        (`rotorjax._integrate._controller`); None leaves the controller unwrapped."""

    @abc.abstractmethod
    def initial_state(self):
        """The default start: the static deflection under gravity, zero velocity."""

    @abc.abstractmethod
    def divergence_bound(self) -> Scalar:
        """The radius (m) at the rub node beyond which a solve has diverged (with several
        elements, the largest of `divergence_bounds`)."""

    def start_bound(self) -> Scalar:
        """The radius (m) at the rub node beyond which a given start is most likely a unit
        slip (simulate warns): a tenth of `divergence_bound`, unless the model says
        otherwise (an `FERotor`: the largest of its elements' `start_bound`)."""
        return self.divergence_bound() / DIVERGENCE_CLEARANCES * 10.0

    def divergence_bounds(self):
        """The radii (m), shape `(k,)`, beyond which a solve has diverged, one for each of
        the `k` nodes the divergence check watches (`divergence_outputs`): the rub node's
        `divergence_bound()` unless the model says otherwise (an `FERotor`: each
        element's node, with its own bound)."""
        return jnp.reshape(self.divergence_bound(), (1,))

    def divergence_outputs(self, states):
        """The $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`) at the nodes whose
        radii the divergence check compares with `divergence_bounds`, shape (..., k, 4):
        the rub node's relative to the stator's centre (`contact_output`) unless the model
        says otherwise."""
        return self.contact_output(states)[..., None, :]

    def beyond_bounds(self, states):
        """Whether `states` (..., `state_size`) has diverged: the radius at any watched node
        (`divergence_outputs`) beyond its bound (`divergence_bounds`); shape (...)."""
        u = self.divergence_outputs(states)
        return jnp.any(jnp.hypot(u[..., 0], u[..., 2]) > self.divergence_bounds(), axis=-1)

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

    def equilibrium_solve(self, contact: AbstractContact = HardContact(), speed=None):
        """The static equilibrium with contact, `x0="equilibrium"`: (the state, whether it
        was found, the residual), at the shaft speed `speed` (rad/s) where the model's
        forces at rest depend on it (a journal bearing's film). A model that has none
        refuses it (`TypeError`)."""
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

    # What the analyses and identify ask instead of testing a model's type.

    @property
    def clearance(self) -> Scalar:
        r"""The radial clearance $\delta$ (m) at the rub node: the unit of the analyses'
        scaled states ($z = x/\delta$) and of the figures' axes."""
        return self.parameter("delta")

    @property
    def output_is_state(self) -> bool:
        """Whether `output(states)` is the state itself (the paper's rotor, whose state is
        the disc's $(u_x, u_x', u_y, u_y')$): then a `Response` keeps no separate `states`,
        a Poincaré point is a whole state, and a grid of initial $(u_x, u_y)$ (`basins`)
        is a grid of states."""
        return False

    @property
    def nodes(self) -> int:
        """The number of nodes whose outputs `node_output` reads."""
        return 1

    def observed_at(self, node: int | None = None) -> "AbstractModel":
        """This model observed at node `node` in [0, `nodes` - 1]: its `output` is that
        node's; None: at its rub node. A model of one node is its own for None or 0; another
        node is refused (`ValueError`)."""
        if node is None or (not isinstance(node, bool) and node == 0):
            return self
        raise ValueError(
            f"observed_at: a {type(self.public).__name__} has one node, node 0; got node={node!r}"
        )

    @property
    def observes_rub(self) -> bool:
        """Whether the observed node (`output`) is the rub node: then the observed radius
        over `clearance` says where the rotor is in contact."""
        return True

    @property
    def damping_ratio(self) -> Scalar | None:
        r"""The damping ratio $\zeta$ that names the model in a figure's title, or None
        where the model has no one (an `FERotor`'s damping is a matrix)."""
        return None

    @property
    def eccentricity(self) -> Scalar | None:
        r"""The imbalance as one eccentricity $\epsilon$ (m) of the whole rotor, the
        amplitude of the forcing $\epsilon$ that gravity's $g/n^2$ is compared with
        (`gravity_threshold`); None where the unbalance sits at nodes (an `FERotor`'s)."""
        return None

    @property
    def has_modes(self) -> bool:
        """Whether the model has a modal analysis without contact (`natural_frequencies`,
        `mode_shapes`, `critical_speeds`), what `plot.campbell` and
        `plot.mode_shape_figure` draw."""
        return False

    @property
    def state_text(self) -> str:
        """How a refusal writes a state of this model: `"(q, q')"`, or the paper's rotor's
        `"[ux, ux', uy, uy']"`."""
        return "(q, q')"

    def undefined_start_message(self, caller: str) -> str:
        """The refusal of a default start (`initial_state`) that is not finite: what it is,
        why it is undefined, and the fix."""
        return (
            f"{caller}: the default start, the static deflection K q = f_g, is undefined: "
            "the stiffness matrix K is singular; pass x0 (a state "
            f"{self.state_text} of shape ({self.state_size},))"
        )

    def describe(self) -> dict:
        """What a sweep store records of this model, to refuse a store written for another:
        its type, its scalar leaves' values, the SHA-256 of its arrays' bytes and its
        static fields. A field that holds modules (a tuple of force elements) is recorded
        leaf by leaf (`<field><path>`), with its structure (their types and static fields)."""
        out = {"type": type(self).__name__}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.metadata.get("static") or value is None:
                out[f.name] = repr(value)
                continue
            leaves = jax.tree_util.tree_leaves_with_path(value)
            if not (len(leaves) == 1 and leaves[0][0] == ()):
                out[f"{f.name}.structure"] = repr(jax.tree.structure(value))
            for path, leaf in leaves:
                key = f.name + jax.tree_util.keystr(path)
                if np.ndim(leaf) == 0:
                    out[key] = float(leaf)
                else:
                    a = np.ascontiguousarray(np.asarray(leaf, dtype=np.float64))
                    out[key] = {"shape": list(a.shape), "sha256": hashlib.sha256(a).hexdigest()}
        return out

    # The file layout: what `rotorjax.save` writes of a model and `load` rebuilds it from.

    def file_entries(self) -> tuple[dict, dict]:
        """What a file (`rotorjax.save`) holds of this model, by entry name: (static
        entries, JSON values; array entries, arrays kept bit for bit, None where the model
        has none). The default layout (`rotorjax._model._entries`) holds every field: arrays,
        numbers, strings, None, equinox modules (force elements, contact laws) and tuples
        of them, with the layout itself and the nested modules' class names as static
        entries. **Raises:** `TypeError` naming the field for a value it does not hold."""
        return module_entries(self)

    @classmethod
    def from_file_entries(cls, static: dict, arrays: dict, members=None) -> "AbstractModel":
        """The model of this class rebuilt from its `file_entries` (as a file holds them).

        **Arguments:**

        - `static`, `arrays`: the static and array entries, by name.
        - `members`: the member axes of the result that holds the model (a sweep's), or
          None; a batch of models carries them ahead of every array entry.

        **Returns:** the model, every leaf the stored one. The default rebuilds each module
        by its constructor where that takes the module's fields (per member of a batch) and
        must give them back, else field by field with its `__check_init__`, then checks
        every named parameter (`parameters`) against its range, one value per member.

        **Raises:** `EntryError` (`rotorjax._model._entries`) naming the entry that is
        missing, of the wrong kind or refused; `load` names the file with it."""
        lead = batch_axes(arrays, members)
        placed = {}
        model = module_from_entries(cls, static, arrays, lead=lead, placed=placed)
        check_parameters(model, placed, lead)
        return model

    @property
    def stator_centre(self) -> tuple:
        """The stator's centre at rest $(o_x, o_y)$ (m), in the frame of `rub_output`: the
        centre of the clearance circle; (0, 0) unless the stator is offset."""
        return (0.0, 0.0)

    @property
    def nuisances(self) -> tuple[str, ...]:
        """What `identify` may fit of a record beside `parameters`: `"imbalance_phase"` (the
        imbalance force's direction at the keyphasor pulse, `with_imbalance_phase`) and
        `"probe_offset"` (the stator centre in the probes' frame), for a model whose record
        gives its whole state; none by default."""
        return ()

    def with_imbalance_phase(self, imbalance_phase: Scalar | float) -> "AbstractModel":
        r"""This model with its imbalance forcing turned by `imbalance_phase` $\varphi$
        (rad): the forcing at $\tau$ is the unturned one's at $\tau + \varphi$
        (traceable). A model without the nuisance `"imbalance_phase"` is its own for a
        traced or zero phase and refuses a concrete nonzero one (`ValueError`)."""
        value = concrete_value(imbalance_phase)
        if value is not None and np.any(value != 0):
            raise ValueError(
                f"with_imbalance_phase: a {type(self).__name__} has no imbalance phase to "
                f"turn; imbalance_phase must be 0, got {imbalance_phase!r}"
            )
        return self

    @property
    def has_equation_error_estimate(self) -> bool:
        r"""Whether `identify`'s closed-form equation-error start (the weak form of Eqs.
        (12)-(13), linear in $k_c$ and $\mu k_c$) holds for this model: the two-DOF rotor's
        only."""
        return False
