r"""Is a fit consistent with the probe noise? The statistical verdict of `identify`.

**The noise.** The probe noise standard deviation $\sigma$ is estimated from the record
alone (`noise_level`): the `NOISE_DIFFERENCE_ORDER`-th difference of white noise has
standard deviation $\sigma\sqrt{\binom{2k}{k}}$, while that of a smooth orbit sampled $N$
times a revolution shrinks like $(2\pi h/N)^k$ for its $h$-th harmonic; the median absolute
difference over both probes (times 1.4826, the Gaussian's ratio of standard deviation to
median absolute value) is robust to the few samples around a rub. What the orbit itself
contributes biases $\hat\sigma$ high, which only makes the test below more lenient.

**The test.** The hypothesis is that the fitted model is right and the residuals are the
probe noise: independent Gaussian errors of the one $\sigma$ that $\hat\sigma$ estimates.
The statistic is the misfit ratio

$$T = \frac{\sqrt{\mathrm{RSS}/(N - k)}}{\hat\sigma},$$

$N$ the residual count (two a sample), $k$ the fit's free unknowns (so that the
degrees of freedom the fit absorbs, window states included, do not make a fit look
better than the noise). $T$ scatters about 1 for two reasons: the residuals' own
$\chi^2$ scatter, and the scatter of $\hat\sigma$, an estimator of modest efficiency whose
differences of neighbouring samples are correlated with one another and with the
residuals (they are the same noise). Both are allowed for by taking the null
distribution of $\log T$ from a Monte Carlo of white noise of the record's own length
through the same estimator (`null_distribution`: `NULL_RECORDS` records, seeded, so the threshold
is a reproducible number), normal in $\log T$ to a good approximation; the residuals'
$\chi^2$ scatter with $N - k$ degrees of freedom instead of $N$ is added to its
variance. The fit is flagged when

$$T > T^* = \exp\left(m + z_{1-\alpha}\, s\right),$$

$m$, $s$ the null mean and standard deviation of $\log T$, at significance
$\alpha$ = `SIGNIFICANCE` (a fit of a right model is flagged with probability
$\alpha$; the rate measured on clean fits of the project's own records is in
`docs/identification.md`). $T^*$ is close to 1 on a record of a few thousand samples: a
misfit a little above the noise is already beyond chance, which a rule of thumb such as
"three times the noise" would pass.

A noise-free record has $\hat\sigma$ near zero; the model's own error (the integrator's,
a smoothed law's bias) is then what the misfit measures, so a fit is flagged only when
its rms misfit also exceeds the model's floor (`floor` of `verdict`).

The test assumes white probe noise. Noise correlated between neighbouring samples (a
record resampled by interpolation, an anti-aliasing filter near the sampling rate) makes
$\hat\sigma$ underestimate the noise and the test flag fits that are right.

**Uncertainty.** At the optimum, $\mathrm{cov} = s^2 (J^T J)^{-1}$ with
$s^2 = \|r_{data}\|^2/(N_{data} - N_{unknowns})$; the parameters' block of the full inverse
is taken, which marginalises over the window states (`fit_covariance`).

**Plausibility.** A converged optimiser is not yet a right answer: a wrong clearance,
speed or known parameter makes the optimiser settle on whatever compromise fits best.
Beside the misfit test, a fit is not a success (`implausibilities`) when

- a fitted field is not determined by the data: its standard error exceeds
  `MAX_RELATIVE_STDERR` of its value, or its profile-likelihood interval is unbounded or
  wider than that standard error would make it;
- a fitted field ends on the search box (`SEARCH_RANGE`: a factor from its start; the
  optimiser's steps are projected onto it, so a runaway field stops there);
- a few shooting windows are fitted far worse than the rest (`STUCK_FACTOR`): a local
  minimum, or a fault in the record there;
- the fitted periodic orbit is unstable: no machine runs on it.
"""

import functools
import math
from statistics import NormalDist

import jax.numpy as jnp
import numpy as np

from ._record import as_record
from ._steady import STEADY_FLOOR
from ._unknowns import (
    NUISANCE,
    OFFSET_RANGE,
    SEARCH_RANGE,
    build_contact,
    build_params,
    fitted_value,
    is_log,
    linear_scale,
    unknown_labels,
)

# Order of the differences the noise level is estimated from (`noise_level`).
NOISE_DIFFERENCE_ORDER = 6
# The test's significance: the probability that a fit of the right model is flagged.
SIGNIFICANCE = 1e-3
# White-noise records simulated for the null distribution of the misfit ratio.
NULL_RECORDS = 256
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


def _difference_sigma(u: np.ndarray) -> float:
    """$\\hat\\sigma$ of the samples `u` (rows: probes) from their differences."""
    k = NOISE_DIFFERENCE_ORDER
    norm = math.sqrt(math.comb(2 * k, k))
    diffs = np.diff(u, n=k, axis=-1).reshape(-1)
    return float(1.4826 * np.median(np.abs(diffs)) / norm)


def noise_level(orbit, delta: float) -> float:
    """Probe noise standard deviation (in delta) estimated from the record alone (module
    docstring)."""
    return _difference_sigma(as_record(orbit).rows) / delta


@functools.lru_cache(maxsize=64)
def null_distribution(samples: int) -> tuple[float, float]:
    r"""Mean and standard deviation of $\log(\mathrm{rms}/\hat\sigma)$ for white noise of
    `samples` samples a probe, two probes (module docstring): a seeded Monte Carlo of
    `NULL_RECORDS` records."""
    rng = np.random.default_rng(20150601)
    logs = np.empty(NULL_RECORDS)
    for i in range(NULL_RECORDS):
        u = rng.standard_normal((2, samples))
        logs[i] = math.log(math.sqrt(np.mean(u * u)) / _difference_sigma(u))
    return float(np.mean(logs)), float(np.std(logs, ddof=1))


def misfit_threshold(
    samples: int, residuals: int, unknowns: int, significance: float = SIGNIFICANCE
) -> float:
    """$T^*$: the misfit ratio above which a fit is flagged (module docstring).

    **Arguments:** `samples` a probe in the record the noise is estimated from,
    `residuals` $N$, `unknowns` $k$, `significance` $\\alpha$."""
    mean, sd = null_distribution(int(samples))
    dof = max(residuals - unknowns, 1)
    # The simulated records' chi^2 scatter has 2 * samples degrees of freedom; the fit's
    # residuals have N - k.
    variance = sd * sd + max(1.0 / (2 * dof) - 1.0 / (4 * samples), 0.0)
    z = NormalDist().inv_cdf(1.0 - significance)
    return math.exp(mean + z * math.sqrt(variance))


def misfit_ratio(rss: float, residuals: int, unknowns: int, noise: float) -> float:
    """$T$ of a fit: residual sum of squares `rss` (delta^2), $N$, $k$, $\\hat\\sigma$
    (delta). Infinite for a noise-free record's nonzero misfit."""
    rms = math.sqrt(rss / max(residuals - unknowns, 1))
    if noise > 0:
        return rms / noise
    return math.inf if rms > 0 else 0.0


def diagnosis(
    residual: np.ndarray,
    radius: np.ndarray,
    delta: float,
    noise: float,
    threshold: float,
    minima: int,
) -> str:
    """What an inconsistent misfit suggests, from where it sits: `residual` (samples, 2)
    and the fitted model's `radius` (samples,), both in delta; `minima` the distinct minima
    the search found."""
    r2 = np.sum(residual * residual, axis=1) / 2
    touching = radius > 1.0
    limit = (threshold * noise) ** 2
    hints = []
    if np.any(touching) and np.sum(~touching) >= 16:
        inside, outside = float(np.mean(r2[touching])), float(np.mean(r2[~touching]))
        if outside <= limit < inside:
            hints.append(
                f"the misfit sits in the contact episodes (rms {math.sqrt(inside):.3g} delta "
                f"there, {math.sqrt(outside):.3g} out of contact): a wrong contact law "
                "(compare_contact_laws) or a local minimum in the law's parameters"
            )
        elif outside > limit:
            hints.append(
                f"the misfit spans the orbit out of contact too (rms {math.sqrt(outside):.3g} "
                "delta there): a wrong fixed parameter (delta, the speed, e, the support "
                "stiffness or damping, the keyphasor alignment); fit it, e.g. "
                "fit=('kc', 'mu', 'delta')"
            )
    if not hints:
        hints.append(
            "a wrong fixed parameter (delta, the speed, e, the support), a wrong contact law, "
            "or a local minimum"
        )
    if minima > 1:
        hints.append(f"the search ended in {minima} distinct minima: a local minimum is possible")
    return "; ".join(hints)


def fit_covariance(r, jac, x, fit, guess, n_data, n_rows, contact):
    r"""Covariance of the fitted fields, their standard errors, and the rms misfit.

    $\mathrm{cov} = s^2 (J^T J)^{-1}$, $s^2 = \|r_{data}\|^2/(N_{data} - N_{unknowns})$, the
    fields' block of the full inverse (marginal over the window states), carried from the
    scaled unknowns to the fields by the chain rule. Non-finite residuals give NaN.
    """
    labels = unknown_labels(fit)
    p = len(labels)
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(jac))):
        return np.full((p, p), np.nan), math.nan
    r_data = r[:n_rows]
    s2 = float(r_data @ r_data) / max(n_data - x.size, 1)
    try:
        cov_theta = s2 * np.linalg.inv(jac.T @ jac)[:p, :p]
    except np.linalg.LinAlgError:
        cov_theta = np.full((p, p), np.inf)
    params = build_params(jnp.asarray(x[:p]), guess, fit)
    contact = build_contact(jnp.asarray(x[:p]), contact, fit)
    # d value / d theta: the value for log-space fields, the scale for linear ones, 1 for
    # the phase (rad), delta for the offset (m).
    scale = np.array(
        [
            fitted_value(params, contact, name)
            if is_log(name, guess)
            else 1.0
            if name == "imbalance_phase"
            else float(guess.clearance)
            if name.startswith("probe_offset")
            else float(linear_scale(guess, name))
            for name in labels
        ]
    )
    return cov_theta * scale[:, None] * scale[None, :], float(np.sqrt(r_data @ r_data / n_data))


def implausibilities(fit, params, stderr, intervals, x, box, window_rms, contact) -> list[str]:
    """Why a converged fit cannot be right (module docstring, "Plausibility"); [] if none.
    A field with a profile-likelihood interval (`intervals`, 95 %) is judged by it: not
    determined when it is unbounded or spans more than the factor a relative standard
    error of `MAX_RELATIVE_STDERR` would give."""
    problems = []
    for name in NUISANCE:
        if name not in fit:
            continue
        unit = 1.0 if name == "imbalance_phase" else float(params.clearance)
        worst = float(np.max(np.asarray(stderr[name]))) / unit
        if not worst <= MAX_NUISANCE_STDERR:
            problems.append(
                f"{name} is not determined by the data: standard error {worst:.2g} "
                f"{'rad' if unit == 1.0 else 'delta'} > {MAX_NUISANCE_STDERR:g}"
            )
    z = NormalDist().inv_cdf(0.975)
    for name in (name for name in fit if name not in NUISANCE):
        value, err = fitted_value(params, contact, name), float(stderr[name])
        log = is_log(name, params)
        ref = abs(value) if log else max(abs(value), float(linear_scale(params, name)))
        if name in intervals:
            low, high = intervals[name]
            wide = (
                not (low > 0 and math.isfinite(high))
                or high / low > math.exp(2 * z * MAX_RELATIVE_STDERR)
                if log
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
    labels = unknown_labels(fit)
    at_bound = [name for name, v, b in zip(labels, x[: box.size], box) if abs(v) >= b * (1 - 1e-9)]
    for name in at_bound:
        if name.startswith("probe_offset"):
            problems.append(
                f"{name} ended on a bound of the search ({OFFSET_RANGE:g} delta from the "
                "probes' zero): the stator centre cannot be that far from it"
            )
            continue
        span = f"a factor {SEARCH_RANGE:g}" if is_log(name, params) else f"{SEARCH_RANGE:g} scales"
        problems.append(
            f"{name} = {fitted_value(params, contact, name):.4g} ended on a bound of the search "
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
            "try search='equation_error', more reseeds, or check the data"
        )
    return problems


def _floor(outcome) -> float:
    """The misfit the method's model leaves on exact data (delta)."""
    if outcome.method == "periodic" or outcome.widths[-1] == 0.0:
        return STEADY_FLOOR
    return MISFIT_FLOOR


def misfit_verdict(outcome, orbit, noise: float) -> dict:
    """The misfit ratio and its threshold (`_verdict`), the model's floor allowed for:
    the threshold is $T^*\\sqrt{1 + (floor/\\hat\\sigma)^2}$, so that on a noise-free
    record the misfit is judged against the model's own error."""
    n, k = outcome.n_residuals, outcome.unknowns
    ratio = misfit_ratio(outcome.rss, n, k, noise) if math.isfinite(outcome.rss) else math.inf
    # Each pair's two probes are as many samples again for the noise estimate's null law.
    base = misfit_threshold(np.asarray(orbit.t).size * len(as_record(orbit).pairs), n, k)
    floor = _floor(outcome)
    threshold = base * math.sqrt(1.0 + (floor / noise) ** 2) if noise > 0 else math.inf
    return {"ratio": ratio, "threshold": threshold, "base": base}


def consistent(outcome, orbit, noise: float) -> bool:
    """Whether an outcome converged with a misfit consistent with the noise."""
    verdict = misfit_verdict(outcome, orbit, noise)
    return bool(outcome.converged) and verdict["ratio"] <= verdict["threshold"]


def information_criteria(rss: float, n_data: int, unknowns: int, delta: float) -> dict:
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
