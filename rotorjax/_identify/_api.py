r"""Identification of rotor parameters (contact stiffness, friction, ...) from a measured orbit.

The question answered: "my machine rubs; what are $k_c$ and $\mu$?" Given an `Orbit` (two
probes, keyphasor-aligned time) and the known rest of the rotor, find the parameters whose
simulated orbit matches the record, with uncertainties, and say whether the match is as
good as the record's noise allows.

**Two methods.** A machine at constant speed on a periodic attractor writes a periodic
record. For it `identify` fits the model's periodic orbit to the whole record
(`method="periodic"`, `_steady`): the fixed point of the $k$-revolution map, differentiated
by the implicit function theorem, no state free but the one the parameters determine.
Any record (chaotic, quasiperiodic, a transient) can be fitted by multiple shooting
(`method="shooting"`, below), whose free window states follow a trajectory the model cannot
predict for long. `method="auto"` (the default) fits a periodic record steadily and shoots
when the record is not periodic, or when the periodic fit stays inconsistent with the
noise after a widened search; with both fits it keeps the one whose parameters give the
lower misfit over the whole record (the shooting fit's evaluated by the periodic orbit,
no window state free) and says which. (It does not shoot a periodic record whose steady
fit is consistent with the noise: nothing is left for the window states to explain, and
shooting costs several times the steady fit.)

**Multiple shooting.** The record is split into windows of a few revolutions. Each window is
integrated (Eqs. 12-13, all windows at once with `vmap`) from its own initial state, which
is a free variable: displacements start from the data, velocities (not measured) from a
local polynomial fit of the data. The residual vector holds the misfit at every sample,
$(u_{model} - u_{measured})/\delta$, and the mismatch at every join between windows (end
state of window $j$ minus start state of window $j+1$, over $\delta$, times a weight).
A single long trajectory would not do for chaotic data: its sensitivity to parameters
grows like $e^{\lambda t}$ with the largest Lyapunov exponent $\lambda > 0$, and so do its
gradients; within a window of a few revolutions the growth is modest.

**Derivatives.** Residuals are differentiated through diffrax and the smoothed contact law
(`SmoothContact`; the hard law's kink would make the Jacobian discontinuous). Each window
depends only on the parameters and its own initial state, so its Jacobian takes
`len(fit) + 4` forward-mode tangents (`diffrax.ForwardMode`), whatever the number of windows.
The hard law may still be the final stage (`contact=HardContact()`, `anneal=()` from a close
start): its forward-mode derivative exists away from grazing. On noise-free records it
removes the 0.001-0.01 % bias of `SmoothContact(0.002)` in kc, at two to five times the
iterations of the smoothed law from the same start (PS1 period 2, asymmetric set 2);
with probe noise that bias is far below the standard errors.

**Optimiser.** Levenberg-Marquardt on the residual vector by default (the structured
Jacobian is assembled densely; its normal equations are small). Any optax gradient
transformation can be passed instead; it then minimises $\frac12\|r\|^2$ with the same
gradients; on the same start and stages it needs far more simulated revolutions for no
better accuracy (`benchmarks/identify.py --adam` measures both). The smoothing width is
annealed toward the hard law over a few stages, each warm-started from the last: a wide
law lets the gradient see contacts that a trajectory narrowly misses.

**Start.** The fit starts kc and mu from a closed-form equation-error estimate: given the
measured displacements, Eqs. (12)-(13) are linear in $k_c$ and $\mu k_c$, and their weak
form (integrated against smooth bumps, so no acceleration is differentiated from the data)
is a small linear least-squares problem. On the strongly chaotic asymmetric set 2 at
$n = 2\bar\omega_n$ (Fig. 13, 40 revolutions at 64 samples) this is what makes the fit
work: started from kc off by a factor 2 and mu = 0.1, runs of windows settle in local
minima and kc comes out high; from the estimate (kc within about 1 % at 64 samples a
revolution) it converges to the truth (`benchmarks/identify.py`). The estimate is biased when a contact episode spans only a sample
or two, so the annealing stages are kept. It is also biased low by probe noise comparable
to the penetrations (errors in the variables, `_equation_error_estimate`), so it is not
trusted alone:

**Global start** (`start="global"`, the default). Candidates: the user's guess, the
equation-error estimate, and `starts` Halton points over declared `bounds` (log-spaced for
log-space fields), the nuisances of each from the contact-free equation error given its
RotorParams values. All are scored in one `vmap` (`_screen_losses`): each window from the
data, its state refined by one damped Gauss-Newton step (4 forward tangents), the data
misfit at the final stage's law. The `polish` best distinct ones go through the stages
with Levenberg-Marquardt; the lowest converged loss wins and the distinct minima found are
reported (`Fit.minima`).

**Nuisances.** `"imbalance_phase"` rotates the forcing (`VectorField(imbalance_phase=)`,
the direction at the keyphasor pulse); `"probe_offset"` is subtracted from the measured
$(x, y)$ inside the residual (its Jacobian columns are the data mask). Both are linear
unknowns (rad; delta), reported in `Fit.imbalance_phase`, `Fit.probe_offset` with
standard errors and in `Fit.correlation`.

**Uncertainty.** At the optimum, $\mathrm{cov} = s^2 (J^T J)^{-1}$ with
$s^2 = \|r_{data}\|^2/(N_{data} - N_{unknowns})$; the parameters' block of the full inverse
is taken, which marginalises over the window states.

**Uncertainty that holds in flat valleys.** Where a parameter is weakly determined (a
near-full annular rub, whose penetrations are small next to the probe noise, determines
$k_c$ only loosely), a Gauss-Newton standard error describes the curvature at the optimum
and nothing beyond it. The steady-state fit therefore traces the profile likelihood of
each fitted field (`_profiles`): the field held at values stepping out from the optimum,
the others re-optimised, until the profiled $\Delta\chi^2$ passes the 0.99 quantile of
$\chi^2_1$; `Fit.interval(name, level)` reads the interval off it (Wilks' theorem), and
an end the data do not bound is reported as unbounded. Multiple-shooting fits, whose
re-optimisation would carry every window state, give Wald intervals from the standard
errors.

**The verdict.** A converged optimiser is not yet a right answer: a wrong clearance, speed
or known parameter makes the optimiser settle on whatever compromise fits best. The misfit
is tested against the probe noise estimated from the record itself (`_verdict`: the
ratio rms misfit / noise against the 99.9 % quantile of its distribution for a right
model, which allows for the noise estimator's own scatter and for the degrees of freedom
the fit absorbs); a fit above it is not a success, and the reason says what the misfit
suggests (a local minimum, a wrong fixed parameter, a wrong law) from where it sits.
`identify` also reports `success=False`, with the numbers in `Fit.reason`, when

- a fitted field is not determined by the data: its standard error exceeds
  `MAX_RELATIVE_STDERR` (50 %) of its value, or its profile-likelihood interval is
  unbounded or wider than that standard error would make it;
- a fitted field ends on the search box (`SEARCH_RANGE`: a factor 1000 from its start;
  the optimiser's steps are projected onto it, so a runaway field stops there);
- a few shooting windows are fitted far worse than the rest (`STUCK_FACTOR`): a local
  minimum, or a fault in the record there;
- the fitted periodic orbit is unstable: no machine runs on it.

**Search until consistent, then stop.** When the best steady-state minimum is
inconsistent with the noise, the search is widened once before anything is reported:
`WIDE_STARTS` times the starts, and $k_c$ over `WIDE_DECADES` decades either way of the
guess and of the law's own equation-error estimate (whatever the guess's magnitude, the
law's units included). The distinct minima found are reported (`Fit.minima`).
"""

import dataclasses
import math
import time
from collections.abc import Sequence
from statistics import NormalDist

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from tqdm.auto import tqdm

from .._contact import (
    AbstractContact,
    AbstractHardLaw,
    SmoothContact,
    law_parameters,
)
from .._controller import switching_controller
from .._custom_types import Array, BoolScalar, Float
from .._misc import check_int, check_real
from .._orbit import Orbit
from .._params import RotorParams
from .._solve import default_solver, divergence_event
from ._steady import (
    PERIOD_LONGEST,
    STEADY_FLOOR,
    SteadyEvaluations,
    record_period,
    steady_problem,
)
from ._unknowns import (
    NUISANCE,
    OFFSET_RANGE,
    SEARCH_RANGE,
    _build_contact,
    _build_params,
    _check_fit,
    _is_log,
    _labels,
    _linear_scale,
    _nuisance,
    _project,
    _scaled,
    _search_box,
    _value,
    _values,
)
from .._vector_field import VectorField
from ._verdict import SIGNIFICANCE, diagnosis, misfit_ratio, misfit_threshold, noise_level

# Relative loss decrease at which a stage before the final one stops.
STAGE_FTOL = 1e-3
# Misfit the model itself may leave on exact data (in delta): 2.5x the largest bias of the
# final smoothed law, 3 w delta / 16 at w = 0.002, so that a noise-free fit is never flagged.
MISFIT_FLOOR = 1e-3
# A window is reported as not fitted when its rms misfit exceeds both this many times the
# median window's and MISFIT_FLOOR.
STUCK_FACTOR = 10.0
# A fitted field whose standard error exceeds this fraction of its value is not determined
# by the data (its 95 % interval spans more than a factor e either way).
MAX_RELATIVE_STDERR = 0.5
# A nuisance is not determined by the data when its standard error exceeds this (rad, or
# delta for the probe offset).
MAX_NUISANCE_STDERR = 1.0
# The global start's default bounds (`_candidates`): a factor either way of the guess for
# kc and for the other log-space fields; mu within [MU_BOUNDS]; kxy, g within this many
# scales; the phase over the whole circle; the offset within this fraction of delta.
KC_FACTOR = 10.0
LOG_FACTOR = 3.0
MU_BOUNDS = (0.01, 1.0)
LINEAR_SPAN = 0.5
OFFSET_SPAN = 0.2
# The equation-error estimate takes the nuisances from the bumps whose radius stays below
# (1 - FREE_MARGIN) delta (no contact, whatever the offset's error), when there are at
# least MIN_FREE_BUMPS of them.
FREE_MARGIN = 0.1
MIN_FREE_BUMPS = 8
# Two polished minima are the same when their fitted values agree to this (relative; rad;
# delta for the offset).
DISTINCT = 1e-3


class Fit(eqx.Module):
    """The result of `identify`.

    **Fields:**

    - `params`: the identified `RotorParams` (fitted fields replaced, the rest as guessed).
    - `start`: the `RotorParams` the winning optimisation started from (a global-start
      candidate, the equation-error estimate, or the guess).
    - `fit`: names of the fitted fields (RotorParams fields and nuisances).
    - `labels`: the names of the fitted unknowns in the order of `covariance`: the fitted
      RotorParams fields, then `imbalance_phase`, `probe_offset_x`, `probe_offset_y`.
    - `stderr`: standard error of each fitted field (its units), a dict name -> scalar
      (`probe_offset`: a pair, m); `inf` where the data do not determine it.
    - `covariance`: covariance of the fitted unknowns, in the order of `labels`;
      `correlation`: the same normalised to unit diagonal.
    - `imbalance_phase`: the direction (rad, in (-pi, pi]) of the imbalance force at the
      keyphasor pulse, fitted or as given; `probe_offset`: the stator centre's position
      in the probes' frame (m), fitted or as given, shape `(2,)`.
    - `minima`: the distinct local minima the polished starts ended in, best first, each a
      dict of the fitted values (`probe_offset` as a pair) with `loss` ($\\frac12\\|r\\|^2$),
      `rms` (delta) and `converged`; one entry for a single start.
    - `speed`: the record's shaft speed (rad/s).
    - `success`: whether the optimiser converged, every solve succeeded, the covariance is
      finite, and the fit passes the verdict (module docstring, "The verdict"): the
      misfit consistent with the noise, every fitted field determined, no field on the
      search box, no window fitted far worse than the rest. `reason` says why not, with
      the numbers and what the misfit suggests.
    - `noise`: the probe noise standard deviation estimated from the record (in delta),
      the level the misfit is judged against.
    - `loss_history`: $\\frac12\\|r\\|^2$ after each accepted step, over all stages;
      `value_history`: the fitted fields there (their units), shape `(steps, len(fit))`;
      `revolution_history`: the revolutions integrated until then.
    - `rms`: root-mean-square misfit of the fitted samples, in units of delta.
    - `t`: the fitted sample times (s); `measured`, `model`: $(x, y)$ (m) measured and
      simulated at `t`, shape `(samples, 2)`, both in the probes' frame (the model plus
      `probe_offset`); `window_states`: the fitted initial state
      of each window, shape `(windows, 4)` ($u_x, u_x', u_y, u_y'$, primes $d/d\\tau$).
    - `contact`: the `contact` argument with its fitted parameters (`"contact.*"` names in
      `fit`), the same structure as passed (a periodic fit evaluates the hard law a
      `SmoothContact` wraps, and returns it wrapped); `value(name)` reads a fitted value of
      either kind.
    - `log_likelihood`, `aic`, `bic`: the maximised Gaussian log-likelihood of the data
      rows and Akaike's and Schwarz's criteria (`_information`): the probe samples are
      taken as independent Gaussian errors of one unknown variance $\\sigma^2$ (estimated
      as $\\hat\\sigma^2 = \\mathrm{RSS}/N$, residuals in metres, $N$ = 2 x fitted samples),
      $\\ln L = -\\frac N2(\\ln 2\\pi\\hat\\sigma^2 + 1)$; the free parameters are
      $k$ = `len(fit)` (+ 4 per window, its initial state, for multiple shooting) + 1
      ($\\sigma$); AIC =
      $2k - 2\\ln L$, BIC = $k\\ln N - 2\\ln L$. Fits of one record with the same `fit`
      and windows differ in $k$ only by their law's fitted parameters.
    - `method`: `"periodic"` (steady-state fit of the model's periodic orbit) or
      `"shooting"` (multiple shooting); `period`: the record's period k in revolutions
      (0 for a shooting fit). For a periodic fit `window_states` holds the one fixed
      point (1, 4), and the information criteria count no window state.
    - `misfit_ratio`: $\\sqrt{\\mathrm{RSS}/(N - k)}$ / `noise`, $k$ the free unknowns
      (`_verdict`); `misfit_threshold`: the ratio above which the fit is not a success,
      the 99.9 % quantile of the ratio for a right model (allowing for the model's own
      floor on a noise-free record).
    - `intervals`: name -> the 95 % profile-likelihood interval of each fitted field a
      steady-state fit consistent with the noise traced; `profiles`: the traced profiles
      (name -> `value`, `dchi2`); `interval(name, level)` gives any level.
    - `widths`: the smoothing widths of the stages; `iterations`: optimiser steps taken;
      `simulated_revolutions`: revolutions integrated in all (Jacobian evaluations
      included, each carrying its tangents); `wall_time`: seconds, compilation included.
    """

    params: RotorParams
    start: RotorParams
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

    def check(self) -> "Fit":
        """Raise `RuntimeError` with the reason when the fit is not a success; else self."""
        if not bool(self.success):
            raise RuntimeError(f"identify: the fit is not a success: {self.reason}")
        return self

    def value(self, name: str) -> float:
        """A fitted value: a `RotorParams` field or a `"contact.*"` law parameter."""
        return _value(self.params, self.contact, name)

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
            return _interval_from_profile(profile, level)
        value, err = self.value(name), float(self.stderr[name])
        z = NormalDist().inv_cdf(0.5 + 0.5 * level)
        if _is_log(name):
            return value * math.exp(-z * err / value), value * math.exp(z * err / value)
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
        rotor = [name for name in self.fit if name not in NUISANCE and "." not in name]
        started = ", ".join(f"{name} = {float(getattr(self.start, name)):.6g}" for name in rotor)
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

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from .._io import to_xarray

        return to_xarray(self)


def _initial_velocity(tau: np.ndarray, u: np.ndarray, index: int, half: int = 3) -> float:
    """du/dtau at a sample from a local cubic fit over +-`half` samples (robust to probe
    noise)."""
    lo, hi = max(0, index - half), min(u.size, index + half + 1)
    if hi - lo < 5:
        lo, hi = max(0, hi - 5), min(u.size, lo + 5)
    coef = np.polyfit(tau[lo:hi] - tau[index], u[lo:hi], 3)
    return float(coef[-2])


def _upsample(tau: np.ndarray, u: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """`factor` points per sampling interval by 4-point Lagrange (cubic) interpolation."""
    n = u.size
    s = (np.arange(factor) / factor)[None, :]
    k = np.arange(n - 1)[:, None]
    # One-sided stencils at the ends of the record.
    lo = np.clip(k - 1, 0, n - 4)
    s = s + (k - lo)
    stencil = [u[lo + j] for j in range(4)]
    weights = [
        -(s - 1) * (s - 2) * (s - 3) / 6,
        s * (s - 2) * (s - 3) / 2,
        -s * (s - 1) * (s - 3) / 2,
        s * (s - 1) * (s - 2) / 6,
    ]
    fine = sum(w * v for w, v in zip(weights, stencil))
    h = tau[1] - tau[0]
    t_fine = tau[:-1, None] + (np.arange(factor) / factor)[None, :] * h
    return np.append(t_fine.ravel(), tau[-1]), np.append(fine.ravel(), u[-1])


def _equation_error_estimate(
    orbit: Orbit,
    guess: RotorParams,
    fit: tuple[str, ...],
    half_width: int | None = None,
    factor: int = 8,
    exponent: float = 1.0,
    *,
    imbalance_phase: float = 0.0,
    probe_offset=(0.0, 0.0),
    passes: int = 3,
) -> dict:
    r"""Closed-form estimate of kc, mu (and the imbalance phase, the probe offset) from the
    equation error of Eqs. (12)-(13).

    Given the measured displacements, the equations of motion are linear in
    $a = k_c/(m n^2)$ and $b = \mu k_c/(m n^2)$ (Eqs. 8-9 with the hard law's $p$). The
    accelerations are not differentiated from the data: each equation is multiplied by a
    smooth bump $\psi$ of `half_width` samples (a test function vanishing with its
    derivative at its ends; default a sixteenth of a revolution, at least 4 samples) and
    integrated, so that $\int\psi u'' = \int\psi'' u$ and
    $\int\psi u' = -\int\psi' u$ (the weak form). The integrals run on the record
    interpolated `factor` times finer (a contact episode spans only a few samples). One
    bump per sample whose support holds contact gives two rows of a linear least-squares
    problem in $(a, b)$; the rest of the rotor is taken from `guess`. For a power law
    (`HertzContact`, known `exponent` $e$) the contact terms carry $(r-\delta)_+^e/r$ and
    the problem stays linear in $k_c$ (N/m$^e$) and $\mu k_c$; damping is neglected.

    With `"imbalance_phase"` fitted, the forcing $e\cos(\tau+\varphi)$,
    $e\sin(\tau+\varphi)$ is linear in $(e\cos\varphi, e\sin\varphi)$; with
    `"probe_offset"` fitted, the displacement is $u = u_{measured} - o$ and the support
    terms are linear in $o$. Both are estimated first, from the bumps that stay clear of
    the stator by `FREE_MARGIN` (there the equations hold no contact term at all, so no
    error in kc or in the radii reaches them; `passes` passes, each classifying the bumps
    with the last offset), and kept at their given values when fewer than
    `MIN_FREE_BUMPS` are clear (a full annular rub). kc and mu then come from the bumps
    holding contact with the nuisances fixed.

    **Noise.** The penetration $r - \delta$ is computed from the measured radii: probe
    noise of standard deviation $\sigma$ makes $E[(r + \epsilon - \delta)^+]$ exceed the true
    penetration when $\sigma$ is comparable to it (stiff contact, small penetrations), so
    $k_c$ comes out low (errors in the variables; 65 % low at 2 % noise on a near-full
    annular rub). The estimate is then only one start among the global search's
    candidates (`identify(start="global")`), never trusted alone.

    **Returns:** the estimates of the fitted ones among kc, mu, imbalance_phase (rad),
    probe_offset (m, a pair), or `{}` when the record holds no contact (and no nuisance is
    fitted) or the estimate is not physical ($k_c, \mu \le 0$).
    """
    wanted = [name for name in ("kc", "mu") if name in fit]
    nuisance = [name for name in NUISANCE if name in fit]
    if not wanted and not nuisance:
        return {}
    tau = np.asarray(orbit.tau)
    n = float(orbit.speed)
    if half_width is None:
        # A sixteenth of a revolution (4 samples at 64 a revolution): narrower bumps at
        # finer sampling would amplify the probe noise through psi''.
        half_width = max(4, round(orbit.samples_per_revolution / 16))
    names = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "g", "kc", "mu")
    m, kxx, kyy, kxy, c, e, delta, g, kc, mu = (float(getattr(guess, f)) for f in names)
    t_fine, x_meas = _upsample(tau, np.asarray(orbit.x), factor)
    _, y_meas = _upsample(tau, np.asarray(orbit.y), factor)
    mn2, damping = m * n * n, c / (m * n)
    points = half_width * factor
    s = np.arange(-points, points + 1) / points
    length = half_width * (tau[1] - tau[0])
    psi = (1 - s * s) ** 4
    dpsi = -8 * s * (1 - s * s) ** 3 / length
    ddpsi = (-8 * (1 - s * s) ** 3 + 48 * s * s * (1 - s * s) ** 2) / length**2
    h = (tau[1] - tau[0]) / factor
    w = np.full(s.size, h)
    w[0] = w[-1] = h / 2
    centres = np.arange(points, t_fine.size - points, factor)
    window = centres[:, None] + np.arange(-points, points + 1)[None, :]
    phase, offset = float(imbalance_phase), np.array(probe_offset, dtype=np.float64)

    def weak(f):
        return np.sum(w * f, axis=-1)

    def equations(offset, rows):
        """Known parts and unknown columns of the x and y rows of the bumps `rows`."""
        x, y = x_meas - offset[0], y_meas - offset[1]
        r = np.hypot(x, y)
        phi = np.where(
            r > delta, np.maximum(r - delta, 0.0) ** exponent / np.where(r > 0, r, 1.0), 0.0
        )
        X, Y, T, P = (v[window][rows] for v in (x, y, t_fine, phi))
        lin = ddpsi - damping * dpsi
        zero = 0 * X
        known = np.concatenate(
            [
                weak(lin * X + psi * (kxx * X + kxy * Y) / mn2),
                weak(lin * Y + psi * ((kxy * X + kyy * Y) / mn2 + g / n**2)),
            ]
        )
        columns = {
            "a": (weak(psi * P * X), weak(psi * P * Y)),
            "b": (-weak(psi * P * Y), weak(psi * P * X)),
            "p": (weak(-psi * np.cos(T)), weak(-psi * np.sin(T))),
            "q": (weak(psi * np.sin(T)), weak(-psi * np.cos(T))),
            "ox": (-weak(lin + psi * kxx / mn2 + zero), -weak(psi * kxy / mn2 + zero)),
            "oy": (-weak(psi * kxy / mn2 + zero), -weak(lin + psi * kyy / mn2 + zero)),
        }
        return known, {k: np.concatenate(v) for k, v in columns.items()}

    def radius_max(offset):
        r = np.hypot(x_meas - offset[0], y_meas - offset[1])
        return r[window].max(axis=1)

    out = {}
    # 1. The nuisances from the bumps clear of the stator by FREE_MARGIN delta: there the
    # equations are linear in them exactly, whatever kc and mu.
    if nuisance:
        for _ in range(passes):
            free = radius_max(offset) < (1 - FREE_MARGIN) * delta
            if free.sum() < MIN_FREE_BUMPS:
                break
            known, col = equations(offset, free)
            unknown = {}
            if "imbalance_phase" in fit:
                unknown["p"], unknown["q"] = col["p"], col["q"]
            else:
                known = known + e * (math.cos(phase) * col["p"] + math.sin(phase) * col["q"])
            if "probe_offset" in fit:
                # Increments of the offset: the known terms use the last pass's.
                unknown["ox"], unknown["oy"] = col["ox"], col["oy"]
            matrix = np.stack(list(unknown.values()), axis=1)
            solution, *_ = np.linalg.lstsq(matrix, -known, rcond=None)
            values = dict(zip(unknown, solution))
            if "imbalance_phase" in fit:
                phase = math.atan2(values["q"], values["p"])
            if "probe_offset" not in fit:
                break
            offset = offset + np.array([values["ox"], values["oy"]])
        if "imbalance_phase" in fit:
            out["imbalance_phase"] = phase
        if "probe_offset" in fit:
            out["probe_offset"] = tuple(float(o) for o in offset)
    # 2. kc and mu from the bumps holding contact, the nuisances as estimated.
    if wanted:
        touching = radius_max(offset) > delta
        if not np.any(touching):
            return {}
        known, col = equations(offset, touching)
        known = known + e * (math.cos(phase) * col["p"] + math.sin(phase) * col["q"])
        if wanted == ["kc", "mu"]:
            (a, b), *_ = np.linalg.lstsq(np.stack([col["a"], col["b"]], 1), -known, rcond=None)
        elif wanted == ["kc"]:
            c_kc = col["a"] + mu * col["b"]
            a = float(-c_kc @ known / (c_kc @ c_kc))
            b = mu * a
        else:
            a = kc / mn2
            rest = known + a * col["a"]
            b = float(-col["b"] @ rest / (col["b"] @ col["b"]))
        estimate = {"kc": a * mn2, "mu": b / a if a != 0 else math.nan}
        if not all(math.isfinite(v) and v > 0 for v in estimate.values()):
            return {}
        out.update({name: estimate[name] for name in wanted})
    return out


# A window's solve fails on step budget, integrator failure or divergence beyond the bound.
_SOLVE_FAILED = (
    "a window's solve failed (step budget of max_steps, integrator failure, or divergence: "
    "the deflection left the bound max(100 delta, 10 |static deflection|), e.g. a record in "
    "the wrong unit)"
)


class _Problem(eqx.Module):
    """The multiple-shooting residual of one record; traced pieces are fields."""

    guess: RotorParams
    speed: Float[Array, ""]
    taus: Float[Array, "windows points"]
    data: Float[Array, "windows points 2"]
    mask: Float[Array, "windows points"]
    join_weight: Float[Array, ""]
    rtol: Float[Array, ""]
    atol: Float[Array, ""]
    fit: tuple[str, ...] = eqx.field(static=True)
    solver: diffrax.AbstractAdaptiveSolver = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    # The imbalance phase (rad) and the probe offset (in delta): the start, or the given
    # values where not fitted.
    phase0: Float[Array, ""] = 0.0
    offset0: Float[Array, " 2"] = (0.0, 0.0)

    def window(self, theta, z, taus, contact):
        """One window from scaled initial state `z` (state / delta): states / delta."""
        params = _build_params(theta, self.guess, self.fit)
        contact = _build_contact(theta, contact, self.fit)
        phase, _ = _nuisance(theta, self.fit, self.phase0, self.offset0)
        delta = self.guess.delta
        field = VectorField(params, contact, self.speed, phase)
        pid = diffrax.PIDController(rtol=self.rtol, atol=self.atol)
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(field),
            self.solver,
            taus[0],
            taus[-1],
            None,
            z * delta,
            saveat=diffrax.SaveAt(ts=taus),
            stepsize_controller=switching_controller(pid, field),
            adjoint=diffrax.ForwardMode(),
            max_steps=self.max_steps,
            throw=False,
            event=divergence_event(params),
        )
        ok = sol.result == diffrax.RESULTS.successful
        return sol.ys / delta, (sol.ys, ok)

    def residual_parts(self, ys, z, theta):
        """Data rows (windows, points, 2) and join rows (windows - 1, 4) from window states:
        the model against the measured displacements less the probe offset."""
        _, offset = _nuisance(theta, self.fit, self.phase0, self.offset0)
        data = (ys[..., ::2] - (self.data - offset)) * self.mask[..., None]
        joins = (ys[:-1, -1, :] - z[1:]) * self.join_weight
        return data, joins

    def residual(self, x, contact):
        p = len(_labels(self.fit))
        theta, z = x[:p], x[p:].reshape(-1, 4)
        ys, (_, ok) = jax.vmap(self.window, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        data, joins = self.residual_parts(ys, z, theta)
        r = jnp.concatenate([data.ravel(), joins.ravel()])
        return jnp.where(jnp.all(ok), r, jnp.nan), jnp.all(ok)

    def residual_and_jacobian(self, x, contact):
        labels = _labels(self.fit)
        p = len(labels)
        theta, z = x[:p], x[p:].reshape(-1, 4)
        jac = jax.jacfwd(self.window, argnums=(0, 1), has_aux=True)
        (j_theta, j_z), (states, ok) = jax.vmap(jac, in_axes=(None, 0, 0, None))(
            theta, z, self.taus, contact
        )
        ys = states / self.guess.delta
        data, joins = self.residual_parts(ys, z, theta)
        r = jnp.concatenate([data.ravel(), joins.ravel()])
        w = self.windows
        eye = jnp.eye(w)
        # Data rows: a window's samples see theta and their own window's state only; the
        # probe offset (scaled: in delta) enters them with unit derivative.
        j_theta_xy = j_theta[..., ::2, :]
        if "probe_offset" in self.fit:
            i = labels.index("probe_offset_x")
            j_theta_xy = j_theta_xy + jnp.zeros((2, p)).at[0, i].set(1.0).at[1, i + 1].set(1.0)
        jd_theta = j_theta_xy * self.mask[..., None, None]
        jd_z = j_z[..., ::2, :] * self.mask[..., None, None]
        rows = jd_theta.shape[1] * 2
        jd = jnp.concatenate(
            [
                jd_theta.reshape(w * rows, p),
                jnp.einsum("jrk,jl->jrlk", jd_z.reshape(w, rows, 4), eye).reshape(w * rows, w * 4),
            ],
            axis=1,
        )
        # Join rows: end of window j (theta, z_j) minus start of window j + 1.
        je_theta = j_theta[:-1, -1] * self.join_weight
        je_z = j_z[:-1, -1] * self.join_weight
        shift = jnp.eye(w)[:-1]
        blocks = jnp.einsum("jab,jl->jalb", je_z, shift) - self.join_weight * jnp.einsum(
            "ab,jl->jalb", jnp.eye(4), jnp.eye(w, k=1)[:-1]
        )
        jj = jnp.concatenate([je_theta.reshape(-1, p), blocks.reshape((w - 1) * 4, w * 4)], axis=1)
        jacobian = jnp.concatenate([jd, jj], axis=0)
        ok = jnp.all(ok) & jnp.all(jnp.isfinite(jacobian))
        return jnp.where(ok, r, jnp.nan), jacobian, ok

    @property
    def windows(self) -> int:
        return self.taus.shape[0]


@eqx.filter_jit
def _residual(problem, x, contact):
    return problem.residual(x, contact)


@eqx.filter_jit
def _residual_and_jacobian(problem, x, contact):
    return problem.residual_and_jacobian(x, contact)


class _Evaluations:
    """The residual evaluations of one fit: the stage's contact law, the revolutions
    integrated so far, and the history of accepted steps."""

    def __init__(self, problem: _Problem, window_revs: float, guess: RotorParams, fit):
        self.problem, self.window_revs, self.guess, self.fit = problem, window_revs, guess, fit
        self.contact = None
        self.stage, self.bar = "", None
        self.revolutions = 0.0
        self.loss_history: list[float] = []
        self.value_history: list[np.ndarray] = []
        self.revolution_history: list[float] = []

    def residual(self, x):
        r, ok = _residual(self.problem, jnp.asarray(x), self.contact)
        self.revolutions += self.window_revs
        return np.asarray(r), bool(ok)

    def residual_and_jacobian(self, x):
        r, jac, ok = _residual_and_jacobian(self.problem, jnp.asarray(x), self.contact)
        self.revolutions += self.window_revs * (1 + len(_labels(self.fit)) + 4)  # tangents
        return np.asarray(r), np.asarray(jac), bool(ok)

    def record(self, x, loss):
        p = len(_labels(self.fit))
        self.loss_history.append(loss)
        self.value_history.append(_values(x[:p], self.guess, self.fit, self.problem, self.contact))
        self.revolution_history.append(self.revolutions)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{self.stage}, loss {loss:.4g}", refresh=False)


def _levenberg_marquardt(ev: _Evaluations, x, box, max_iterations, ftol):
    """Levenberg-Marquardt with Marquardt's diagonal scaling and Nielsen's damping update,
    steps projected onto the search box.

    Returns (x, r, J, converged, message, iterations).
    """
    r, jac, ok = ev.residual_and_jacobian(x)
    if not ok:
        return x, r, jac, False, getattr(ev, "failure", _SOLVE_FAILED) + " at the starting point", 0
    loss = 0.5 * float(r @ r)
    ev.record(x, loss)
    lam, nu = 1e-3, 2.0
    for iteration in range(1, max_iterations + 1):
        a = jac.T @ jac
        g = jac.T @ r
        d = np.maximum(np.diag(a), 1e-12 * max(np.max(np.diag(a)), 1e-300))
        try:
            step = -np.linalg.solve(a + lam * np.diag(d), g)
        except np.linalg.LinAlgError:
            lam *= nu
            nu *= 2.0
            continue
        inside = _project(x + step, box)
        if np.any(inside[: box.size] != (x + step)[: box.size]):  # else keep the step exact
            step = inside - x
        predicted = -(g @ step + 0.5 * step @ a @ step)
        r_new, ok_new = ev.residual(x + step)
        loss_new = 0.5 * float(r_new @ r_new) if ok_new else math.inf
        rho = (loss - loss_new) / predicted if predicted > 0 else -1.0
        if ok_new and np.isfinite(loss_new) and rho > 1e-4:
            x = x + step
            small = loss - loss_new <= ftol * loss
            loss = loss_new
            ev.record(x, loss)
            r, jac, ok = ev.residual_and_jacobian(x)
            if not ok:
                return (
                    x,
                    r,
                    jac,
                    False,
                    getattr(ev, "failure", _SOLVE_FAILED) + " during the fit",
                    iteration,
                )
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if small:
                return x, r, jac, True, "converged", iteration
        else:
            lam *= nu
            nu *= 2.0
            if lam > 1e12:
                return x, r, jac, True, "converged (no further decrease possible)", iteration
    return x, r, jac, False, f"no convergence in {max_iterations} iterations", max_iterations


def _optax_descent(optimizer, ev: _Evaluations, x, box, max_iterations, ftol):
    """Minimise 0.5 |r|^2 with an optax transformation (gradients J^T r), iterates
    projected onto the search box. Returns what `_levenberg_marquardt` does."""
    state = optimizer.init(jnp.asarray(x))
    r, jac, ok = ev.residual_and_jacobian(x)
    best = (0.5 * float(r @ r), x, r, jac)
    if not ok:
        return x, r, jac, False, _SOLVE_FAILED + " at the starting point", 0
    ev.record(x, best[0])
    previous = best[0]
    update = _optax_update(optimizer, ev)
    for iteration in range(1, max_iterations + 1):
        grad = jnp.asarray(jac.T @ r)
        updates, state = update(grad, state, jnp.asarray(x), jnp.asarray(0.5 * float(r @ r)))
        x = _project(np.asarray(optax.apply_updates(jnp.asarray(x), updates)), box)
        r, jac, ok = ev.residual_and_jacobian(x)
        if not ok:
            return (*best[1:], False, _SOLVE_FAILED + " during the fit", iteration)
        loss = 0.5 * float(r @ r)
        ev.record(x, loss)
        if loss < best[0]:
            best = (loss, x, r, jac)
        if abs(previous - loss) <= ftol * previous and loss <= best[0]:
            return (*best[1:], True, "converged", iteration)
        previous = loss
    return (*best[1:], False, f"no convergence in {max_iterations} iterations", max_iterations)


def _optax_update(optimizer, ev: _Evaluations):
    """`optimizer.update` as (grad, state, x, loss) -> (updates, state).

    Transformations that take extra arguments (`optax.lbfgs` and its zoom line search:
    `value`, `grad`, `value_fn`) get them, the loss function being the same multiple-
    shooting $\\frac12\\|r\\|^2$ at the stage's law, jitted once per stage; the line
    search's evaluations are counted in the simulated revolutions."""
    if not isinstance(optimizer, optax.GradientTransformationExtraArgs):
        return lambda grad, state, x, loss: optimizer.update(grad, state, x)
    problem, contact = ev.problem, ev.contact

    # Reverse mode through the line search's value_and_grad: the gradient J^T r from the
    # forward-mode Jacobian (the windows are integrated with diffrax.ForwardMode).
    @jax.custom_vjp
    def value_fn(x):
        r, _ = problem.residual(x, contact)
        return 0.5 * jnp.sum(r**2)

    def value_fwd(x):
        r, jac, _ = problem.residual_and_jacobian(x, contact)
        return 0.5 * jnp.sum(r**2), jac.T @ r

    value_fn.defvjp(value_fwd, lambda gradient, g: (g * gradient,))

    @jax.jit
    def step(grad, state, x, loss):
        return optimizer.update(grad, state, x, value=loss, grad=grad, value_fn=value_fn)

    def update(grad, state, x, loss):
        updates, state = step(grad, state, x, loss)
        try:
            steps = int(optax.tree_utils.tree_get(state, "num_linesearch_steps"))
        except (KeyError, ValueError, TypeError):
            steps = 0
        # Each line-search step evaluates the loss and its gradient (forward tangents).
        ev.revolutions += ev.window_revs * (1 + len(_labels(ev.fit)) + 4) * steps
        return updates, state

    return update


def _reseed(x, r, p, windows, n_data, join_weight, factor=3.0):
    """Restart windows stuck in a local minimum from their predecessor's end state.

    A window whose misfit is `factor` times the median window's has usually missed or
    gained a contact event that the smoothed law gives no gradient to undo. When its
    predecessor fits, that predecessor's end state (recovered from the join residual) is a
    start on the measured trajectory.

    Returns (x, whether any window was restarted).
    """
    misfit = np.sqrt(np.mean(r[:n_data].reshape(windows, -1) ** 2, axis=1))
    stuck = misfit > factor * np.median(misfit)
    z = x[p:].reshape(windows, 4).copy()
    ends = r[n_data:].reshape(windows - 1, 4) / join_weight + z[1:]
    reseeded = False
    for j in range(1, windows):
        if stuck[j] and not stuck[j - 1]:
            z[j] = ends[j - 1]
            reseeded = True
    return np.concatenate([x[:p], z.ravel()]), reseeded


def _windows(orbit: Orbit, window_revolutions: float) -> tuple[int, int]:
    """Samples a shooting window and the number of windows; a record too short for two
    windows raises `ValueError`."""
    per_window = max(2, int(round(window_revolutions * orbit.samples_per_revolution)))
    windows = (np.asarray(orbit.tau).size - 1) // per_window
    if windows < 2:
        raise ValueError(
            f"identify: the record ({orbit.revolutions:.3g} revolutions) must hold at least "
            f"two windows of window_revolutions={window_revolutions}"
        )
    return per_window, windows


def _shooting_problem(
    orbit,
    guess,
    fit,
    *,
    window_revolutions,
    join_weight,
    rtol,
    atol,
    solver,
    max_steps,
    imbalance_phase=0.0,
    probe_offset=(0.0, 0.0),
):
    """The multiple-shooting problem of a record: windows, data, starting window states.

    Returns (problem, z0, index, mask, window_revs): the `_Problem`, the starting scaled
    states (windows, 4), the sample index of each window point, the data mask, and the
    revolutions one residual evaluation integrates.
    """
    # Windows of a whole number of samples, sharing their end samples.
    tau = np.asarray(orbit.tau)
    x_meas, y_meas = np.asarray(orbit.x), np.asarray(orbit.y)
    delta = float(guess.delta)
    per_window, windows = _windows(orbit, window_revolutions)
    index = per_window * np.arange(windows)[:, None] + np.arange(per_window + 1)[None, :]
    mask = np.ones(index.shape)
    mask[:-1, -1] = 0.0  # the shared end sample belongs to the next window
    data = np.stack([x_meas[index], y_meas[index]], axis=-1) / delta
    z0 = np.zeros((windows, 4))
    # The cubic fit spans about 1/16 of a revolution (3 samples at 64 a revolution): at
    # finer sampling a fixed number of samples would amplify the probe noise.
    half = max(3, round(orbit.samples_per_revolution / 32))
    for j in range(windows):
        k = index[j, 0]
        z0[j] = [
            x_meas[k],
            _initial_velocity(tau, x_meas, k, half),
            y_meas[k],
            _initial_velocity(tau, y_meas, k, half),
        ]
    z0 /= delta
    offset0 = np.asarray(probe_offset, dtype=np.float64) / delta
    z0[:, 0] -= offset0[0]
    z0[:, 2] -= offset0[1]
    problem = _Problem(
        guess=guess,
        speed=orbit.speed,
        taus=jnp.asarray(tau[index]),
        data=jnp.asarray(data),
        mask=jnp.asarray(mask),
        join_weight=jnp.asarray(float(join_weight)),
        rtol=jnp.asarray(float(rtol)),
        atol=jnp.asarray(float(atol)),
        fit=fit,
        solver=default_solver() if solver is None else solver,
        max_steps=int(max_steps * math.ceil(window_revolutions)),
        phase0=jnp.asarray(float(imbalance_phase)),
        offset0=jnp.asarray(offset0),
    )
    window_revs = windows * per_window / orbit.samples_per_revolution
    return problem, z0, index, mask, window_revs


def _stages(contact: AbstractContact, anneal) -> tuple[list[AbstractContact], list[float]]:
    """The contact law of each stage and its width (0 for the hard law): the `anneal`
    widths wider than the final law's, then the final law. Every stage smooths the same
    hard law (`contact` itself, or the law `SmoothContact` wraps) by `SmoothContact`."""
    final_width = getattr(contact, "width", None)
    hard = contact.law if isinstance(contact, SmoothContact) else contact
    widths = [float(w) for w in anneal if final_width is None or float(w) > float(final_width)]
    stages: list[AbstractContact] = [SmoothContact(jnp.asarray(w), hard) for w in widths]
    if isinstance(contact, SmoothContact):
        stages.append(SmoothContact(jnp.asarray(float(contact.width)), hard))
        widths.append(float(contact.width))
    else:
        stages.append(contact)
        widths.append(0.0)
    return stages, widths


def _fit_stage(ev, x, *, optimizer, box, max_iterations, ftol, reseeds, windows, n_rows):
    """One stage at `ev.contact`: optimise, and restart windows stuck in a local minimum
    (`_reseed`) up to `reseeds` times.

    Returns (x, r, J, converged, message, iterations).
    """
    p = box.size
    iterations = 0
    for _ in range(reseeds + 1):
        if optimizer is None:
            out = _levenberg_marquardt(ev, x, box, max_iterations, ftol)
        else:
            out = _optax_descent(optimizer, ev, x, box, max_iterations, ftol)
        x, r, jac, converged, message, its = out
        iterations += its
        if not np.all(np.isfinite(r)):
            break
        x, reseeded = _reseed(x, r, p, windows, n_rows, float(ev.problem.join_weight))
        if not reseeded:
            break
    return x, r, jac, converged, message, iterations


def _covariance(r, jac, x, fit, guess, n_data, n_rows, contact):
    r"""Covariance of the fitted fields, their standard errors, and the rms misfit.

    $\mathrm{cov} = s^2 (J^T J)^{-1}$, $s^2 = \|r_{data}\|^2/(N_{data} - N_{unknowns})$, the
    fields' block of the full inverse (marginal over the window states), carried from the
    scaled unknowns to the fields by the chain rule. Non-finite residuals give NaN.
    """
    labels = _labels(fit)
    p = len(labels)
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(jac))):
        return np.full((p, p), np.nan), math.nan
    r_data = r[:n_rows]
    s2 = float(r_data @ r_data) / max(n_data - x.size, 1)
    try:
        cov_theta = s2 * np.linalg.inv(jac.T @ jac)[:p, :p]
    except np.linalg.LinAlgError:
        cov_theta = np.full((p, p), np.inf)
    params = _build_params(jnp.asarray(x[:p]), guess, fit)
    contact = _build_contact(jnp.asarray(x[:p]), contact, fit)
    # d value / d theta: the value for log-space fields, the scale for linear ones, 1 for
    # the phase (rad), delta for the offset (m).
    scale = np.array(
        [
            _value(params, contact, name)
            if _is_log(name)
            else 1.0
            if name == "imbalance_phase"
            else float(guess.delta)
            if name.startswith("probe_offset")
            else _linear_scale(guess, name)
            for name in labels
        ]
    )
    return cov_theta * scale[:, None] * scale[None, :], float(np.sqrt(r_data @ r_data / n_data))


def _implausibilities(fit, params, stderr, intervals, x, box, window_rms, contact) -> list[str]:
    """Why a converged fit cannot be right (module docstring, "Plausibility"); [] if none.
    A field with a profile-likelihood interval (`intervals`, 95 %) is judged by it: not
    determined when it is unbounded or spans more than the factor a relative standard
    error of `MAX_RELATIVE_STDERR` would give."""
    problems = []
    for name in NUISANCE:
        if name not in fit:
            continue
        unit = 1.0 if name == "imbalance_phase" else float(params.delta)
        worst = float(np.max(np.asarray(stderr[name]))) / unit
        if not worst <= MAX_NUISANCE_STDERR:
            problems.append(
                f"{name} is not determined by the data: standard error {worst:.2g} "
                f"{'rad' if unit == 1.0 else 'delta'} > {MAX_NUISANCE_STDERR:g}"
            )
    z = NormalDist().inv_cdf(0.975)
    for name in (name for name in fit if name not in NUISANCE):
        value, err = _value(params, contact, name), float(stderr[name])
        ref = abs(value) if _is_log(name) else max(abs(value), _linear_scale(params, name))
        if name in intervals:
            low, high = intervals[name]
            wide = (
                not (low > 0 and math.isfinite(high))
                or high / low > math.exp(2 * z * MAX_RELATIVE_STDERR)
                if _is_log(name)
                else not (high - low <= 2 * z * MAX_RELATIVE_STDERR * ref)
            )
            if wide:
                problems.append(
                    f"{name} is not determined by the data: {name} = {value:.4g}, its 95 % "
                    f"profile-likelihood interval [{low:.4g}, {high:.4g}] spans more than "
                    f"a relative standard error of {MAX_RELATIVE_STDERR:g} would"
                )
            continue
        if not err <= MAX_RELATIVE_STDERR * ref:
            problems.append(
                f"{name} is not determined by the data: {name} = {value:.4g} +/- {err:.2g} "
                f"(relative standard error {err / ref if ref > 0 else math.inf:.2g} > "
                f"{MAX_RELATIVE_STDERR:g})"
            )
    labels = _labels(fit)
    at_bound = [name for name, v, b in zip(labels, x[: box.size], box) if abs(v) >= b * (1 - 1e-9)]
    for name in at_bound:
        if name.startswith("probe_offset"):
            problems.append(
                f"{name} ended on a bound of the search ({OFFSET_RANGE:g} delta from the "
                "probes' zero): the stator centre cannot be that far from it"
            )
            continue
        span = f"a factor {SEARCH_RANGE:g}" if _is_log(name) else f"{SEARCH_RANGE:g} scales"
        problems.append(
            f"{name} = {_value(params, contact, name):.4g} ended on a bound of the search "
            f"({span} from its start): the data push it beyond any plausible value"
        )
    if window_rms is None:
        return problems
    median = float(np.median(window_rms))
    bad = window_rms > max(STUCK_FACTOR * median, MISFIT_FLOOR)
    if np.any(bad):
        problems.append(
            f"{int(bad.sum())} of {window_rms.size} windows are not fitted (rms misfit up "
            f"to {window_rms.max():.2g} delta against a median of {median:.2g}): a local "
            f"minimum or a fault in the record there (windows {np.flatnonzero(bad)[:8].tolist()}); "
            "try start='equation_error', more reseeds, or check the data"
        )
    return problems


def _validate(
    orbit,
    guess,
    fit,
    contact,
    anneal,
    window_revolutions,
    join_weight,
    start,
    optimizer,
    max_iterations,
    reseeds,
    ftol,
    rtol,
    atol,
    max_steps,
    solver,
):
    """The checked arguments of `identify` (fit names, windows, stage widths, optimiser)."""
    if not isinstance(orbit, Orbit):
        raise TypeError(f"identify: orbit must be a rotorjax.Orbit, got {type(orbit).__name__}")
    if not isinstance(guess, RotorParams):
        raise TypeError(f"identify: guess must be RotorParams, got {type(guess).__name__}")
    if not isinstance(contact, (SmoothContact, AbstractHardLaw)):
        raise TypeError(
            "identify: contact must be a contact law (SmoothContact(width, law), or a hard "
            f"law: HardContact(...), HertzContact(...)), got {contact!r}"
        )
    fit = _check_fit(fit, guess, contact)
    if isinstance(anneal, (str, bytes)) or not isinstance(anneal, Sequence):
        raise TypeError(f"identify: anneal must be a sequence of widths in (0, 1), got {anneal!r}")
    for w in anneal:
        check_real("identify", "anneal widths", w, 0.0, 1.0)
    check_real("identify", "window_revolutions", window_revolutions, 0.0)
    check_real("identify", "join_weight", join_weight, 0.0)
    if start not in ("global", "equation_error", "guess"):
        raise ValueError(
            f"identify: start must be 'global', 'equation_error' or 'guess', got {start!r}"
        )
    if optimizer is not None and not isinstance(optimizer, optax.GradientTransformation):
        raise TypeError(
            "identify: optimizer must be None (Levenberg-Marquardt) or an "
            f"optax.GradientTransformation such as optax.adam(1e-2), got {optimizer!r}"
        )
    check_int("identify", "max_iterations", max_iterations, 1)
    check_int("identify", "reseeds", reseeds, 0)
    check_int("identify", "max_steps", max_steps, 1)
    check_real("identify", "ftol", ftol, 0.0, 1.0)
    check_real("identify", "rtol", rtol, 0.0, 1.0)
    check_real("identify", "atol", atol, 0.0)
    if solver is not None and not isinstance(solver, diffrax.AbstractAdaptiveSolver):
        raise TypeError(
            f"identify: solver must be None (Tsit5) or a diffrax adaptive solver, got {solver!r}"
        )
    return fit


def _check_global(fit, guess, bounds, starts, polish, imbalance_phase, probe_offset, progress):
    """The checked arguments of the global start and the nuisances' given values."""
    check_int("identify", "starts", starts, 0)
    check_int("identify", "polish", polish, 1)
    if not isinstance(progress, bool):
        raise TypeError(f"identify: progress must be True or False, got {progress!r}")
    phase = check_real("identify", "imbalance_phase", imbalance_phase, -math.inf)
    offset = np.asarray(probe_offset, dtype=np.float64)
    if offset.shape != (2,) or not np.all(np.isfinite(offset)):
        raise ValueError(
            f"identify: probe_offset must be a finite (x, y) pair (m), got {probe_offset!r}"
        )
    bounds = {} if bounds is None else dict(bounds)
    for name, pair in bounds.items():
        if name not in fit:
            raise ValueError(f"identify: bounds names {name!r}, which is not fitted ({fit})")
        lo, hi = (float(v) for v in pair)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(
                f"identify: bounds of {name} must be finite with low < high, got {pair}"
            )
        if _is_log(name) and not lo > 0:
            raise ValueError(f"identify: bounds of {name} must be > 0 (log space), got {pair}")
        bounds[name] = (lo, hi)
    return bounds, phase, offset


def _halton(count: int, dim: int) -> np.ndarray:
    """The first `count` points (after the origin) of the Halton sequence in [0, 1)^dim."""
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71]
    out = np.zeros((count, dim))
    for d in range(dim):
        base = primes[d % len(primes)]
        for i in range(count):
            f, k, v = 1.0, i + 1, 0.0
            while k > 0:
                f /= base
                v += f * (k % base)
                k //= base
            out[i, d] = v
    return out


def _candidates(fit, guess, bounds, starts, phase0, offset0, estimate, orbit, law) -> np.ndarray:
    r"""The global start's candidate unknowns (scaled, the order of `_labels`), shape
    `(candidates, p)`: the guess (zeros), the equation-error estimate when there is one,
    then `starts` Halton points over the bounds (log-spaced for log-space fields).

    The nuisances enter the equations of motion linearly but for the contact indicator, so
    for the guess and each Halton point of the RotorParams fields they are taken from the
    equation-error estimate given those fields (`_equation_error_estimate` with only the
    nuisances fitted), not drawn; they are drawn only when no RotorParams field is fitted.

    Default bounds: kc within a factor `KC_FACTOR` of the guess, mu within `MU_BOUNDS`,
    other log-space fields a factor `LOG_FACTOR`, kxy and g `LINEAR_SPAN` scales, the phase
    the whole circle, the offset `OFFSET_SPAN` delta from the given one.
    """
    labels = _labels(fit)
    delta = float(guess.delta)
    low, high = np.zeros(len(labels)), np.zeros(len(labels))
    for i, name in enumerate(labels):
        key = "probe_offset" if name.startswith("probe_offset") else name
        if _is_log(name):
            g = float(law[name]) if name in law else float(getattr(guess, name))
            default = {"kc": (g / KC_FACTOR, g * KC_FACTOR), "mu": MU_BOUNDS}
            lo, hi = bounds.get(key, default.get(name, (g / LOG_FACTOR, g * LOG_FACTOR)))
            low[i], high[i] = math.log(lo / g), math.log(hi / g)
        elif name == "imbalance_phase":
            lo, hi = bounds.get(key, (phase0 - math.pi, phase0 + math.pi))
            low[i], high[i] = lo - phase0, hi - phase0
        elif key == "probe_offset":
            o = offset0[0 if name.endswith("x") else 1]
            lo, hi = bounds.get(key, (o - OFFSET_SPAN * delta, o + OFFSET_SPAN * delta))
            low[i], high[i] = (lo - o) / delta, (hi - o) / delta
        else:
            g, scale = float(getattr(guess, name)), _linear_scale(guess, name)
            lo, hi = bounds.get(key, (g - LINEAR_SPAN * scale, g + LINEAR_SPAN * scale))
            low[i], high[i] = (lo - g) / scale, (hi - g) / scale
    rows = [np.zeros(len(labels))]
    if estimate:
        rows.append(_scaled(estimate, fit, guess, phase0, offset0))
    rows += list(low + (high - low) * _halton(starts, len(labels)))
    rows = np.array(rows)
    nuisance = tuple(name for name in NUISANCE if name in fit)
    rotor = len(labels) - len(nuisance) - ("probe_offset" in fit)
    if nuisance and rotor:
        for k in [0, *range(2 if estimate else 1, len(rows))]:
            params = _build_params(jnp.asarray(rows[k]), guess, fit)
            given = _equation_error_estimate(
                orbit, params, nuisance, imbalance_phase=phase0, probe_offset=offset0
            )
            rows[k, rotor:] = _scaled(given, fit, guess, phase0, offset0)[rotor:]
    return rows


def _start_states(problem, z0, theta) -> np.ndarray:
    """Window states from the data, with the candidate's probe offset taken off."""
    p = theta.size
    _, offset = _nuisance(jnp.asarray(theta), problem.fit, problem.phase0, problem.offset0)
    z = z0.copy()
    shift = np.asarray(offset) - np.asarray(problem.offset0)
    z[:, 0] -= shift[0]
    z[:, 2] -= shift[1]
    return np.concatenate([theta[:p], z.ravel()])


def _screen_loss(problem, x, contact):
    r"""One candidate's data misfit $\frac12\|r_{data}\|^2$ after one damped Gauss-Newton
    step on each window's own initial state (the parameters held).

    The window states start from the data, their velocities from local fits of noisy
    samples; integrated over a window, that velocity error alone gives a misfit that can
    hide the parameters' effect. One step on the 4 states of each window (a 4x4 system,
    forward-mode tangents) removes most of it, so the loss ranks the parameters, not the
    luck of the starting velocities.
    """
    p = len(_labels(problem.fit))
    theta, z = x[:p], x[p:].reshape(-1, 4)

    def data_rows(z_j, taus, data, mask):
        ys, (_, ok) = problem.window(theta, z_j, taus, contact)
        _, offset = _nuisance(theta, problem.fit, problem.phase0, problem.offset0)
        return ((ys[:, ::2] - (data - offset)) * mask[:, None]).ravel(), ok

    def refine(z_j, taus, data, mask):
        jac, (r, ok) = jax.jacfwd(
            lambda zz: (data_rows(zz, taus, data, mask)[0], data_rows(zz, taus, data, mask)),
            has_aux=True,
        )(z_j)
        a = jac.T @ jac
        step = -jnp.linalg.solve(a + 1e-6 * jnp.trace(a) * jnp.eye(4), jac.T @ r)
        r_new, ok_new = data_rows(z_j + step, taus, data, mask)
        good = ok & ok_new & jnp.all(jnp.isfinite(r_new))
        best = jnp.where(jnp.sum(r_new**2) < jnp.sum(r**2), jnp.sum(r_new**2), jnp.sum(r**2))
        return jnp.where(good, 0.5 * best, jnp.inf)

    losses = jax.vmap(refine)(z, problem.taus, problem.data, problem.mask)
    return jnp.sum(losses)


@eqx.filter_jit
def _screen_losses(problem, xs, contact):
    """`_screen_loss` of many candidates in one `vmap` (inf where a solve fails)."""
    losses = jax.vmap(_screen_loss, in_axes=(None, 0, None))(problem, xs, contact)
    return jnp.where(jnp.isfinite(losses), losses, jnp.inf)


def _global_starts(ev, z0, candidates, contact, polish, box) -> tuple[list, np.ndarray]:
    """The `polish` best distinct candidates by `_screen_loss` (window states from the
    data, one Gauss-Newton step each), screened in one vmap at the final stage's law.
    Returns (starts x, screened losses)."""
    xs = np.stack([_start_states(ev.problem, z0, c) for c in candidates])
    losses = np.asarray(_screen_losses(ev.problem, jnp.asarray(xs), contact))
    ev.revolutions += ev.window_revs * len(candidates) * (1 + 4 + 1)  # with the tangents
    # Every candidate failed: the guess is polished, to report the failure.
    chosen = _distinct_best(candidates, losses, box, polish)
    return [xs[k] for k in chosen], losses


def _polish(ev, x, stages, *, optimizer, box, max_iterations, ftol, reseeds, windows, n_rows):
    """The stages from one start, each optimised from the last's end (`_fit_stage`).
    Returns (x, r, J, converged, message, iterations)."""
    iterations = 0
    for number, stage in enumerate(stages):
        ev.contact = stage
        ev.stage = f"stage {number + 1}/{len(stages)}"
        # A wide stage only has to bring the fit into the final law's basin.
        tol = ftol if number == len(stages) - 1 else max(ftol, STAGE_FTOL)
        x, r, jac, converged, message, its = _fit_stage(
            ev,
            x,
            optimizer=optimizer,
            box=box,
            max_iterations=max_iterations,
            ftol=tol,
            reseeds=reseeds,
            windows=windows,
            n_rows=n_rows,
        )
        iterations += its
        if not np.all(np.isfinite(r)):
            break
    return x, r, jac, converged, message, iterations


def _minima(runs, fit, guess, problem, n_data, contact, n_rows=None) -> tuple:
    """The distinct local minima of the polished runs, best first (`Fit.minima`)."""
    labels, delta = _labels(fit), float(guess.delta)
    scale = np.array(
        [
            1.0 if name == "imbalance_phase" else delta if name.startswith("probe_offset") else None
            for name in labels
        ],
        dtype=object,
    )
    found = []
    for run in sorted(runs, key=lambda run: run["loss"]):
        values = _values(run["x"][: len(labels)], guess, fit, problem, contact)
        if "imbalance_phase" in fit:
            i = labels.index("imbalance_phase")
            values[i] = math.remainder(values[i], 2 * math.pi)

        def same(other, values=values):
            for v, w, sc in zip(values, other, scale):
                d = abs(math.remainder(v - w, 2 * math.pi)) if sc == 1.0 else abs(v - w)
                ref = sc if sc is not None else max(abs(v), abs(w), 1e-300)
                if d > DISTINCT * ref:
                    return False
            return True

        if any(same(f[0]) for f in found):
            continue
        found.append((values, run))
    out = []
    for values, run in found:
        entry = {}
        for name in fit:
            if name == "probe_offset":
                i = labels.index("probe_offset_x")
                entry[name] = (float(values[i]), float(values[i + 1]))
            else:
                entry[name] = float(values[labels.index(name)])
        r = run["r"]
        rms = (
            float(np.sqrt(np.sum(r[: n_rows or problem.data.size] ** 2) / n_data))
            if np.all(np.isfinite(r))
            else math.nan
        )
        entry.update(loss=run["loss"], rms=rms, converged=bool(run["converged"]))
        out.append(entry)
    return tuple(out)


# The methods `identify` can use.
METHODS = ("auto", "periodic", "shooting")
# Profile-likelihood intervals: each side is traced until the profiled chi^2 rises by the
# 0.99 quantile of chi^2 with one degree of freedom (so `Fit.interval` serves levels up to
# 0.99), in at most PROFILE_STEPS re-optimisations a side, the first PROFILE_FIRST
# standard errors out, each next step PROFILE_GROWTH times the last.
PROFILE_LEVEL = 0.99
PROFILE_STEPS = 10
PROFILE_FIRST = 1.0
PROFILE_GROWTH = 1.8
PROFILE_ITERATIONS = 10
PROFILE_FTOL = 1e-6
PROFILE_RETRIES = 3
# The steady-state screen's relative tolerance (candidates are ranked, not fitted).
SCREEN_RTOL = 1e-6
# A widened search (a fit inconsistent with the noise): this many times the starts, kc
# over WIDE_DECADES decades either way of the guess and of the equation-error estimate.
WIDE_STARTS = 4
WIDE_DECADES = 3.0


@dataclasses.dataclass(frozen=True)
class _Run:
    """The settings every stage of one `identify` call shares (its checked arguments), the
    law, the equation-error estimate and the progress bar."""

    contact: AbstractContact
    estimate: dict
    bar: object
    bounds: dict
    starts: int
    polish: int
    start: str
    phase0: float
    offset0: np.ndarray
    rtol: float
    atol: float
    solver: diffrax.AbstractAdaptiveSolver
    max_steps: int
    max_iterations: int
    ftol: float
    anneal: Sequence[float]
    window_revolutions: float
    join_weight: float
    optimizer: optax.GradientTransformation | None
    reseeds: int


def identify(
    orbit: Orbit,
    guess: RotorParams,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    method: str = "auto",
    contact: AbstractContact = SmoothContact(width=0.002),
    anneal: Sequence[float] = (0.05, 0.01),
    window_revolutions: float = 0.5,
    join_weight: float = 10.0,
    start: str = "global",
    bounds: dict | None = None,
    starts: int = 32,
    polish: int = 3,
    imbalance_phase: float = 0.0,
    probe_offset=(0.0, 0.0),
    optimizer: optax.GradientTransformation | None = None,
    max_iterations: int = 100,
    reseeds: int = 3,
    ftol: float = 1e-8,
    rtol: float = 1e-8,
    atol: float = 1e-13,
    max_steps: int = 4000,
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    progress: bool = True,
) -> Fit:
    r"""Identify rotor parameters from a measured orbit: steady-state fitting of a
    periodic record, multiple shooting of any record.

    The stages, in order:

    1. the arguments checked (`_validate`), the record's noise (`_verdict.noise_level`)
       and period (`_steady.record_period`);
    2. `method="periodic"`, or `"auto"` on a periodic record: the model's periodic orbit
       fitted to the whole record (`_fit_steady`: global start, Levenberg-Marquardt
       through the fixed point, profile-likelihood intervals), the search widened once
       when its best minimum is inconsistent with the noise;
    3. `method="shooting"`, or `"auto"` on a record that is not periodic or whose
       periodic fit stays inconsistent with the noise: multiple shooting
       (`_fit_shooting`, module docstring); under `"auto"` the fit with the lower
       full-record misfit is kept (the shooting fit's parameters evaluated by the
       steady-state model over the whole record, no window state free), and the reason
       says which;
    4. the verdict (`_finish`): covariance and intervals, the statistical test of the
       misfit against the noise (`_verdict`), the plausibility checks, the `Fit`.

    **Arguments:**

    - `orbit`: the measured `Orbit` (keyphasor-aligned time; its speed is the shaft's).
    - `guess`: `RotorParams` holding the known values and the starting guess of the fitted
      ones (> 0 for all but `kxy` and `g`, which are fitted in log space).
    - `fit`: names of the `RotorParams` fields to fit, e.g. `("kc", "mu")` (default),
      `("kc", "mu", "delta")`, or a comma-separated string; beside them the nuisances
      `"imbalance_phase"` (rad: the direction of the imbalance force at the keyphasor
      pulse) and `"probe_offset"` (the stator centre's (x, y) in the probes' frame, m:
      two unknowns subtracted from the measured x, y inside the residual).
    - `method`: `"auto"` (default: steady-state on a periodic record, multiple shooting
      otherwise or when the steady-state fit is inconsistent with the noise),
      `"periodic"` (steady-state only; a record that does not repeat is refused) or
      `"shooting"` (multiple shooting only).
    - `contact`: the contact law. Multiple shooting ends on it (a small `SmoothContact`
      width approaches the hard law of the paper); the steady-state fit integrates its
      hard law (the law a `SmoothContact` wraps) with steps landed on the kink.
    - `anneal`: smoothing widths (relative to delta) of the multiple-shooting stages
      before the final one; those not wider than `contact`'s width are skipped. `()` fits
      at `contact` only.
    - `window_revolutions`: revolutions per shooting window (a few; shorter for strongly
      chaotic records).
    - `join_weight`: weight of the join mismatch relative to one sample's misfit.
    - `start`: `"global"` (default): the guess, the equation-error estimate (weak form of
      Eqs. 12-13, linear in kc, kc mu, e cos phase, e sin phase, the offset) and `starts`
      Halton points over `bounds` are screened by their loss (multiple shooting: in one
      vmap, window states from the data; steady-state: the periodic orbit's misfit), and
      the `polish` best distinct ones are polished; the lowest polished loss wins and
      every distinct minimum is reported (`Fit.minima`). `"equation_error"`: one start,
      the estimate (falling back to the guess where the record gives none); `"guess"`:
      one start, the guess.
    - `bounds`: the global start's search region, name -> (low, high) in the field's
      units (`probe_offset`: one pair for both components, m); defaults in
      `_candidates` (kc a factor 10 either way of the guess, mu in [0.01, 1], the phase
      the whole circle, the offset 0.2 delta). `starts`: Halton points (>= 0);
      `polish`: starts polished (>= 1).
    - `imbalance_phase`, `probe_offset`: the known values (rad; m), or the start where
      fitted.
    - `optimizer`: None for Levenberg-Marquardt on the residuals; or an optax
      transformation (e.g. `optax.adam(1e-2)`, `optax.lbfgs()`) run on $\frac12\|r\|^2$
      (multiple shooting only: with one, `"auto"` shoots).
    - `max_iterations`: optimiser steps per stage (integer >= 1); `reseeds`: restarts of
      stuck windows per stage (integer >= 0); `ftol`: relative decrease of the loss
      below which the final stage has converged (the earlier ones stop at
      `max(ftol, 1e-3)`).
    - `rtol`, `atol`: integrator tolerances (atol in metres); `max_steps`: the
      integrator's step budget per revolution (a window of k revolutions, rounded up,
      gets `max_steps * k`); `solver`: diffrax solver, default Tsit5.
    - `progress`: a tqdm progress bar (stage, steps, loss) on stderr; False for none.

    **Returns:** a `Fit`; `success=False` with a `reason` when the optimiser did not
    converge, a solve failed, the misfit is inconsistent with the noise (`Fit.misfit_ratio`
    above `Fit.misfit_threshold`), or the fit is implausible. Bad arguments raise
    `ValueError` or `TypeError` before any work.
    """
    start_time = time.perf_counter()
    fit = _validate(
        orbit,
        guess,
        fit,
        contact,
        anneal,
        window_revolutions,
        join_weight,
        start,
        optimizer,
        max_iterations,
        reseeds,
        ftol,
        rtol,
        atol,
        max_steps,
        solver,
    )
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"identify: method must be one of {METHODS}, got {method!r}")
    if method == "periodic" and optimizer is not None:
        raise ValueError(
            "identify: method='periodic' uses Levenberg-Marquardt; optimizer "
            "is for method='shooting'"
        )
    bounds, phase0, offset0 = _check_global(
        fit, guess, bounds, starts, polish, imbalance_phase, probe_offset, progress
    )
    if method != "periodic":
        _windows(orbit, window_revolutions)
    delta = float(guess.delta)
    noise = noise_level(orbit, delta)
    period = record_period(orbit, delta, noise) if method != "shooting" else 0
    if method == "periodic" and not period:
        raise ValueError(
            f"identify: method='periodic' needs a record that repeats after at most "
            f"{PERIOD_LONGEST} revolutions to within its noise ({noise:.2g} delta); this one "
            "does not (chaotic, quasiperiodic, a long period or a transient): use "
            "method='shooting' or 'auto'"
        )
    solver = default_solver() if solver is None else solver
    estimate = {}
    if start in ("global", "equation_error"):
        estimate = _equation_error_estimate(
            orbit,
            guess,
            fit,
            exponent=_exponent(contact),
            imbalance_phase=phase0,
            probe_offset=offset0,
        )
    with tqdm(desc="identify", unit="step", disable=not progress, leave=False) as bar:
        run = _Run(
            contact=contact,
            estimate=estimate,
            bar=bar,
            bounds=bounds,
            starts=starts,
            polish=polish,
            start=start,
            phase0=phase0,
            offset0=offset0,
            rtol=rtol,
            atol=atol,
            solver=solver,
            max_steps=max_steps,
            max_iterations=max_iterations,
            ftol=ftol,
            anneal=anneal,
            window_revolutions=window_revolutions,
            join_weight=join_weight,
            optimizer=optimizer,
            reseeds=reseeds,
        )
        steady = shooting = None
        if period and optimizer is None:
            steady = _fit_steady(orbit, guess, fit, period, run)
            if not _consistent(steady, orbit, noise) and start == "global":
                steady = _better(steady, _fit_steady(orbit, guess, fit, period, run, wide=True))
        if method == "shooting" or (
            method == "auto" and (steady is None or not _consistent(steady, orbit, noise))
        ):
            shooting = _fit_shooting(orbit, guess, fit, run)
    outcome, note = _choose(steady, shooting, orbit, guess, fit, period, run)
    if outcome["method"] == "periodic" and _consistent(outcome, orbit, noise):
        # Intervals only where they mean something: a fit consistent with the noise.
        outcome["profiles"], more = outcome["trace"]()
        outcome["revolutions"] += more
    return _finish(orbit, guess, fit, outcome, noise, note, time.perf_counter() - start_time)


def _consistent(outcome: dict, orbit: Orbit, noise: float) -> bool:
    """Whether an outcome converged with a misfit consistent with the noise."""
    verdict = _misfit_verdict(outcome, orbit, noise)
    return bool(outcome["converged"]) and verdict["ratio"] <= verdict["threshold"]


def _better(a: dict, b: dict) -> dict:
    """The outcome with the lower data misfit (converged ones first)."""
    return min((a, b), key=lambda o: (not o["converged"], o["rss"]))


def _choose(steady, shooting, orbit, guess, fit, period, run):
    """The outcome kept, and a note saying which and why (`"auto"` with both)."""
    if steady is None:
        return shooting, ""
    if shooting is None:
        return steady, ""
    if not math.isfinite(steady["rss"]) and math.isfinite(shooting["rss"]):
        return shooting, "multiple shooting kept: the periodic fit failed"
    # The shooting fit's parameters over the whole record, no window state free.
    rss = _steady_rss(orbit, guess, fit, period, shooting["x"], run)
    if rss < steady["rss"] and shooting["converged"]:
        return shooting, (
            f"multiple shooting kept: its parameters' full-record rms misfit "
            f"{math.sqrt(rss / steady['n_residuals']):.3g} delta is below the periodic fit's "
            f"{math.sqrt(steady['rss'] / steady['n_residuals']):.3g}"
        )
    return steady, (
        f"periodic fit kept: its full-record rms misfit "
        f"{math.sqrt(steady['rss'] / steady['n_residuals']):.3g} delta is below that of the "
        f"multiple-shooting fit's parameters ({math.sqrt(rss / steady['n_residuals']):.3g})"
    )


def _steady_rss(orbit, guess, fit, period, theta, run) -> float:
    """The steady-state model's residual sum of squares at scaled unknowns `theta`."""
    problem, index, data, z0 = _steady_setup(orbit, guess, fit, period, run)
    ev = SteadyEvaluations(problem, index, data, _hard(run.contact), z0, theta)
    r, ok = ev.residual(np.asarray(theta))
    return float(r @ r) if ok else math.inf


def _hard(contact: AbstractContact) -> AbstractContact:
    """The hard law of `contact` (the law a `SmoothContact` wraps)."""
    return contact.law if isinstance(contact, SmoothContact) else contact


def _rewrap(contact: AbstractContact, law: AbstractContact) -> AbstractContact:
    """`contact` with its hard law replaced by `law` (the fitted one): the same structure as
    the argument the user passed."""
    if isinstance(contact, SmoothContact):
        return SmoothContact(contact.width, law)
    return law


def _steady_setup(orbit, guess, fit, period, run):
    return steady_problem(
        orbit,
        guess,
        fit,
        period,
        rtol=run.rtol,
        atol=run.atol,
        solver=run.solver,
        max_steps=run.max_steps,
        phase0=run.phase0,
        offset0=run.offset0,
    )


def _steady_candidates(
    fit, guess, estimate, orbit, contact, *, wide, bounds, starts, phase0, offset0, start
) -> np.ndarray:
    """The steady-state fit's starts (scaled unknowns), as `_candidates`; `wide`: kc over
    `WIDE_DECADES` decades either way of the guess and of the estimate, `WIDE_STARTS`
    times the Halton points."""
    p = len(_labels(fit))
    if start == "guess":
        return np.zeros((1, p))
    if start == "equation_error":
        return _scaled(estimate, fit, guess, phase0, offset0)[None, :]
    law = law_parameters(contact)
    if wide and "kc" in fit and "kc" not in bounds:
        anchors = [float(guess.kc)] + ([float(estimate["kc"])] if "kc" in estimate else [])
        span = 10.0**WIDE_DECADES
        bounds = {**bounds, "kc": (min(anchors) / span, max(anchors) * span)}
    count = starts * (WIDE_STARTS if wide else 1)
    return _candidates(fit, guess, bounds, count, phase0, offset0, estimate, orbit, law)


def _fit_steady(orbit, guess, fit, period, run, wide=False) -> dict:
    """The steady-state fit (`_steady`): the candidates screened by the periodic orbit's
    misfit (Newton from the record's state), the `polish` best distinct ones polished by
    Levenberg-Marquardt, profile-likelihood intervals at the best. Returns the outcome."""
    contact, estimate, bar = run.contact, run.estimate, run.bar
    bounds, starts, polish, start = run.bounds, run.starts, run.polish, run.start
    phase0, offset0, max_iterations, ftol = run.phase0, run.offset0, run.max_iterations, run.ftol
    problem, index, data, z0 = _steady_setup(orbit, guess, fit, period, run)
    law = _hard(contact)
    box = _search_box(fit, guess, estimate)
    candidates = _steady_candidates(
        fit,
        guess,
        estimate,
        orbit,
        contact,
        wide=wide,
        bounds=bounds,
        starts=starts,
        phase0=phase0,
        offset0=offset0,
        start=start,
    )
    candidates = np.array([_project(c, box) for c in candidates])
    screened, revolutions = [], 0.0
    # Ranking needs no tight solve: the same kernel at a looser tolerance (traced).
    rough = eqx.tree_at(lambda q: q.rtol, problem, jnp.maximum(problem.rtol, SCREEN_RTOL))
    for c in candidates:
        ev = SteadyEvaluations(rough, index, data, law, z0, c)
        screened.append(ev.screen(c))
        revolutions += ev.revolutions
    chosen = _distinct_best(candidates, np.array(screened), box, polish)
    runs = []
    for k in chosen:
        ev = SteadyEvaluations(problem, index, data, law, z0, candidates[k])
        ev.bar, ev.stage = bar, f"periodic fit, start {len(runs) + 1}/{len(chosen)}"
        out = _levenberg_marquardt(ev, candidates[k], box, max_iterations, ftol)
        x, r, jac, converged, message, its = out
        loss = 0.5 * float(r @ r) if np.all(np.isfinite(r)) else math.inf
        runs.append(
            dict(
                x=x,
                r=r,
                jac=jac,
                converged=converged,
                message=message,
                iterations=its,
                loss=loss,
                ev=ev,
                start=candidates[k],
            )
        )
    best = min(runs, key=lambda run: (not run["converged"], run["loss"]))
    ev = best["ev"]
    x, r, jac = best["x"], best["r"], best["jac"]
    finite = bool(np.all(np.isfinite(r)))
    n = r.size
    covariance, rms = _covariance(r, jac, x, fit, guess, n, n, law)
    params = _build_params(jnp.asarray(x), guess, fit)
    fitted_law = _build_contact(jnp.asarray(x), law, fit)
    phase, offset = _nuisance(jnp.asarray(x), fit, problem.phase0, problem.offset0)
    delta = float(guess.delta)
    model_xy = np.full((data.shape[0], 2), np.nan)
    monodromy = np.full((4, 4), np.nan)
    z_star = np.full(4, np.nan)
    if finite:
        z_star, monodromy = ev.z, ev.monodromy  # at the last accepted point, the optimum
        model_xy = (r.reshape(-1, 2) + data - np.asarray(offset)) * delta
    problems = []
    if finite and best["converged"]:
        multipliers = np.abs(np.linalg.eigvals(monodromy))
        if np.max(multipliers) >= 1.0:
            problems.append(
                f"the fitted periodic orbit is unstable (largest Floquet multiplier "
                f"{np.max(multipliers):.6g}): a machine cannot run on it; a local minimum"
            )
    total = revolutions + sum(run["ev"].revolutions for run in runs)
    values = [_values(v[: len(box)], guess, fit, problem, law) for v in ev.value_history]
    return dict(
        method="periodic",
        period=period,
        x=x,
        phase=float(phase),
        offset=np.asarray(offset) * delta,
        rss=float(r @ r) if finite else math.inf,
        n_residuals=n,
        unknowns=len(box),
        converged=bool(best["converged"]),
        message=best["message"],
        finite=finite,
        params=params,
        start=_build_params(jnp.asarray(best["start"]), guess, fit),
        contact=_rewrap(contact, fitted_law),
        covariance=covariance,
        rms=rms,
        residual=r.reshape(-1, 2) if finite else None,
        radius=np.hypot(model_xy[:, 0], model_xy[:, 1]) / delta,
        t=np.asarray(orbit.t),
        measured=np.stack([np.asarray(orbit.x), np.asarray(orbit.y)], -1),
        model=model_xy + np.asarray(offset) * delta,
        window_states=z_star[None, :] * delta,
        minima=_minima(runs, fit, guess, problem, n, law, n),
        problems=problems,
        profiles={},
        loss_history=ev.loss_history,
        value_history=values,
        revolution_history=ev.revolution_history,
        iterations=sum(r_["iterations"] for r_ in runs),
        revolutions=total,
        widths=(0.0,),
        window_rms=None,
        box=box,
        trace=lambda: _profiles(problem, index, data, law, ev.z, x, r, jac, fit, guess, box),
    )


def _distinct_best(candidates, losses, box, count) -> list[int]:
    """The indices of the `count` lowest finite losses among candidates that differ by 2 %
    of the search span (the lowest one when none is finite)."""
    span = np.where(np.isfinite(box), 2 * box, 2 * math.pi)
    chosen = []
    for k in np.argsort(losses, kind="stable"):
        if not np.isfinite(losses[k]):
            break
        if all(np.max(np.abs(candidates[k] - candidates[j]) / span) > 0.02 for j in chosen):
            chosen.append(int(k))
        if len(chosen) == count:
            break
    return chosen or [0]


def _chi2_quantile(level: float) -> float:
    """The `level` quantile of chi^2 with one degree of freedom."""
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    return z * z


def _profiles(problem, index, data, law, z, x, r, jac, fit, guess, box):
    r"""Profile likelihoods of the fitted RotorParams fields and law parameters.

    For each, the unknown is held at values stepping out from the optimum on either side
    and the others re-optimised (Levenberg-Marquardt, warm-started); the profiled
    $\Delta\chi^2 = (\mathrm{RSS} - \mathrm{RSS}_{min})/s^2$, $s^2 = \mathrm{RSS}_{min}/(N-p)$,
    is recorded until it passes the `PROFILE_LEVEL` quantile of $\chi^2_1$ or the search
    box ends. Returns ({name: {"value": [...], "dchi2": [...]}} in the field's units,
    sorted by value; revolutions integrated)."""
    labels = _labels(fit)
    p = len(labels)
    rss = float(r @ r)
    s2 = rss / max(r.size - p, 1)
    try:
        se = np.sqrt(np.maximum(np.diag(np.linalg.inv(jac.T @ jac)) * s2, 1e-12))
    except np.linalg.LinAlgError:
        se = np.full(p, 0.1)
    target = _chi2_quantile(PROFILE_LEVEL)
    out, revolutions = {}, 0.0
    for i, name in enumerate(labels):
        if name in NUISANCE or name.startswith("probe_offset"):
            continue
        free = np.array([j for j in range(p) if j != i], dtype=int)
        points = [(float(x[i]), 0.0)]
        failed = {}
        for side in (1.0, -1.0):
            h, held, warm, zz = PROFILE_FIRST * se[i], float(x[i]), x[free], z
            retries, failed[side] = 0, False
            for _ in range(PROFILE_STEPS + PROFILE_RETRIES):
                trial = held + side * h
                if abs(trial) > box[i]:
                    break
                template = np.array(x, dtype=np.float64)
                template[i] = trial
                ev = SteadyEvaluations(problem, index, data, law, zz, template, free)
                if free.size:
                    moved, r_i, _, _, _, _ = _levenberg_marquardt(
                        ev, warm, box[free], PROFILE_ITERATIONS, PROFILE_FTOL
                    )
                    ok = bool(np.all(np.isfinite(r_i)))
                else:
                    moved, (r_i, ok) = warm, ev.residual(np.zeros(0))
                revolutions += ev.revolutions
                if not ok:
                    # A re-optimisation that failed (the orbit lost from a far start) is
                    # tried again closer; a side that keeps failing is extrapolated.
                    retries += 1
                    if retries > PROFILE_RETRIES:
                        failed[side] = True
                        break
                    h /= 2
                    continue
                held, warm = trial, moved
                dchi2 = max((float(r_i @ r_i) - rss) / s2, 0.0)
                points.append((held, dchi2))
                if dchi2 > target:
                    break
                zz, h = ev.z, h * PROFILE_GROWTH
        points.sort()
        values = []
        for held, _ in points:
            theta = np.array(x, dtype=np.float64)
            theta[i] = held
            values.append(float(_values(theta, guess, fit, problem, law)[i]))
        out[name] = {
            "value": values,
            "dchi2": [d for _, d in points],
            "bounded": [points[0][1] > target, points[-1][1] > target],
            "failed": [failed[-1.0], failed[1.0]],
        }
    return out, revolutions


def _fit_shooting(orbit, guess, fit, run) -> dict:
    """Multiple shooting (module docstring): the candidate starts (`_candidates`, screened
    in one vmap by `_global_starts`), each of the best few polished through the stages
    (`anneal` widths, then `contact`; `_polish`, `_fit_stage`), the covariance at the
    best optimum (`_covariance`). Returns the outcome."""
    contact, estimate, bar, anneal = run.contact, run.estimate, run.bar, run.anneal
    bounds, starts, polish, start = run.bounds, run.starts, run.polish, run.start
    phase0, offset0, rtol, atol = run.phase0, run.offset0, run.rtol, run.atol
    solver, max_steps, max_iterations, ftol = (
        run.solver,
        run.max_steps,
        run.max_iterations,
        run.ftol,
    )
    window_revolutions, join_weight = run.window_revolutions, run.join_weight
    optimizer, reseeds = run.optimizer, run.reseeds
    stages, widths = _stages(contact, anneal)
    labels = _labels(fit)
    p = len(labels)
    problem, z0, index, mask, window_revs = _shooting_problem(
        orbit,
        guess,
        fit,
        window_revolutions=window_revolutions,
        join_weight=join_weight,
        rtol=rtol,
        atol=atol,
        solver=solver,
        max_steps=max_steps,
        imbalance_phase=phase0,
        probe_offset=offset0,
    )
    windows, n_rows, n_data = index.shape[0], problem.data.size, int(mask.sum()) * 2
    box = _search_box(fit, guess, estimate)
    screen = _Evaluations(problem, window_revs, guess, fit)
    if start == "global":
        candidates = _candidates(
            fit, guess, bounds, starts, phase0, offset0, estimate, orbit, law_parameters(contact)
        )
        xs, _ = _global_starts(screen, z0, candidates, stages[-1], polish, box)
    elif start == "equation_error":
        xs = [_start_states(problem, z0, _scaled(estimate, fit, guess, phase0, offset0))]
    else:
        xs = [_start_states(problem, z0, np.zeros(p))]
    xs = [_project(x, box) for x in xs]
    runs = []
    for k, x in enumerate(xs):
        ev = _Evaluations(problem, window_revs, guess, fit)
        ev.bar = bar
        bar.set_description(f"identify (shooting), start {k + 1}/{len(xs)}")
        out = _polish(
            ev,
            x,
            stages,
            optimizer=optimizer,
            box=box,
            max_iterations=max_iterations,
            ftol=ftol,
            reseeds=reseeds,
            windows=windows,
            n_rows=n_rows,
        )
        r = out[1]
        loss = 0.5 * float(r @ r) if np.all(np.isfinite(r)) else math.inf
        runs.append(
            dict(
                zip(("x", "r", "jac", "converged", "message", "iterations"), out),
                loss=loss,
                ev=ev,
                start=x,
            )
        )
    best = min(runs, key=lambda run: (not run["converged"], run["loss"]))
    x, r, jac = best["x"], best["r"], best["jac"]
    ev = best["ev"]
    finite = bool(np.all(np.isfinite(r)))
    covariance, rms = _covariance(r, jac, x, fit, guess, n_data, n_rows, ev.contact)
    params = _build_params(jnp.asarray(x[:p]), guess, fit)
    fitted_contact = _build_contact(jnp.asarray(x[:p]), ev.contact, fit)
    phase, offset = _nuisance(jnp.asarray(x[:p]), fit, problem.phase0, problem.offset0)
    offset = np.asarray(offset) * float(guess.delta)
    keep = mask.astype(bool)
    delta = float(guess.delta)
    model = np.full((index.shape[0], index.shape[1], 2), np.nan)
    if finite:
        ys = jax.vmap(problem.window, in_axes=(None, 0, 0, None))(
            jnp.asarray(x[:p]), jnp.asarray(x[p:].reshape(-1, 4)), problem.taus, ev.contact
        )[1][0]
        model = np.asarray(ys)[..., ::2]
    tau = np.asarray(orbit.tau)
    x_meas, y_meas = np.asarray(orbit.x), np.asarray(orbit.y)
    measured = np.stack([x_meas[index][keep], y_meas[index][keep]], axis=-1)
    model = model[keep]
    residual = (r[:n_rows].reshape(index.shape[0], index.shape[1], 2)[keep]) if finite else None
    window_rms = np.sqrt(np.mean(r[:n_rows].reshape(windows, -1) ** 2, axis=1)) if finite else None
    rss = float(r[:n_rows] @ r[:n_rows]) if finite else math.inf
    return dict(
        method="shooting",
        period=0,
        x=x[:p],
        phase=float(phase),
        offset=offset,
        rss=rss,
        n_residuals=n_data,
        unknowns=p + 4 * windows,
        converged=bool(best["converged"]),
        message=best["message"],
        finite=finite,
        params=params,
        start=_build_params(jnp.asarray(best["start"][:p]), guess, fit),
        contact=fitted_contact,
        covariance=covariance,
        rms=rms,
        residual=residual,
        radius=np.hypot(model[:, 0], model[:, 1]),
        t=tau[index][keep] / float(orbit.speed),
        measured=measured,
        model=model * delta + offset,
        window_states=x[p:].reshape(-1, 4) * delta,
        minima=_minima(runs, fit, guess, problem, n_data, ev.contact),
        problems=[],
        profiles={},
        loss_history=ev.loss_history,
        value_history=ev.value_history,
        revolution_history=ev.revolution_history,
        iterations=sum(run["iterations"] for run in runs),
        revolutions=screen.revolutions + sum(run["ev"].revolutions for run in runs),
        widths=tuple(widths),
        window_rms=window_rms,
        box=box,
    )


def _misfit_verdict(outcome: dict, orbit: Orbit, noise: float) -> dict:
    """The misfit ratio and its threshold (`_verdict`), the model's floor allowed for:
    the threshold is $T^*\\sqrt{1 + (floor/\\hat\\sigma)^2}$, so that on a noise-free
    record the misfit is judged against the model's own error."""
    floor = STEADY_FLOOR if outcome["method"] == "periodic" else MISFIT_FLOOR
    if outcome["widths"][-1] == 0.0 and outcome["method"] == "shooting":
        floor = STEADY_FLOOR
    n, k = outcome["n_residuals"], outcome["unknowns"]
    ratio = misfit_ratio(outcome["rss"], n, k, noise) if math.isfinite(outcome["rss"]) else math.inf
    base = misfit_threshold(np.asarray(orbit.t).size, n, k)
    threshold = base * math.sqrt(1.0 + (floor / noise) ** 2) if noise > 0 else math.inf
    return {"ratio": ratio, "threshold": threshold, "base": base}


def _interval_from_profile(profile: dict, level: float) -> tuple[float, float]:
    """The `level` interval of a traced profile: where $\\Delta\\chi^2$ crosses the
    $\\chi^2_1$ quantile, interpolated linearly in $\\sqrt{\\Delta\\chi^2}$; an end the trace
    did not reach is unbounded (0 or -inf below, inf above), unless the trace stopped on
    failed re-optimisations: then its farthest point is extrapolated linearly in
    $\\sqrt{\\Delta\\chi^2}$."""
    values = np.asarray(profile["value"], dtype=np.float64)
    dchi2 = np.asarray(profile["dchi2"], dtype=np.float64)
    q = math.sqrt(_chi2_quantile(level))
    root = np.sqrt(dchi2)
    best = int(np.argmin(dchi2))
    ends = []
    for step in (-1, 1):
        end = None
        j = best
        while 0 <= j + step < values.size:
            a, b = j, j + step
            if root[b] >= q:
                w = (q - root[a]) / (root[b] - root[a]) if root[b] > root[a] else 1.0
                end = float(values[a] + w * (values[b] - values[a]))
                break
            j = b
        if end is None and profile.get("failed", [False, False])[(step + 1) // 2]:
            # The trace stopped on failed re-optimisations: extrapolate its farthest point
            # linearly in sqrt(dchi2), as a quadratic valley would continue.
            far = 0 if step < 0 else values.size - 1
            if far != best and root[far] > 0:
                end = float(values[best] + (values[far] - values[best]) * q / root[far])
        ends.append(end)
    low = ends[0] if ends[0] is not None else (0.0 if values[best] > 0 else -math.inf)
    high = ends[1] if ends[1] is not None else math.inf
    return low, high


def _finish(orbit, guess, fit, outcome, noise, note, wall_time) -> Fit:
    """The verdict and the `Fit`: standard errors, correlation, intervals, the misfit
    test (`_verdict`), the plausibility checks, the information criteria."""
    labels = _labels(fit)
    covariance = outcome["covariance"]
    variances = np.diag(covariance)
    errors = np.array([math.sqrt(v) if np.isfinite(v) and v >= 0 else math.inf for v in variances])
    stderr = {}
    for name in fit:
        if name == "probe_offset":
            i = labels.index("probe_offset_x")
            stderr[name] = jnp.asarray(errors[i : i + 2])
        else:
            stderr[name] = jnp.asarray(errors[labels.index(name)])
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(errors, errors)
    x = outcome["x"]
    params, contact = outcome["params"], outcome["contact"]
    verdict = _misfit_verdict(outcome, orbit, noise)
    finite, converged = outcome["finite"], outcome["converged"]
    intervals = {}
    for name in fit:
        if name in NUISANCE:
            continue
        profile = outcome["profiles"].get(name)
        if profile is not None:
            intervals[name] = _interval_from_profile(profile, 0.95)
    problems = (
        [] if converged and finite else [outcome["message"] if not converged else "a solve failed"]
    )
    if finite and converged and not np.all(np.isfinite(covariance) & (variances >= 0)):
        problems.append("the covariance is singular: the data do not determine every fitted field")
    elif finite:
        problems += outcome["problems"]
        problems += _implausibilities(
            fit,
            params,
            stderr,
            intervals,
            x,
            outcome["box"],
            outcome["window_rms"],
            contact,
        )
    if finite and verdict["ratio"] > verdict["threshold"]:
        hint = diagnosis(
            outcome["residual"],
            outcome["radius"],
            float(guess.delta),
            noise,
            verdict["base"],
            len(outcome["minima"]),
        )
        problems.append(
            f"the misfit is inconsistent with the noise: rms misfit / noise = "
            f"{verdict['ratio']:.3g} > {verdict['threshold']:.3g} (the {1 - SIGNIFICANCE:.1%} "
            f"quantile of its distribution for a right model; noise estimated "
            f"{noise:.2g} delta); this suggests {hint}"
        )
    message = outcome["message"] + (f"; {note}" if note else "")
    phase_value = math.remainder(float(outcome["phase"]), 2 * math.pi)
    return Fit(
        params=params,
        start=outcome["start"],
        stderr=stderr,
        covariance=jnp.asarray(covariance),
        correlation=jnp.asarray(correlation),
        imbalance_phase=jnp.asarray(phase_value),
        probe_offset=jnp.asarray(outcome["offset"]),
        minima=outcome["minima"],
        speed=orbit.speed,
        success=jnp.asarray(not problems),
        loss_history=jnp.asarray(outcome["loss_history"]),
        value_history=jnp.asarray(np.array(outcome["value_history"]).reshape(-1, len(labels))),
        revolution_history=jnp.asarray(outcome["revolution_history"]),
        rms=outcome["rms"],
        noise=noise,
        t=jnp.asarray(outcome["t"]),
        measured=jnp.asarray(outcome["measured"]),
        model=jnp.asarray(outcome["model"]),
        window_states=jnp.asarray(outcome["window_states"]),
        contact=contact,
        misfit_ratio=verdict["ratio"],
        misfit_threshold=verdict["threshold"],
        intervals={k: tuple(v) for k, v in intervals.items()},
        profiles=outcome["profiles"],
        **_information(
            outcome["rss"], outcome["n_residuals"], outcome["unknowns"], float(guess.delta)
        ),
        fit=fit,
        labels=labels,
        reason="; ".join(problems + ([note] if note else [])) if problems else message,
        widths=outcome["widths"],
        iterations=outcome["iterations"],
        simulated_revolutions=outcome["revolutions"],
        wall_time=wall_time,
        method=outcome["method"],
        period=outcome["period"],
    )


def _exponent(contact: AbstractContact) -> float:
    """The normal law's exponent (1 for the paper's linear law)."""
    law = contact.law if isinstance(contact, SmoothContact) else contact
    return float(getattr(law, "exponent", 1.0))


def _information(rss: float, n_data: int, unknowns: int, delta: float) -> dict:
    r"""Gaussian log-likelihood, AIC and BIC of a fit (`Fit`'s docstring): $N$ = `n_data`
    residuals of sum of squares `rss` (delta^2), $k$ = `unknowns` + 1 free parameters."""
    if not (math.isfinite(rss) and rss > 0):
        return {"log_likelihood": math.nan, "aic": math.nan, "bic": math.nan}
    sigma2 = rss / n_data * delta**2
    log_likelihood = -0.5 * n_data * (math.log(2 * math.pi * sigma2) + 1.0)
    k = unknowns + 1
    return {
        "log_likelihood": log_likelihood,
        "aic": 2 * k - 2 * log_likelihood,
        "bic": k * math.log(n_data) - 2 * log_likelihood,
    }
