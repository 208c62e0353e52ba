r"""Profile-likelihood intervals: uncertainty that holds in flat valleys.

Where a parameter is weakly determined (a near-full annular rub, whose penetrations are
small next to the probe noise, determines $k_c$ only loosely), a Gauss-Newton standard
error describes the curvature at the optimum and nothing beyond it. The periodic fit
therefore traces the profile likelihood of each fitted field (`trace_profiles`): the
field held at values stepping out from the optimum, the others re-optimised, until the
profiled $\Delta\chi^2$ passes the 0.99 quantile of $\chi^2_1$; `Fit.interval(name,
level)` reads the interval off it (`interval_from_profile`, Wilks' theorem), and an end
the data do not bound is reported as unbounded. Multiple-shooting fits, whose
re-optimisation would carry every window state, give Wald intervals from the standard
errors.
"""

import math
from statistics import NormalDist

import numpy as np

from ._optimise import Optimised, levenberg_marquardt
from ._unknowns import NUISANCE, fitted_values, unknown_labels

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


def chi2_quantile(level: float) -> float:
    """The `level` quantile of chi^2 with one degree of freedom."""
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    return z * z


def trace_profiles(setup, law, z, best: Optimised, fit, guess, box):
    r"""Profile likelihoods of the fitted model parameters and law parameters, about the
    optimum `best` of the periodic fit `setup` (a `SteadySetup`, or a `HarmonicSetup`: whose
    `evaluations(law, z, template, free)` the re-optimisations run on) at the hard `law`
    (its fixed point or coefficients `z`).

    For each, the unknown is held at values stepping out from the optimum on either side
    and the others re-optimised (Levenberg-Marquardt, warm-started); the profiled
    $\Delta\chi^2 = (\mathrm{RSS} - \mathrm{RSS}_{min})/s^2$, $s^2 = \mathrm{RSS}_{min}/(N-p)$,
    is recorded until it passes the `PROFILE_LEVEL` quantile of $\chi^2_1$ or the search
    box ends. Returns ({name: {"value": (...), "dchi2": (...)}} in the field's units,
    sorted by value; revolutions integrated)."""
    problem = setup.problem
    x, r, jac = best.x, best.r, best.jac
    labels = unknown_labels(fit)
    p = len(labels)
    rss = float(r @ r)
    s2 = rss / max(r.size - p, 1)
    try:
        se = np.sqrt(np.maximum(np.diag(np.linalg.inv(jac.T @ jac)) * s2, 1e-12))
    except np.linalg.LinAlgError:
        se = np.full(p, 0.1)
    target = chi2_quantile(PROFILE_LEVEL)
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
                ev = setup.evaluations(law, zz, template, free)
                if free.size:
                    moved, r_i, _, _, _, _ = levenberg_marquardt(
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
            values.append(float(fitted_values(theta, guess, fit, problem, law)[i]))
        # Tuples, as a file gives them back (`rotorjax.load` reads JSON lists as tuples).
        out[name] = {
            "value": tuple(values),
            "dchi2": tuple(d for _, d in points),
            "bounded": (points[0][1] > target, points[-1][1] > target),
            "failed": (failed[-1.0], failed[1.0]),
        }
    return out, revolutions


def interval_from_profile(profile: dict, level: float) -> tuple[float, float]:
    """The `level` interval of a traced profile: where $\\Delta\\chi^2$ crosses the
    $\\chi^2_1$ quantile, interpolated linearly in $\\sqrt{\\Delta\\chi^2}$; an end the trace
    did not reach is unbounded (0 or -inf below, inf above), unless the trace stopped on
    failed re-optimisations: then its farthest point is extrapolated linearly in
    $\\sqrt{\\Delta\\chi^2}$."""
    values = np.asarray(profile["value"], dtype=np.float64)
    dchi2 = np.asarray(profile["dchi2"], dtype=np.float64)
    q = math.sqrt(chi2_quantile(level))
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
