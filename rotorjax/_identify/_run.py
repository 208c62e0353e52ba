"""What one `identify` call carries between its stages: `Run`, the checked settings every
stage shares, and `Outcome`, what one method's fit (periodic or multiple shooting) hands
to the choice between them and to the verdict."""

import dataclasses
from collections.abc import Callable, Sequence

import diffrax
import numpy as np
import optax

from .._model._contact import AbstractContact
from .._model._interface import AbstractModel


@dataclasses.dataclass(frozen=True)
class Run:
    """The settings every stage of one `identify` call shares (its checked arguments), the
    law, the equation-error estimate and the progress bar (`identify`'s arguments of the
    same names; `phase0`, `offset0` are `imbalance_phase`, `probe_offset`; `harmonics`: the
    frequency-domain fit's H, None for its default)."""

    contact: AbstractContact
    bounds: dict
    starts: int
    polish: int
    search: str
    phase0: float
    offset0: np.ndarray
    rtol: float
    atol: float
    solver: diffrax.AbstractAdaptiveSolver | None
    max_steps: int | None
    max_iterations: int
    ftol: float
    anneal: Sequence[float]
    window_revolutions: float
    join_weight: float
    optimizer: optax.GradientTransformation | None
    reseeds: int
    method: str = "auto"
    harmonics: int | None = None
    progress: bool = True
    estimate: dict = dataclasses.field(default_factory=dict)
    bar: object = None


@dataclasses.dataclass(frozen=True)
class Outcome:
    """One method's fit of a record, before the verdict (`Fit`'s fields of the same names
    where it has them).

    `x`: the fitted scaled unknowns; `params`, `start`: the fitted and the starting
    model (the `Fit`'s are their `public`); `phase` (rad), `offset` (m): the nuisances;
    `rss`: the data rows' residual sum of squares (delta^2, inf where a solve failed);
    `n_residuals`: data rows; `unknowns`: free unknowns (window states included);
    `finite`: whether the residuals are finite; `residual`: the data rows (samples, 2) or
    None; `radius`: the model's radius at each sample (delta); `problems`: the method's
    own reasons against the fit (an unstable periodic orbit); `window_rms`: each shooting
    window's rms misfit (None for a periodic fit); `box`: the search box;
    `revolutions`: revolutions integrated; `trace`: for a periodic fit, a function
    returning its profile likelihoods and the revolutions they cost."""

    method: str
    period: int
    x: np.ndarray
    phase: float
    offset: np.ndarray
    rss: float
    n_residuals: int
    unknowns: int
    converged: bool
    message: str
    finite: bool
    params: AbstractModel
    start: AbstractModel
    contact: AbstractContact
    covariance: np.ndarray
    rms: float
    residual: np.ndarray | None
    radius: np.ndarray
    t: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    window_states: np.ndarray
    minima: tuple
    problems: list
    loss_history: list
    value_history: list
    revolution_history: list
    iterations: int
    revolutions: float
    widths: tuple
    window_rms: np.ndarray | None
    box: np.ndarray
    profiles: dict = dataclasses.field(default_factory=dict)
    trace: Callable[[], tuple[dict, float]] | None = None
