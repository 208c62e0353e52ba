"""The result of `continuation`: a `Branch` of periodic orbits and its `BranchEvent`s
(folds, period doublings, Neimark-Sacker points, grazing), with their file layouts."""

import equinox as eqx
import numpy as np
from jaxtyping import Array, Bool, Complex, Float, Int

from .._custom_types import BoolScalar, Scalar, State
from .._layout import Layout, register, scalars
from .._model._contact import AbstractContact, HardContact
from .._model._dataset import AbstractSavable
from .._model._params import RotorParams
from .._results import RESULTS, AbstractResult

EVENT_KINDS = ("fold", "period_doubling", "neimark_sacker", "grazing")


class BranchEvent(AbstractSavable):
    """A bifurcation or grazing point located on a `Branch`.

    **Fields:**

    - `kind`: "fold", "period_doubling", "neimark_sacker" or "grazing".
    - `value`: the control parameter's value there.
    - `state`: the orbit's state at $\\tau = 0$ (m), shape (s,): s = 4 for `RotorParams`,
      the whole state $(q, q')$ (`state_size`) for an `FERotor`.
    - `multipliers`: its Floquet multipliers (complex, (s,)).
    - `max_radius`: its largest excursion $\\max r/\\delta$.
    - `period`: the period of the branch it lies on.
    """

    value: Scalar
    state: State
    multipliers: Complex[Array, " s"]
    max_radius: Scalar
    kind: str = eqx.field(static=True)
    period: int = eqx.field(static=True)


register(
    BranchEvent,
    Layout(
        dims={
            **scalars("value", "max_radius"),
            "state": ("component",),
            "multipliers": ("multiplier",),
        },
        units={"state": "m", "multipliers": "1", "max_radius": "1"},
    ),
)


class Branch(AbstractResult, AbstractSavable):
    """A continued branch of period-`period` orbits.

    **Fields:**

    - `name`: the control parameter (a name `rotorjax.CONTROLS` lists); `values`: its value
      at each of the N points, in arclength order (event points included).
    - `states`: the orbit's state at $\\tau = 0$ (m), (N, s) (s as for `BranchEvent`: the
      whole state of an `FERotor`); `poincare`: all its Poincaré points, (N, period, s).
    - `multipliers`: Floquet multipliers, (N, s), by decreasing modulus; `stable`: (N,).
    - `max_radius`: $\\max r/\\delta$ over each orbit, (N,); `contacts`: its number of
      separate contact episodes, (N,) (a grazing event changes it).
    - `events`: the located `BranchEvent`s, in arclength order.
    - `children`: branches switched onto at period-doubling points (period 2k), in the order
      of their events.
    - `params`, `speed`: the base parameters; the control overrides one of them.
    - `success`: the branch was followed to the end of the requested range (a failed
      corrector or `max_points` exhausted before it is a failure; the points found are
      kept and valid; no orbit found at the start leaves no points). `reason` says why it
      failed ("success" when it did not); `termination`: why the continuation stopped, in
      words, either way; `result`: the code of its outcome, a `RESULTS` member in the order
      of `Branch.outcomes` (-1: not recorded).
    - `contact`: the contact law the orbits solve (`continuation`'s `contact`).
    """

    values: Float[Array, " N"]
    states: Float[Array, "N s"]
    poincare: Float[Array, "N period s"]
    multipliers: Complex[Array, "N s"]
    stable: Bool[Array, " N"]
    max_radius: Float[Array, " N"]
    contacts: Int[Array, " N"]
    events: tuple[BranchEvent, ...]
    children: tuple["Branch", ...]
    params: RotorParams
    speed: Scalar
    success: BoolScalar
    name: str = eqx.field(static=True)
    period: int = eqx.field(static=True)
    termination: str = eqx.field(static=True)
    contact: AbstractContact = HardContact()
    result: int = eqx.field(static=True, default=-1)

    failure = "the continuation stopped short"
    outcomes = (
        RESULTS.successful,
        RESULTS.max_points_reached,
        RESULTS.corrector_failed,
        RESULTS.boundary_failed,
        RESULTS.no_start_orbit,
    )

    @property
    def reason(self) -> str:
        """Why the continuation stopped short of the range, in words ("success" when it
        did not)."""
        return "success" if bool(np.asarray(self.success)) else self.termination

    def events_of(self, kind: str) -> tuple[BranchEvent, ...]:
        """The events of one `kind`."""
        if kind not in EVENT_KINDS:
            raise ValueError(f"Branch.events_of: kind must be one of {EVENT_KINDS}, got {kind!r}")
        return tuple(e for e in self.events if e.kind == kind)


register(
    Branch,
    Layout(
        dims={
            **scalars("params", "speed", "success"),
            "values": ("point",),
            "states": ("point", "component"),
            "poincare": ("point", "revolution", "component"),
            "multipliers": ("point", "multiplier"),
            "stable": ("point",),
            "max_radius": ("point",),
            "contacts": ("point",),
        },
        states=("states",),
        units={
            "states": "m",
            "poincare": "m",
            "multipliers": "1",
            "max_radius": "1",
            "contacts": "1",
            "speed": "rad/s",
        },
        long_names={
            "values": "control value along the branch (arclength order)",
            "max_radius": "max r / delta over the orbit",
            "contacts": "contact episodes per orbit",
        },
        coords=("values",),
    ),
)
