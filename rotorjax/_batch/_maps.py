r"""Regime maps and basins of attraction: many members of a sweep read as regions of a
plane.

A **regime map** is a two-parameter `sweep(..., lyapunov=True)` read member by member
(`classify_sweep`): periodic with period $k$ from the Poincaré points, otherwise
quasiperiodic, chaotic or unresolved by the largest Lyapunov exponent and its uncertainty,
`"no contact"` for a period-1 member that never reaches the clearance, `"failed"` where the
solve failed. `regime_codes` turns the verdicts into the integer categories
`rotorjax.plot.regime_map` colours.

A **basin map** (`basins`) integrates a grid of initial states at one parameter set (one
vmap, the sweep machinery with one initial state per member) and tells the attractors
apart by their Poincaré sets: two members are on the same attractor when they have the same
period $k$ and every one of the $k$ return points of the one lies within `match_tol`
$\cdot\,\delta$ of a return point of the other (the points of a period-$k$ orbit come in
any cyclic order, depending on where the member entered it).
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from .._analysis._classify import (
    CONFIDENCE,
    EXPONENT_TOL,
    PERIOD_TOL,
    RESOLUTION,
    classify_members,
    poincare_period,
)
from .._layout import Layout, register
from .._model._contact import AbstractContact, HardContact
from .._model._dataset import AbstractSavable
from .._model._misc import check_int, check_speed_choice, check_tolerance
from .._model._params import RotorParams
from .._model._rigid import as_model
from .._results import AbstractResult
from ._definition import MEMBER_ARRAYS
from ._sweep import Sweep, sweep

# Regime categories of a map, in the order of their integer codes (`regime_codes`).
MAX_COLOURED_PERIOD = 8
REGIMES: tuple[str, ...] = tuple(f"P{k}" for k in range(1, MAX_COLOURED_PERIOD + 1)) + (
    f"P>{MAX_COLOURED_PERIOD}",
    "quasiperiodic",
    "chaotic",
    "unresolved",
    "no contact",
    "failed",
)
"""The categories of a regime map: periods 1 to 8, longer periods, quasiperiodic, chaotic,
unresolved, no contact, failed; `regime_codes` gives each member the index into this."""

# Label of a basin-map member not on a periodic attractor, and of a failed member.
APERIODIC = -1
FAILED = -2
MATCH_TOL = 1e-2


def classify_sweep(
    result: Sweep,
    *,
    period_tol: float = PERIOD_TOL,
    max_period: int | None = None,
    exponent_tol: float = EXPONENT_TOL,
    confidence: float = CONFIDENCE,
    resolution: float = RESOLUTION,
) -> np.ndarray:
    """Each member's verdict (a string array of the sweep's shape), as
    `Sweep.classification` but with other tolerances; the arguments as for
    `rotorjax.classify` and `rotorjax.poincare_period`."""
    if not isinstance(result, Sweep):
        raise TypeError(f"classify_sweep: pass a Sweep, got {type(result).__name__}")
    check_tolerance("classify_sweep", "period_tol", period_tol, 1.0)
    return classify_members(
        result,
        period_tol=period_tol,
        max_period=max_period,
        exponent_tol=exponent_tol,
        confidence=confidence,
        resolution=resolution,
    )


def regime_codes(classification) -> np.ndarray:
    """The index into `REGIMES` of each verdict (an int array of the same shape)."""
    labels = np.asarray(classification, dtype=object)
    codes = np.empty(labels.shape, dtype=int)
    index = {name: i for i, name in enumerate(REGIMES)}
    for position, label in np.ndenumerate(labels):
        label = str(label)
        if label in index:
            codes[position] = index[label]
        elif label.startswith("P") and label[1:].isdigit():
            codes[position] = index[f"P>{MAX_COLOURED_PERIOD}"]
        else:
            raise ValueError(f"regime_codes: unknown verdict {label!r}")
    return codes


class Basins(AbstractResult, AbstractSavable):
    r"""Basins of attraction on a grid of initial states.

    **Fields:**

    - `ux`, `uy`: the grid's initial displacements (m), shapes `(n1,)` and `(n2,)`; member
      `[i, j]` starts from $(u_x, u_x', u_y, u_y') = $ (`ux[i]`, `velocity[0]`, `uy[j]`,
      `velocity[1]`).
    - `velocity`: the initial $(u_x', u_y')$ (m, primes $d/d\tau$) of every member.
    - `labels`: the attractor each member settles on, an index into `attractors`, shape
      `(n1, n2)`; `APERIODIC` (-1) for a member with no period up to `max_period`,
      `FAILED` (-2) for a failed solve.
    - `attractors`: the periodic attractors found, a tuple of their Poincaré sets (arrays of
      shape `(k, 4)`, m), in order of first appearance in the row-major grid.
    - `attractor_period`: the period of each attractor.
    - `sweep`: the underlying `Sweep` (shape `(n1, n2)`), with every member's Poincaré
      points.
    - `success`: whether every member's solve succeeded.
    """

    ux: np.ndarray
    uy: np.ndarray
    velocity: np.ndarray
    labels: np.ndarray
    attractors: tuple
    attractor_period: tuple
    sweep: Sweep
    success: np.bool_

    failure = "a member's solve failed"

    @property
    def reason(self) -> str:
        """Why members failed, in words ("success" when none did)."""
        if self.success:
            return "success"
        reasons = [r for r in self.sweep.reason if r != "success"]
        return f"{len(reasons)} members failed, the first: {reasons[0]}"

    def fractions(self) -> dict:
        """The fraction of the grid in each basin, by label (the `APERIODIC` and `FAILED`
        labels included when present)."""
        labels = np.asarray(self.labels)
        values, counts = np.unique(labels, return_counts=True)
        return {int(v): float(c) / labels.size for v, c in zip(values, counts)}


register(
    Basins,
    Layout(
        dims={
            "ux": ("ux",),
            "uy": ("uy",),
            "velocity": ("velocity_component",),
            "labels": ("ux", "uy"),
            "attractors": ("attractor_{i}_point", "component"),
        },
        units={"ux": "m", "uy": "m", "velocity": "m", "labels": "1", "attractors": "m"},
        long_names={
            "ux": "initial ux of the grid",
            "uy": "initial uy of the grid",
            "velocity": "initial (ux', uy') of every member (d/dtau)",
            "labels": "attractor of each member (-1 aperiodic, -2 failed)",
            "attractors": "Poincare set of attractor",
        },
        coords=("ux", "uy"),
        derived=lambda basins: {
            "velocity_component": (("velocity_component",), np.array(["ux'", "uy'"]), {})
        },
    ),
)


def _set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from a point of `a` to the nearest point of `b`, both ways."""
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def label_attractors(poincare, period, delta: float, match_tol: float = MATCH_TOL):
    """Group members into attractors by their Poincaré sets: `(labels, sets, their periods)`.

    `poincare`: `(..., keep, 4)` points (m); `period`: each member's period (0: none, -1:
    failed). A member of period $k \\geq 1$ joins the first attractor of the same period
    whose set of $k$ points lies within `match_tol` $\\cdot\\,\\delta$ of its own last $k$
    points (both ways); otherwise it starts a new one."""
    points = np.asarray(poincare, dtype=np.float64)
    period = np.asarray(period)
    shape = period.shape
    flat_points = points.reshape((-1,) + points.shape[-2:])
    flat_periods = period.ravel()
    labels = np.empty(flat_periods.shape, dtype=int)
    sets, set_periods = [], []
    for i, k in enumerate(flat_periods):
        if k < 0:
            labels[i] = FAILED
            continue
        if k == 0:
            labels[i] = APERIODIC
            continue
        own = flat_points[i, -k:]
        for j, (other, kk) in enumerate(zip(sets, set_periods)):
            if kk == k and _set_distance(own, other) < match_tol * delta:
                labels[i] = j
                break
        else:
            labels[i] = len(sets)
            sets.append(own)
            set_periods.append(int(k))
    return labels.reshape(shape), tuple(sets), tuple(set_periods)


def _grid_states(ux, uy, velocity) -> np.ndarray:
    """The initial states of a basin map, (ux.size * uy.size, 4), row-major over (ux, uy),
    all with the same `velocity` (ux', uy')."""
    grid_ux, grid_uy = np.meshgrid(ux, uy, indexing="ij")
    return np.stack(
        [grid_ux, np.full_like(grid_ux, velocity[0]), grid_uy, np.full_like(grid_ux, velocity[1])],
        axis=-1,
    ).reshape(-1, 4)


def _on_grid(members, shape):
    """The sweep of a basin map's members with every member array reshaped to `shape`."""

    def grid(a):
        a = np.asarray(a)
        return jnp.asarray(a.reshape(shape + a.shape[1:]))

    fields = ("speed", "direction") + MEMBER_ARRAYS
    return dataclasses.replace(
        members,
        params=jax.tree.map(grid, members.params),
        **{f: grid(getattr(members, f)) for f in fields},
    )


def basins(
    params: RotorParams,
    speed_ratio=None,
    *,
    speed=None,
    ux,
    uy,
    velocity=(0.0, 0.0),
    revolutions: int = 500,
    keep: int = 32,
    period_tol: float = PERIOD_TOL,
    max_period: int | None = None,
    match_tol: float = MATCH_TOL,
    contact: AbstractContact = HardContact(),
    solver=None,
    rtol: float = 1e-9,
    atol: float = 1e-13,
    max_steps: int | None = None,
    chunk_size: int | None = None,
    store=None,
    devices=None,
    progress: bool = True,
) -> Basins:
    r"""Basins of attraction of the periodic attractors over a grid of initial
    displacements.

    Every grid point $(u_x, u_y)$ is integrated for `revolutions` revolutions from
    $(u_x, u_x', u_y, u_y')$ = (`ux[i]`, `velocity[0]`, `uy[j]`, `velocity[1]`) (one
    vmapped sweep, so chunks, the store and devices work as for `sweep`); its last `keep`
    Poincaré points give its period (`poincare_period`), and members with the same period
    whose return-point sets agree within `match_tol` $\cdot\,\delta$ share a label (see the
    module notes). Where `continuation` finds a fold, two stable orbits coexist between the
    folds and both basins appear.

    **Arguments:**

    - `params`: one `RotorParams`; `speed_ratio` or `speed`: exactly one.
    - `ux`, `uy`: 1-D arrays of initial displacements (m).
    - `velocity`: the initial $(u_x', u_y')$ (m; primes $d/d\tau$), default at rest.
    - `revolutions`, `keep`: as for `sweep`; `keep` >= 2 `max_period`.
    - `period_tol`, `max_period`: as for `poincare_period`; `match_tol`: the set-distance
      tolerance relative to $\delta$ (default $10^{-2}$, ten times the period tolerance:
      members still converging onto the same orbit differ by more than its return scatter).
    - `contact`, `solver`, `rtol`, `atol`, `max_steps`, `chunk_size`, `store`, `devices`,
      `progress`: as for `sweep`.

    **Returns:** a `Basins`. Failed members are labelled `FAILED` and `success` is False
    (`check()` raises); aperiodic members are labelled `APERIODIC`.

    **Raises:** `ValueError`/`TypeError` for bad arguments, before any integration; a
    `TypeError` for `params` other than `RotorParams` (an `FERotor`'s state is
    $(q, q')$, not one node's $(u_x, u_x', u_y, u_y')$: sweep it from states of its own,
    `sweep(rotor, "speed", ..., x0=states)`).
    """
    caller = "basins"
    model = as_model(params, caller)
    if not model.output_is_state:
        raise TypeError(
            "basins: params must be RotorParams, whose state is the grid's (ux, ux', uy, uy'), "
            f"got {type(params).__name__}; an FERotor's state is (q, q') over all its DOFs: "
            "run rotorjax.sweep(rotor, 'speed', speeds, x0=states) from states of its own and "
            "rotorjax.poincare_period on their Poincare points"
        )
    check_speed_choice(caller, speed_ratio, speed)
    ux = np.asarray(ux, dtype=np.float64)
    uy = np.asarray(uy, dtype=np.float64)
    for name, axis in (("ux", ux), ("uy", uy)):
        if axis.ndim != 1 or axis.size == 0 or not np.all(np.isfinite(axis)):
            raise ValueError(f"{caller}: {name} must be a non-empty 1-D array of finite m")
    velocity = np.asarray(velocity, dtype=np.float64)
    if velocity.shape != (2,) or not np.all(np.isfinite(velocity)):
        raise ValueError(f"{caller}: velocity must be (ux', uy'), two finite numbers")
    revolutions = check_int(caller, "revolutions", revolutions)
    keep = check_int(caller, "keep", keep, 2, revolutions)
    check_tolerance(caller, "period_tol", period_tol, 1.0)
    check_tolerance(caller, "match_tol", match_tol, 1.0)
    if max_period is not None:
        check_int(caller, "max_period", max_period, 1, keep // 2)

    states = _grid_states(ux, uy, velocity)
    # One member per initial state: a sweep over a dummy index of the speed (all equal).
    if speed is None:
        control, value = "speed_ratio", float(speed_ratio)
    else:
        control, value = "speed", float(speed)
    members = sweep(
        model,
        control,
        np.full(states.shape[0], value),
        revolutions=revolutions,
        keep=keep,
        x0=states,
        contact=contact,
        solver=solver,
        rtol=rtol,
        atol=atol,
        max_steps=max_steps,
        chunk_size=chunk_size,
        store=store,
        devices=devices,
        progress=progress,
    )
    success = np.asarray(members.success)
    delta = float(model.clearance)
    periods = poincare_period(members.poincare, delta, period_tol=period_tol, max_period=max_period)
    periods = np.where(success, periods, -1)
    labels, sets, set_periods = label_attractors(
        members.poincare, periods, delta, match_tol=match_tol
    )
    shape = (ux.size, uy.size)
    shaped = _on_grid(members, shape)
    return Basins(
        ux=ux,
        uy=uy,
        velocity=velocity,
        labels=labels.reshape(shape),
        attractors=sets,
        attractor_period=set_periods,
        sweep=shaped,
        success=np.all(success),
    )
