r"""The equation-error estimate: a closed-form start for kc, mu and the nuisances.

Given the measured displacements, Eqs. (12)-(13) are linear in $k_c$ and $\mu k_c$, and
their weak form (integrated against smooth bumps, so no acceleration is differentiated
from the data) is a small linear least-squares problem. On a strongly chaotic record
this is what makes a multiple-shooting fit work: from a guess far off, runs of windows
settle in local minima, from the estimate the fit converges to the truth
(`benchmarks/identify.py` measures both). The estimate is biased when a contact episode
spans only a sample or two, so the annealing stages are kept; it is also biased low by
probe noise comparable to the penetrations (errors in the variables), so it is one start
among the global search's candidates, never trusted alone.
"""

import math

import numpy as np

from .._analysis._orbit import Orbit
from .._model._contact import AbstractContact, SmoothContact
from .._model._interface import AbstractModel
from ._unknowns import NUISANCE

# The equation-error estimate takes the nuisances from the bumps whose radius stays below
# (1 - FREE_MARGIN) delta (no contact, whatever the offset's error), when there are at
# least MIN_FREE_BUMPS of them.
FREE_MARGIN = 0.1
MIN_FREE_BUMPS = 8
# The record is interpolated this many times finer (a contact episode spans only a few
# samples), and the nuisances re-estimated in this many passes, each classifying the bumps
# with the last offset.
FACTOR = 8
PASSES = 3


def upsample(tau: np.ndarray, u: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray]:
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


class _WeakForm:
    r"""The weak form of Eqs. (12)-(13) over one record: a bump $\psi$ of `half_width`
    samples centred on every sample, the record interpolated `FACTOR` times finer, the
    rest of the rotor from `guess` (a model with the two-DOF rotor's parameters,
    `has_equation_error_estimate`)."""

    def __init__(self, orbit: Orbit, guess: AbstractModel, exponent: float):
        tau = np.asarray(orbit.tau)
        n = float(orbit.speed)
        # A sixteenth of a revolution (4 samples at 64 a revolution): narrower bumps at
        # finer sampling would amplify the probe noise through psi''.
        half_width = max(4, round(orbit.samples_per_revolution / 16))
        names = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "g", "kc", "mu")
        m, kxx, kyy, kxy, c, e, delta, g, kc, mu = (float(guess.parameter(f)) for f in names)
        self.kxx, self.kyy, self.kxy, self.g, self.n = kxx, kyy, kxy, g, n
        self.e, self.delta, self.kc, self.mu, self.exponent = e, delta, kc, mu, exponent
        self.t_fine, self.x_meas = upsample(tau, np.asarray(orbit.x), FACTOR)
        _, self.y_meas = upsample(tau, np.asarray(orbit.y), FACTOR)
        self.mn2, self.damping = m * n * n, c / (m * n)
        points = half_width * FACTOR
        s = np.arange(-points, points + 1) / points
        length = half_width * (tau[1] - tau[0])
        self.psi = (1 - s * s) ** 4
        self.dpsi = -8 * s * (1 - s * s) ** 3 / length
        self.ddpsi = (-8 * (1 - s * s) ** 3 + 48 * s * s * (1 - s * s) ** 2) / length**2
        h = (tau[1] - tau[0]) / FACTOR
        self.w = np.full(s.size, h)
        self.w[0] = self.w[-1] = h / 2
        centres = np.arange(points, self.t_fine.size - points, FACTOR)
        self.window = centres[:, None] + np.arange(-points, points + 1)[None, :]

    def weak(self, f):
        return np.sum(self.w * f, axis=-1)

    def equations(self, offset, rows):
        """Known parts and unknown columns of the x and y rows of the bumps `rows`."""
        weak, psi, mn2, n = self.weak, self.psi, self.mn2, self.n
        kxx, kyy, kxy, delta = self.kxx, self.kyy, self.kxy, self.delta
        x, y = self.x_meas - offset[0], self.y_meas - offset[1]
        r = np.hypot(x, y)
        phi = np.where(
            r > delta, np.maximum(r - delta, 0.0) ** self.exponent / np.where(r > 0, r, 1.0), 0.0
        )
        X, Y, T, P = (v[self.window][rows] for v in (x, y, self.t_fine, phi))
        lin = self.ddpsi - self.damping * self.dpsi
        zero = 0 * X
        known = np.concatenate(
            [
                weak(lin * X + psi * (kxx * X + kxy * Y) / mn2),
                weak(lin * Y + psi * ((kxy * X + kyy * Y) / mn2 + self.g / n**2)),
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

    def radius_max(self, offset):
        """The largest radius over each bump's support."""
        r = np.hypot(self.x_meas - offset[0], self.y_meas - offset[1])
        return r[self.window].max(axis=1)

    def forcing(self, phase, col):
        """The imbalance forcing's terms at a known phase."""
        return self.e * (math.cos(phase) * col["p"] + math.sin(phase) * col["q"])


def _nuisance_estimate(form: _WeakForm, fit, phase: float, offset: np.ndarray):
    """The nuisances from the bumps clear of the stator by `FREE_MARGIN` delta: there the
    equations are linear in them exactly, whatever kc and mu. Returns (phase, offset),
    the given ones where fewer than `MIN_FREE_BUMPS` bumps are clear."""
    for _ in range(PASSES):
        free = form.radius_max(offset) < (1 - FREE_MARGIN) * form.delta
        if free.sum() < MIN_FREE_BUMPS:
            break
        known, col = form.equations(offset, free)
        unknown = {}
        if "imbalance_phase" in fit:
            unknown["p"], unknown["q"] = col["p"], col["q"]
        else:
            known = known + form.forcing(phase, col)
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
    return phase, offset


def _contact_estimate(form: _WeakForm, wanted, phase: float, offset: np.ndarray) -> dict | None:
    """kc and mu (those `wanted`) from the bumps holding contact, the nuisances fixed; None
    when no bump holds contact or the estimate is not physical."""
    touching = form.radius_max(offset) > form.delta
    if not np.any(touching):
        return None
    known, col = form.equations(offset, touching)
    known = known + form.forcing(phase, col)
    mn2, kc, mu = form.mn2, form.kc, form.mu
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
        return None
    return {name: estimate[name] for name in wanted}


def equation_error_estimate(
    orbit: Orbit,
    guess: AbstractModel,
    fit: tuple[str, ...],
    *,
    exponent: float = 1.0,
    imbalance_phase: float = 0.0,
    probe_offset=(0.0, 0.0),
) -> dict:
    r"""Closed-form estimate of kc, mu (and the imbalance phase, the probe offset) from the
    equation error of Eqs. (12)-(13).

    Given the measured displacements, the equations of motion are linear in
    $a = k_c/(m n^2)$ and $b = \mu k_c/(m n^2)$ (Eqs. 8-9 with the hard law's $p$). The
    accelerations are not differentiated from the data: each equation is multiplied by a
    smooth bump $\psi$ of a sixteenth of a revolution (at least 4 samples; a test
    function vanishing with its derivative at its ends) and integrated, so that
    $\int\psi u'' = \int\psi'' u$ and $\int\psi u' = -\int\psi' u$ (the weak form). The
    integrals run on the record interpolated `FACTOR` times finer (a contact episode spans
    only a few samples). One bump per sample whose support holds contact gives two rows of
    a linear least-squares problem in $(a, b)$; the rest of the rotor is taken from
    `guess`, a model for which the estimate holds (`has_equation_error_estimate`: the
    two-DOF rotor). For a power law (`HertzContact`, known `exponent` $e$) the contact terms carry
    $(r-\delta)_+^e/r$ and the problem stays linear in $k_c$ (N/m$^e$) and $\mu k_c$;
    damping is neglected.

    With `"imbalance_phase"` fitted, the forcing $e\cos(\tau+\varphi)$,
    $e\sin(\tau+\varphi)$ is linear in $(e\cos\varphi, e\sin\varphi)$; with
    `"probe_offset"` fitted, the displacement is $u = u_{measured} - o$ and the support
    terms are linear in $o$. Both are estimated first, from the bumps that stay clear of
    the stator by `FREE_MARGIN` (there the equations hold no contact term at all, so no
    error in kc or in the radii reaches them; `PASSES` passes, each classifying the bumps
    with the last offset), and kept at their given values when fewer than
    `MIN_FREE_BUMPS` are clear (a full annular rub). kc and mu then come from the bumps
    holding contact with the nuisances fixed.

    **Noise.** The penetration $r - \delta$ is computed from the measured radii: probe
    noise of standard deviation $\sigma$ makes $E[(r + \epsilon - \delta)^+]$ exceed the true
    penetration when $\sigma$ is comparable to it (stiff contact, small penetrations), so
    $k_c$ comes out low (errors in the variables, worst on a near-full annular rub). The
    estimate is then only one start among the global search's candidates
    (`identify(search="global")`), never trusted alone.

    **Returns:** the estimates of the fitted ones among kc, mu, imbalance_phase (rad),
    probe_offset (m, a pair), or `{}` when the record holds no contact (and no nuisance is
    fitted), the estimate is not physical ($k_c, \mu \le 0$) or the model has none (not
    `has_equation_error_estimate`: an `FERotor`).
    """
    wanted = [name for name in ("kc", "mu") if name in fit]
    nuisance = [name for name in NUISANCE if name in fit]
    if not (wanted or nuisance) or not guess.has_equation_error_estimate:
        return {}
    form = _WeakForm(orbit, guess, exponent)
    phase, offset = float(imbalance_phase), np.array(probe_offset, dtype=np.float64)
    out = {}
    if nuisance:
        phase, offset = _nuisance_estimate(form, fit, phase, offset)
        if "imbalance_phase" in fit:
            out["imbalance_phase"] = phase
        if "probe_offset" in fit:
            out["probe_offset"] = tuple(float(o) for o in offset)
    if wanted:
        contact = _contact_estimate(form, wanted, phase, offset)
        if contact is None:
            return {}
        out.update(contact)
    return out


def contact_exponent(contact: AbstractContact) -> float:
    """The normal law's exponent (1 for the paper's linear law)."""
    law = contact.law if isinstance(contact, SmoothContact) else contact
    return float(getattr(law, "exponent", 1.0))
