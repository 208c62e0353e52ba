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
through the same estimator (`null_distribution`: 256 records, seeded, so the threshold
is a reproducible number), normal in $\log T$ to a good approximation; the residuals'
$\chi^2$ scatter with $N - k$ degrees of freedom instead of $N$ is added to its
variance. The fit is flagged when

$$T > T^* = \exp\left(m + z_{1-\alpha}\, s\right),$$

$m$, $s$ the null mean and standard deviation of $\log T$, at significance
$\alpha$ = `SIGNIFICANCE` (a fit of a right model is flagged with probability
$\alpha$; the rate measured on clean fits of the project's own records is in
`docs/identification.md`). On a record of 40 revolutions at 64 samples $T^*$ is about
1.1: a misfit 10 % above the noise is already far beyond chance, where the old rule of
thumb (three times the noise) let fits 60 standard errors wrong pass.

A noise-free record has $\hat\sigma$ near zero; the model's own error (the integrator's,
a smoothed law's bias) is then what the misfit measures, so a fit is flagged only when
its rms misfit also exceeds the model's floor (`floor` of `verdict`).

The test assumes white probe noise. Noise correlated between neighbouring samples (a
record resampled by interpolation, an anti-aliasing filter near the sampling rate) makes
$\hat\sigma$ underestimate the noise and the test flag fits that are right.
"""

import functools
import math
from statistics import NormalDist

import numpy as np

# Order of the differences the noise level is estimated from (`noise_level`).
NOISE_DIFFERENCE_ORDER = 6
# The test's significance: the probability that a fit of the right model is flagged.
SIGNIFICANCE = 1e-3
# White-noise records simulated for the null distribution of the misfit ratio.
NULL_RECORDS = 256


def _difference_sigma(u: np.ndarray) -> float:
    """$\\hat\\sigma$ of the samples `u` (rows: probes) from their differences."""
    k = NOISE_DIFFERENCE_ORDER
    norm = math.sqrt(math.comb(2 * k, k))
    diffs = np.diff(u, n=k, axis=-1).reshape(-1)
    return float(1.4826 * np.median(np.abs(diffs)) / norm)


def noise_level(orbit, delta: float) -> float:
    """Probe noise standard deviation (in delta) estimated from the record alone (module
    docstring)."""
    return _difference_sigma(np.stack([np.asarray(orbit.x), np.asarray(orbit.y)])) / delta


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
