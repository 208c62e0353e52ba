r"""Which interface law does a record support? Fit several contact laws, rank them.

The paper (section 4) asks for "a refinement of the rotor-stator interface model ... (e.g.,
linear versus Hertzian models, impact phenomena, and dry versus viscous friction)".
`compare_contact_laws` fits each candidate law to one record with `identify` and ranks
them by the Bayesian information criterion (BIC; `Fit`'s docstring gives the Gaussian
noise model and the count of free parameters, window states included). Laws fitted with
the same `fit` names and windows have the same number of free parameters except their
own (`"contact.*"` names), so for them the ranking is that of the misfit; a law with an
extra fitted parameter must lower the misfit by more than $\frac12\ln N$ per parameter in
log-likelihood to rank above one without it.

$k_c$ has different units under different laws (N/m$^e$), so no law's search depends on
the guess's magnitude. Each law is fitted twice over:

1. from its own start: its equation-error estimate (`_estimate.equation_error_estimate`,
   linear in $k_c$ and $\mu k_c$ for a known exponent) and, with a periodic record, the
   global start around it; where the record gives no estimate, the guess's kc carried to
   the law by matching the force at a penetration of 0.1 delta;
2. from the orbit each other law fitted: $k_c$ chosen so that the law's force equals the
   other law's at the rms penetration of that law's fitted orbit, $\mu$ the other's;

and keeps the better of its fits (the lower misfit). So a law cannot lose the comparison
to a local minimum that another law's fit shows a way out of.

Every law is fitted by the same method (`identify`'s `method`; `"auto"` picks
steady-state fitting for a periodic record and multiple shooting otherwise, for all laws
alike), so that their information criteria count the same unknowns.

A law whose fit is inconsistent with the noise (`Fit.misfit_ratio` above
`Fit.misfit_threshold`) or failed is marked and never `best`: when no law is consistent,
`best` is None and the reason says so.
"""

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .._analysis._orbit import Orbit
from .._model._contact import (
    AbstractHardLaw,
    HardContact,
    HertzContact,
    SmoothContact,
    law_parameters,
)
from .._model._fe._rotor import FERotor
from .._model._interface import CONTACT_STIFFNESS, AbstractModel
from .._model._params import RotorParams
from .._model._rigid import as_model
from .._results import AbstractResult
from ._api import identify
from ._fit import Fit
from ._steady import record_period
from ._verdict import noise_level

# The penetration (in delta) at which a fallback start matches the guess's linear force.
MATCH_PENETRATION = 0.1


class ContactLawComparison(AbstractResult):
    """The result of `compare_contact_laws`: one `Fit` per law, ranked by BIC.

    **Attributes:**

    - `fits`: dict name -> `Fit`.
    - `ranking`: the law names, consistent fits first, each group by BIC (lowest first).
    - `consistent`: dict name -> whether the law's fit has a misfit consistent with the
      noise (`Fit.misfit_ratio` <= `Fit.misfit_threshold`).
    - `best`: the best-ranked consistent law's name, or None when no law is consistent.
    - `success`: whether there is a `best`; `reason`: each law's outcome (and why there is
      no best); `check()` raises `RuntimeError` with it when not a success.

    `print(comparison)` shows the table; `to_dict()` gives it as plain Python values:
    per law the fitted values and standard errors, rms misfit (delta), misfit ratio and
    threshold, log-likelihood, AIC, BIC, consistent, success and reason.
    """

    fits: dict
    consistent: dict
    ranking: list
    best: str | None
    success: bool
    reason: str

    failure = "no law fitted the record"

    def __init__(self, fits: Mapping[str, Fit]):
        self.fits = dict(fits)
        self.consistent = {name: _consistent(fit) for name, fit in self.fits.items()}

        def key(name):
            bic = self.fits[name].bic
            return (not self.consistent[name], bic if math.isfinite(bic) else math.inf)

        self.ranking = sorted(self.fits, key=key)
        self.best = self.ranking[0] if self.consistent[self.ranking[0]] else None
        self.success = self.best is not None
        outcomes = [
            f"{name}: {'success' if bool(fit.success) else fit.reason}"
            for name, fit in self.fits.items()
        ]
        if self.best is None:
            outcomes.insert(
                0,
                "no law fits the record to within its noise (every misfit ratio above its "
                "threshold, or every fit failed): the record holds something none of these "
                "laws describes, or a fixed parameter is wrong",
            )
        self.reason = "; ".join(outcomes)

    def to_dict(self) -> dict:
        laws = {}
        for name in self.ranking:
            fit = self.fits[name]
            laws[name] = {
                "values": {f: fit.value(f) for f in fit.fit},
                "stderr": {f: float(fit.stderr[f]) for f in fit.fit},
                "rms": float(fit.rms),
                "misfit_ratio": float(fit.misfit_ratio),
                "misfit_threshold": float(fit.misfit_threshold),
                "log_likelihood": float(fit.log_likelihood),
                "aic": float(fit.aic),
                "bic": float(fit.bic),
                "consistent": self.consistent[name],
                "success": bool(fit.success),
                "reason": fit.reason,
            }
        return {
            "best": self.best,
            "ranking": list(self.ranking),
            "success": self.success,
            "reason": self.reason,
            "laws": laws,
        }

    def __str__(self) -> str:
        finite = [self.fits[n].bic for n in self.ranking if math.isfinite(self.fits[n].bic)]
        best_bic = self.fits[self.best].bic if self.best is not None else min(finite, default=0.0)
        lines = [
            f"{'law':<14}{'rms/delta':>11}{'ratio':>8}{'log L':>14}{'AIC':>14}{'BIC':>14}"
            f"{'dBIC':>10}  fitted"
        ]
        for name in self.ranking:
            fit = self.fits[name]
            values = ", ".join(
                f"{f} = {fit.value(f):.5g} +/- {float(fit.stderr[f]):.2g}" for f in fit.fit
            )
            flag = "" if self.consistent[name] else "  INCONSISTENT with the noise"
            flag += "" if bool(fit.success) or not self.consistent[name] else "  NOT a success"
            lines.append(
                f"{name:<14}{fit.rms:>11.3g}{fit.misfit_ratio:>8.3g}{fit.log_likelihood:>14.6g}"
                f"{fit.aic:>14.6g}{fit.bic:>14.6g}{fit.bic - best_bic:>10.3g}  {values}{flag}"
            )
        lines.append(f"best: {self.best}" if self.best else f"best: None ({self.reason})")
        return "\n".join(lines)

    __repr__ = __str__


def _consistent(fit: Fit) -> bool:
    """A fit whose misfit is within its threshold (a failed solve's is infinite)."""
    ratio, threshold = float(fit.misfit_ratio), float(fit.misfit_threshold)
    return math.isfinite(ratio) and ratio <= threshold


def _stiffnesses(model: AbstractModel) -> tuple[str, ...]:
    """The model's contact stiffnesses (`Parameter.role`): `"kc"`, or every rub's."""
    return tuple(name for name, p in model.parameters.items() if p.role == CONTACT_STIFFNESS)


def _start(guess: AbstractModel, law: AbstractHardLaw) -> AbstractModel:
    """The guess with every contact stiffness carried to the law's units (the fallback
    start)."""
    exponent = float(getattr(law, "exponent", 1.0))
    penetration = MATCH_PENETRATION * float(guess.clearance)
    return guess.with_parameters(
        {
            name: guess.parameter(name) * penetration ** (1.0 - exponent)
            for name in _stiffnesses(guess)
        }
    )


def _matched(other: Fit, other_law: AbstractHardLaw, law: AbstractHardLaw, guess):
    """A start for `law` from another law's fit: every contact stiffness (`"kc"`, each
    rub's) giving the same force at the rms penetration of that fit's orbit (or 0.1 delta
    without contact), mu and the other
    fitted fields as that fit found them. For a model fitted at another node than its rub
    node (`observes_rub`) the fitted orbit is not the rub node's: 0.1 delta then."""
    fitted = as_model(other.params)
    delta = float(fitted.clearance)
    model = np.asarray(other.model) - np.asarray(other.probe_offset)
    model = model - np.asarray(fitted.stator_centre, dtype=np.float64)
    depth = np.hypot(model[:, 0], model[:, 1]) - delta if fitted.observes_rub else np.zeros(0)
    depth = depth[np.isfinite(depth) & (depth > 0)]
    d = float(np.sqrt(np.mean(depth**2))) if depth.size else MATCH_PENETRATION * delta
    e_other = float(getattr(other_law, "exponent", 1.0))
    e_law = float(getattr(law, "exponent", 1.0))
    stiffnesses = _stiffnesses(fitted)
    kc = {name: float(fitted.parameter(name)) * d ** (e_other - e_law) for name in stiffnesses}
    values = {f: fitted.parameter(f) for f in other.fit if f in fitted.parameters and f not in kc}
    return guess.with_parameters({**values, **kc})


def _loss(fit: Fit) -> float:
    """The data misfit of a fit (inf where it failed), for choosing between starts."""
    rms = float(fit.rms)
    return rms if math.isfinite(rms) else math.inf


def compare_contact_laws(
    orbit: Orbit,
    guess: RotorParams | FERotor,
    laws: Mapping[str, AbstractHardLaw] | None = None,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    width: float | None = 0.002,
    **identify_kwargs,
) -> ContactLawComparison:
    r"""Fit each contact law to one record and rank them (module docstring).

    **Arguments:**

    - `orbit`, `guess`: as `identify` (the guess's kc is the linear law's, N/m; it is used
      only where a law's equation-error estimate fails, and always for an `FERotor`, which
      has none). An `FERotor`'s record taken at another node than the rub node is fitted
      with `node=` in `identify_kwargs`.
    - `laws`: dict name -> hard law, default
      `{"linear": HardContact(), "hertz": HertzContact()}`.
    - `fit`: as `identify`, the same for every law, except that a `"contact.*"` name is
      fitted only in the laws that have the parameter (e.g. `"contact.alpha"` in the
      damped ones, from the law's `alpha`); the others are fitted without it and carry
      one free parameter fewer.
    - `width`: the final smoothing width of a multiple-shooting fit
      (`SmoothContact(width, law)`), or None to end on the hard law itself (steady-state
      fits integrate the hard law whatever the width).
    - `identify_kwargs`: passed to `identify` (`method`, `anneal`, `window_revolutions`,
      ...); `search` is chosen here.

    **Returns:** a `ContactLawComparison`.
    """
    if laws is None:
        laws = {"linear": HardContact(), "hertz": HertzContact()}
    if not isinstance(laws, Mapping) or not laws:
        raise TypeError(
            f"compare_contact_laws: laws must be a non-empty dict name -> law, got {laws!r}"
        )
    for name, law in laws.items():
        if not isinstance(law, AbstractHardLaw):
            raise TypeError(
                f"compare_contact_laws: laws[{name!r}] must be a hard law (HardContact(...), "
                f"HertzContact(...)), got {law!r}"
            )
    if width is not None and not (isinstance(width, (int, float)) and 0 < width < 1):
        raise ValueError(f"compare_contact_laws: width must be in (0, 1) or None, got {width!r}")
    if "search" in identify_kwargs or "start" in identify_kwargs:
        raise TypeError(
            "compare_contact_laws: every law starts from its own estimate and from the "
            "other laws' fitted orbits; search (start) is not an argument here"
        )
    model = as_model(guess, "compare_contact_laws", "guess")
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(",") if s.strip())
    kwargs = {"progress": False, **identify_kwargs}
    method = kwargs.pop("method", "auto")
    if method == "auto" and isinstance(orbit, Orbit):
        delta = float(model.clearance)
        method = (
            "periodic" if record_period(orbit, delta, noise_level(orbit, delta)) else "shooting"
        )
    # The steady-state search is cheap enough to start each law globally around its
    # estimate; multiple shooting starts from the estimate alone.
    own_search = "global" if method == "periodic" else "equation_error"
    setups = {}
    for name, law in laws.items():
        contact = law if width is None else SmoothContact(width, law)
        own = law_parameters(law)
        names = tuple(f for f in fit if not f.startswith("contact.") or f in own)
        setups[name] = (law, contact, names)
    fits = {
        name: identify(
            orbit,
            _start(model, law),
            names,
            contact=contact,
            search=own_search,
            method=method,
            **kwargs,
        )
        for name, (law, contact, names) in setups.items()
    }
    first = dict(fits)
    for name, (law, contact, names) in setups.items():
        for other, (other_law, _, _) in setups.items():
            if other == name or not math.isfinite(_loss(first[other])):
                continue
            start = _matched(first[other], other_law, law, model)
            candidate = identify(
                orbit, start, names, contact=contact, search="guess", method=method, **kwargs
            )
            if _loss(candidate) < _loss(fits[name]):
                fits[name] = candidate
    return ContactLawComparison(fits)
