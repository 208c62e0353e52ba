"""`Fit`, the result of `identify`: the fitted values with their uncertainties, the
misfit against the noise and the verdict."""

import math
from statistics import NormalDist

import equinox as eqx
import numpy as np

from .._custom_types import Array, BoolScalar, Float
from .._layout import Layout, register, scalars
from .._model._contact import AbstractContact
from .._model._dataset import AbstractSavable
from .._model._fe._rotor import FERotor
from .._model._params import RotorParams
from .._model._rigid import as_model
from .._results import RESULTS, AbstractResult
from ._profiles import PROFILE_LEVEL, interval_from_profile
from ._unknowns import NUISANCE, fitted_value, is_log
from ._verdict import SIGNIFICANCE


class Fit(AbstractResult, AbstractSavable):
    """The result of `identify`.

    **Fields:**

    - `params`: the identified `RotorParams` (fitted fields replaced, the rest as guessed),
      or the `FERotor` guess observed at the record's node with its fitted fields replaced;
      `start`: the model the winning optimisation started from.
    - `fit`: the fitted names (fields and nuisances); `labels`: the fitted unknowns in the
      order of `covariance` (the fields, then `imbalance_phase`, `probe_offset_x`,
      `probe_offset_y`).
    - `stderr`: name -> standard error (the field's units; `probe_offset`: a pair, m;
      `inf` where the data do not determine it); `covariance`, `correlation`: of the
      fitted unknowns, in the order of `labels`.
    - `imbalance_phase` (rad, in (-pi, pi]), `probe_offset` (m, shape `(2,)`): fitted or as
      given.
    - `minima`: the distinct local minima the polished starts ended in, best first, each a
      dict of the fitted values with `loss` ($\\frac12\\|r\\|^2$), `rms` (delta) and
      `converged`.
    - `speed`: the record's shaft speed (rad/s).
    - `success`, `reason`, `result`: whether the optimiser converged, every solve
      succeeded, the covariance is finite and the fit passes the verdict (the misfit test
      and the plausibility checks); why not; the code of the first failed check, in the
      order of `Fit.outcomes` (0: success; -1: not recorded).
    - `noise`: the probe noise standard deviation estimated from the record (delta).
    - `loss_history`, `value_history`, `revolution_history`: after each accepted step, the
      loss, the fitted values (shape `(steps, len(fit))`) and the revolutions integrated.
    - `rms`: the root-mean-square misfit of the fitted samples (delta).
    - `t`: the fitted sample times (s); `measured`, `model`: $(x, y)$ (m) in the probes'
      frame at `t`, shape `(samples, 2)`, for a record of several probe pairs each pair's
      $(x, y)$ in the record's order, shape `(samples, 2 pairs)`; `window_states`: each window's fitted initial
      state, shape `(windows, state_size)` (a periodic fit: its one fixed point).
    - `contact`: the `contact` argument with its fitted parameters (`"contact.*"` names).
    - `log_likelihood`, `aic`, `bic`: with $\\hat\\sigma^2 = \\mathrm{RSS}/N$ (residuals in m,
      $N$ = 2 x fitted samples x probe pairs), $\\ln L = -\\frac N2(\\ln 2\\pi\\hat\\sigma^2 + 1)$,
      AIC = $2k - 2\\ln L$, BIC = $k\\ln N - 2\\ln L$, $k$ = `len(fit)` + the state size
      per shooting window + 1.
    - `method`: `"periodic"` or `"shooting"`; `period`: the record's period in revolutions
      (0 for a shooting fit).
    - `misfit_ratio`: $\\sqrt{\\mathrm{RSS}/(N - k)}$ / `noise`, $k$ the free unknowns;
      `misfit_threshold`: the ratio above which the fit is not a success.
    - `intervals`: name -> the 95 % profile-likelihood interval (steady-state fits
      consistent with the noise); `profiles`: the traced profiles (name -> `value`,
      `dchi2`).
    - `widths`: the stages' smoothing widths; `iterations`: optimiser steps;
      `simulated_revolutions`: revolutions integrated, Jacobians included; `wall_time`: s.

    How the verdict, the threshold and the intervals are computed: docs/identification.md.
    """

    params: RotorParams | FERotor
    start: RotorParams | FERotor
    stderr: dict
    covariance: Float[Array, "p p"]
    correlation: Float[Array, "p p"]
    imbalance_phase: Float[Array, ""]
    probe_offset: Float[Array, " 2"]
    minima: tuple
    speed: Float[Array, ""]
    success: BoolScalar
    loss_history: Float[Array, " steps"]
    value_history: Float[Array, "steps p"]
    revolution_history: Float[Array, " steps"]
    rms: float
    noise: float
    t: Float[Array, " samples"]
    measured: Float[Array, "samples 2"]
    model: Float[Array, "samples 2"]
    window_states: Float[Array, "windows 4"]
    contact: AbstractContact
    log_likelihood: float
    aic: float
    bic: float
    misfit_ratio: float
    misfit_threshold: float
    intervals: dict
    profiles: dict
    fit: tuple[str, ...] = eqx.field(static=True)
    labels: tuple[str, ...] = eqx.field(static=True)
    reason: str = eqx.field(static=True)
    widths: tuple[float, ...] = eqx.field(static=True)
    iterations: int = eqx.field(static=True)
    simulated_revolutions: float = eqx.field(static=True)
    wall_time: float = eqx.field(static=True)
    method: str = eqx.field(static=True, default="shooting")
    period: int = eqx.field(static=True, default=0)
    result: int = eqx.field(static=True, default=-1)

    failure = "the fit is not a success"
    outcomes = (
        RESULTS.successful,
        RESULTS.fit_not_converged,
        RESULTS.fit_solve_failed,
        RESULTS.fit_undetermined,
        RESULTS.fit_implausible,
        RESULTS.misfit_above_noise,
    )

    def value(self, name: str) -> float:
        """A fitted value: a parameter of the model (a `RotorParams` field) or a
        `"contact.*"` law parameter."""
        return fitted_value(as_model(self.params), self.contact, name)

    def interval(self, name: str, level: float = 0.95) -> tuple[float, float]:
        r"""A `level` confidence interval of a fitted field (its units).

        From the profile likelihood where the fit traced one (the steady-state fit's
        RotorParams fields and law parameters: the values where the profiled
        $\Delta\chi^2$ crosses the $\chi^2_1$ quantile, which holds in flat and curved
        valleys alike; levels up to 0.99); otherwise the Wald interval from the standard
        error ($\pm z$ standard errors, in log space for the log-space fields). An end the
        data do not bound is 0 (a log-space field), -inf or inf.
        """
        if name not in self.fit or name in NUISANCE:
            raise ValueError(
                f"Fit.interval: name must be a fitted RotorParams field or law parameter "
                f"{tuple(n for n in self.fit if n not in NUISANCE)}, got {name!r}"
            )
        level = float(level)
        if not 0.0 < level < 1.0:
            raise ValueError(f"Fit.interval: level must be in (0, 1), got {level}")
        profile = self.profiles.get(name)
        if profile is not None:
            if level > PROFILE_LEVEL:
                raise ValueError(
                    f"Fit.interval: the profile of {name} was traced to level "
                    f"{PROFILE_LEVEL:g}; level must be <= {PROFILE_LEVEL:g}, got {level}"
                )
            return interval_from_profile(profile, level)
        value, err = self.value(name), float(self.stderr[name])
        z = NormalDist().inv_cdf(0.5 + 0.5 * level)
        if is_log(name, as_model(self.params)):
            return value * _exp(-z * err / value), value * _exp(z * err / value)
        return value - z * err, value + z * err

    def summary(self) -> str:
        """The fitted values with standard errors and 95 % intervals, one line each; the
        method, the misfit against the noise and the verdict."""
        lines = []
        for name in self.fit:
            if name == "imbalance_phase":
                value, err = float(self.imbalance_phase), float(self.stderr[name])
                lines.append(f"{name} = {value:.6g} +/- {err:.2g} rad")
                continue
            if name == "probe_offset":
                o, err = np.asarray(self.probe_offset) * 1e6, np.asarray(self.stderr[name]) * 1e6
                lines.append(
                    f"{name} = ({o[0]:.4g} +/- {err[0]:.2g}, {o[1]:.4g} +/- {err[1]:.2g}) um"
                )
                continue
            value = self.value(name)
            err = float(self.stderr[name])
            rel = abs(err / value) * 100 if value != 0 else math.inf
            low, high = self.interval(name)
            how = "profile likelihood" if name in self.profiles else "Wald"
            lines.append(
                f"{name:>4} = {value:.6g} +/- {err:.2g}  ({rel:.2g} %); 95 % interval "
                f"[{low:.6g}, {high:.6g}] ({how})"
            )
        start = as_model(self.start)
        rotor = [name for name in self.fit if name in start.parameters]
        started = ", ".join(f"{name} = {float(start.parameter(name)):.6g}" for name in rotor)
        lines.append(f"started from {started}; {len(self.minima)} distinct minima found")
        fitted = (
            f"periodic orbit, period {self.period}"
            if self.method == "periodic"
            else ("multiple shooting")
        )
        lines.append(
            f"method: {fitted}; misfit ratio (rms misfit / noise) {self.misfit_ratio:.4g}, "
            f"threshold {self.misfit_threshold:.4g} (significance {SIGNIFICANCE:g})"
        )
        lines.append(
            f"rms misfit {self.rms:.3g} delta (noise estimated {self.noise:.2g}), "
            f"{self.iterations} iterations, {self.simulated_revolutions:.0f} simulated "
            f"revolutions, {self.wall_time:.1f} s; AIC {self.aic:.6g}, BIC {self.bic:.6g}; "
            f"{'success: ' if bool(self.success) else 'NOT a success: '}{self.reason}"
        )
        return "\n".join(lines)


def _exp(x: float) -> float:
    """`math.exp`, inf where it overflows: a log-space interval's end the data do not
    bound (a standard error many times the value)."""
    try:
        return math.exp(x)
    except OverflowError:
        return math.inf


register(
    Fit,
    Layout(
        dims={
            **scalars("params", "start", "success"),
            "covariance": ("fitted", "fitted_"),
            "loss_history": ("step",),
            "value_history": ("step", "fitted"),
            "revolution_history": ("step",),
            "t": ("sample",),
            "measured": ("sample", "probe"),
            "model": ("sample", "probe"),
            "window_states": ("window", "component"),
        },
        states=("window_states",),
        units={
            "t": "s",
            "measured": "m",
            "model": "m",
            "window_states": "m",
            "revolution_history": "1",
        },
        long_names={
            "t": "fitted sample times",
            "measured": "measured (x, y)",
            "model": "simulated (x, y) of the fitted model",
            "loss_history": "half the squared residual norm after each step",
        },
        coords=("t",),
    ),
)
