"""The result of a sweep: `Sweep`, its outcomes (a member's solve, then its exponent's
failures) and its file layout (`rotorjax.save` writes it, `rotorjax.load` reads it)."""

import dataclasses

import equinox as eqx
import numpy as np

from .._analysis._classify import classify_members
from .._analysis._lyapunov import EXPONENT_OUTCOMES
from .._custom_types import Array, Bool, Float, Int
from .._integrate._solve import Response, solve_reasons
from .._layout import PARAM_UNITS, REVOLUTION_ATTRS, Layout, register
from .._model._contact import AbstractContact
from .._model._dataset import AbstractSavable
from .._model._interface import AbstractModel
from .._model._params import RotorParams
from .._model._rigid import each_omega_bar
from .._results import AbstractCodedResult


class Sweep(AbstractCodedResult, AbstractSavable):
    r"""The Poincaré return points of every member of a sweep (and, with `lyapunov=True`,
    the largest Lyapunov exponent of each).

    Members are indexed by the leading axes: `batch` for one control, the grid axes
    `(n1, n2)` for two (`shape`). In `mode="independent"` member `i` is `values[i]`; in
    `mode="follow"` the first half of the members is the upward continuation (values
    ascending) and the second half the downward one (descending), told apart by
    `direction`.

    **Fields:**

    - `name`: the control parameter, or the two of a grid (a tuple); `values`: its value for
      each member, shape `(B,)`, or for a grid the two axes' values (a tuple of 1-D arrays;
      member `[i, j]` has `values[0][i]`, `values[1][j]`).
    - `params`: the `RotorParams` or model (an `FERotor`) of each member, every leaf
      batched along the leading `shape` axes (`omega_bar` asks each member's model).
    - `speed`: shaft speed $n$ of each member (rad/s).
    - `direction`: `0` for independent members, `+1` upward, `-1` downward continuation.
    - `poincare`: states at $\tau = 2\pi k$, $k = $ `revolutions - keep, ..., revolutions - 1`,
      shape `shape + (keep, 4)`; NaN for failed members.
    - `final_state`: each member's state at $\tau = 2\pi\,$`revolutions`, shape `shape + (4,)`.
    - `success`, `result`: per member, whether its solve succeeded and the failure code
      (`reason` gives words).
    - `num_steps`, `num_rejected`: integrator steps (accepted and rejected) and rejected
      steps of each member; -1 with `lyapunov=True` (the tangent propagation's solves are
      not counted).
    - `max_radius`: the largest $r = \sqrt{u_x^2 + u_y^2}$ (m) over one more revolution
      after the end, sampled 64 times: below `params.delta`, a period-1 member touches
      nothing (`"no contact"`); NaN for failed members.
    - `lyapunov`, `lyapunov_stderr`, `lyapunov_tolerance_error`: with `lyapunov=True`, the
      largest exponent per revolution over the `keep` kept revolutions (the same
      computation as `rotorjax.lyapunov(member, revolutions=revolutions, transient=revolutions
      - keep, tolerance_revolutions=...)`), its batch-means standard error and its tolerance
      error; None otherwise.
    - `revolutions`, `mode`: as passed to `sweep`.
    - `order`, `spectrum`: with `sweep(..., spectra=True)`, the full-spectrum orders
      (ascending, < 0 backward whirl), shape `(bins,)`, and each member's whirl amplitude
      (m) at them over its kept revolutions, shape `(B, bins)` (NaN for failed members);
      otherwise None.
    - `solver`, `rtol`, `atol`, `max_steps`: the integrator settings of every member (the
      solver's repr, tolerances, step budget per revolution).
    - `contact`: the contact law every member was integrated with (the `contact` passed to
      `sweep`); saved with the sweep by `rotorjax.save`.
    """

    name: str | tuple[str, ...] = eqx.field(static=True)
    values: Float[Array, " batch"] | tuple
    params: RotorParams | AbstractModel
    speed: Float[Array, " batch"]
    direction: Int[Array, " batch"]
    poincare: Float[Array, "batch keep 4"]
    final_state: Float[Array, "batch 4"]
    success: Bool[Array, " batch"]
    result: Int[Array, " batch"]
    num_steps: Int[Array, " batch"]
    num_rejected: Int[Array, " batch"]
    revolutions: int = eqx.field(static=True)
    mode: str = eqx.field(static=True)
    max_radius: Float[Array, " batch"] | None = None
    lyapunov: Float[Array, " batch"] | None = None
    lyapunov_stderr: Float[Array, " batch"] | None = None
    lyapunov_tolerance_error: Float[Array, " batch"] | None = None
    order: Float[Array, " bins"] | None = None
    spectrum: Float[Array, "batch bins"] | None = None
    solver: str | None = eqx.field(static=True, default=None)
    rtol: float | None = eqx.field(static=True, default=None)
    atol: float | None = eqx.field(static=True, default=None)
    max_steps: int | None = eqx.field(static=True, default=None)
    contact: AbstractContact | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        """The members' shape: `(B,)` for one control, `(n1, n2)` for a grid."""
        return tuple(np.shape(self.success))

    @property
    def omega_bar(self) -> Float[Array, " batch"]:
        r"""The reference frequency $\bar\omega_n$ (rad/s) of each member's model, shape
        `shape` (a varied stiffness or mass moves it)."""
        return each_omega_bar(self.params, self.shape)

    @property
    def speed_ratio(self) -> Float[Array, " batch"]:
        r"""$n / \bar\omega_n$ of each member."""
        return self.speed / self.omega_bar

    # A member's outcomes: a solve's, then (lyapunov=True) an exponent's failures.
    outcomes = Response.outcomes + EXPONENT_OUTCOMES[1:]
    members = "sweep members"

    def describe(self, codes: np.ndarray) -> list[str]:
        """The words for each member's code, with the divergence bound's value."""
        return solve_reasons(self, codes)

    @property
    def classification(self) -> np.ndarray:
        """Each member's verdict (a string array of `shape`): `"P<k>"`, `"quasiperiodic"`,
        `"chaotic"`, `"unresolved"`, `"no contact"` or `"failed"`, with the defaults of
        `rotorjax.classify` (`rotorjax.classify_sweep` takes other tolerances). Without
        exponents (`lyapunov=False`) an aperiodic member is `"unresolved"`."""
        return classify_members(self)

    def label(self, member: int) -> str:
        """The control's value(s) of flat `member`, as " (c = 1e+04)"."""
        if isinstance(self.name, tuple):
            index = np.unravel_index(member, self.shape)
            values = ", ".join(
                f"{n} = {float(v[i]):g}" for n, v, i in zip(self.name, self.values, index)
            )
        else:
            values = f"{self.name} = {float(np.asarray(self.values)[member]):g}"
        return f" ({values})"


# Names a grid's control axis must not take: the sweep's fields and derived coordinates.
_TAKEN = ("revolution", "component", "classification")


def _axis_name(control: str) -> str:
    """The dimension of a grid sweep's control axis: the control's name, netCDF-safe
    (`"kxx/kyy"` -> `"kxx_over_kyy"`: a `/` separates groups), and `<name>_axis` where that
    would clash with a variable of the sweep (`"speed"`)."""
    safe = control.replace("/", "_over_")
    taken = {f.name for f in dataclasses.fields(Sweep)}.union(_TAKEN)
    return f"{safe}_axis" if safe in taken else safe


def _sweep_members(sweep) -> tuple[str, ...]:
    """A grid sweep's member dimensions are its control axes; a 1-D sweep's is `member`;
    a sweep reshaped otherwise (the grid of a `Basins`) has `member_0, member_1, ...`."""
    if isinstance(sweep.name, tuple):
        return tuple(_axis_name(n) for n in sweep.name)
    ndim = np.ndim(sweep.success)
    return ("member",) if ndim == 1 else tuple(f"member_{i}" for i in range(ndim))


def _control_units(control: str) -> str:
    if control == "speed":
        return "rad/s"
    return PARAM_UNITS.get(control, "1")  # speed_ratio and the stiffness ratios: 1


def _sweep_axes(sweep) -> dict:
    if not isinstance(sweep.name, tuple):
        return {}
    keys = tuple(_axis_name(n) for n in sweep.name)
    each = tuple(
        {"long_name": f"control {n} (axis {i} of the grid)", "units": _control_units(n)}
        for i, n in enumerate(sweep.name)
    )
    return {"values": (keys, each)}


def _sweep_coords(sweep) -> dict:
    keep = np.shape(sweep.poincare)[-2]
    revolutions = sweep.revolutions if isinstance(sweep.revolutions, int) else None
    members = _sweep_members(sweep)
    out = {}
    if "speed_ratio" not in members:  # else that axis is the speed ratio already
        out["speed_ratio"] = (
            members,
            np.asarray(sweep.speed_ratio),
            {"long_name": "speed ratio n / omega_bar", "units": "1"},
        )
    if revolutions is not None:
        out["revolution"] = (
            ("revolution",),
            revolutions - keep + np.arange(keep),
            REVOLUTION_ATTRS,
        )
    if sweep.lyapunov is not None or isinstance(sweep.name, tuple):
        out["classification"] = (
            members,
            np.asarray(sweep.classification, dtype=str),
            {
                "long_name": "verdict of each member (rotorjax.classify's defaults): P<k>, "
                "quasiperiodic, chaotic, unresolved, no contact, failed"
            },
        )
    return out


register(
    Sweep,
    Layout(
        dims={
            "values": ("member",),
            "speed": ("member",),
            "direction": ("member",),
            "poincare": ("member", "revolution", "component"),
            "final_state": ("member", "component"),
            "success": ("member",),
            "result": ("member",),
            "num_steps": ("member",),
            "num_rejected": ("member",),
            "params": ("member",),
            "max_radius": ("member",),
            "lyapunov": ("member",),
            "lyapunov_stderr": ("member",),
            "lyapunov_tolerance_error": ("member",),
            "order": ("order",),
            "spectrum": ("member", "order"),
        },
        states=("final_state",),
        units={
            "speed": "rad/s",
            "poincare": "m",
            "final_state": "m",
            "direction": "1",
            "order": "1",
            "spectrum": "m",
            "num_steps": "1",
            "num_rejected": "1",
            "max_radius": "m",
            "lyapunov": "1/revolution",
            "lyapunov_stderr": "1/revolution",
            "lyapunov_tolerance_error": "1/revolution",
        },
        long_names={
            "values": "control value of each member",
            "speed": "shaft speed n",
            "direction": "0 independent, +1 upward, -1 downward continuation",
            "poincare": "Poincare return points, state at tau = 2 pi k",
            "order": "frequency / shaft speed (< 0: backward whirl)",
            "spectrum": "full-spectrum whirl amplitude of ux + i uy",
            "max_radius": "largest r over one revolution after the end",
            "lyapunov": "largest Lyapunov exponent of the once-per-revolution map",
            "lyapunov_stderr": "standard error of the exponent by batch means",
            "lyapunov_tolerance_error": "estimated tolerance error of the exponent",
        },
        coords=("values", "speed", "direction", "order"),
        derived=_sweep_coords,
        members=_sweep_members,
        axes=_sweep_axes,
    ),
)
