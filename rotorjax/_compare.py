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

$k_c$ has different units under different laws (N/m$^e$), so each law starts from its
own equation-error estimate (`_identify._equation_error_estimate`, linear in $k_c$ and
$\mu k_c$ for a known exponent), never from the guess's kc; where the record gives no
estimate, from the guess's kc carried to the law by matching the force at a penetration
of 0.1 delta.
"""

import dataclasses
import math
from collections.abc import Mapping, Sequence

import jax.numpy as jnp

from ._contact import AbstractHardLaw, HardContact, HertzContact, SmoothContact, law_parameters
from ._identify import Fit, identify
from ._orbit import Orbit
from ._params import RotorParams

# The penetration (in delta) at which a fallback start matches the guess's linear force.
MATCH_PENETRATION = 0.1


class ContactLawComparison:
    """The result of `compare_contact_laws`: one `Fit` per law, ranked by BIC.

    **Attributes:**

    - `fits`: dict name -> `Fit`.
    - `ranking`: the law names, best (lowest BIC) first; failed fits last.
    - `best`: the best-ranked law's name.
    - `success`: whether the best-ranked law's fit is a success (failed fits rank last, so
      False means no law fitted); `reason`: each law's outcome; `check()` raises
      `RuntimeError` with it when not a success.

    `print(comparison)` shows the table; `to_dict()` gives it as plain Python values:
    per law the fitted values and standard errors, rms misfit (delta), log-likelihood,
    AIC, BIC, success and reason.
    """

    def __init__(self, fits: Mapping[str, Fit]):
        self.fits = dict(fits)

        def key(name):
            fit = self.fits[name]
            bic = fit.bic if math.isfinite(fit.bic) else math.inf
            return (not bool(fit.success), bic)

        self.ranking = sorted(self.fits, key=key)
        self.best = self.ranking[0]
        self.success = bool(self.fits[self.best].success)
        self.reason = "; ".join(
            f"{name}: {'success' if bool(fit.success) else fit.reason}" for name, fit in self.fits.items()
        )

    def check(self) -> "ContactLawComparison":
        """Raise `RuntimeError` with the reason when no law fitted; else self."""
        if not self.success:
            raise RuntimeError(f"compare_contact_laws: no law fitted the record: {self.reason}")
        return self

    def to_dict(self) -> dict:
        laws = {}
        for name in self.ranking:
            fit = self.fits[name]
            laws[name] = {
                "values": {f: fit.value(f) for f in fit.fit},
                "stderr": {f: float(fit.stderr[f]) for f in fit.fit},
                "rms": float(fit.rms),
                "log_likelihood": float(fit.log_likelihood),
                "aic": float(fit.aic),
                "bic": float(fit.bic),
                "success": bool(fit.success),
                "reason": fit.reason,
            }
        return {"best": self.best, "ranking": list(self.ranking), "success": self.success,
                "laws": laws}  # fmt: skip

    def __str__(self) -> str:
        best_bic = self.fits[self.best].bic
        lines = [f"{'law':<14}{'rms/delta':>11}{'log L':>14}{'AIC':>14}{'BIC':>14}{'dBIC':>10}  fitted"]
        for name in self.ranking:
            fit = self.fits[name]
            values = ", ".join(
                f"{f} = {fit.value(f):.5g} +/- {float(fit.stderr[f]):.2g}" for f in fit.fit
            )
            flag = "" if bool(fit.success) else "  NOT a success"
            lines.append(
                f"{name:<14}{fit.rms:>11.3g}{fit.log_likelihood:>14.6g}{fit.aic:>14.6g}"
                f"{fit.bic:>14.6g}{fit.bic - best_bic:>10.3g}  {values}{flag}"
            )
        lines.append(f"best: {self.best}")
        return "\n".join(lines)

    __repr__ = __str__


def _start(guess: RotorParams, law: AbstractHardLaw) -> RotorParams:
    """The guess with kc carried to the law's units (the fallback start)."""
    exponent = float(getattr(law, "exponent", 1.0))
    penetration = MATCH_PENETRATION * float(guess.delta)
    return dataclasses.replace(guess, kc=guess.kc * jnp.asarray(penetration ** (1.0 - exponent)))


def compare_contact_laws(
    orbit: Orbit,
    guess: RotorParams,
    laws: Mapping[str, AbstractHardLaw] | None = None,
    fit: Sequence[str] | str = ("kc", "mu"),
    *,
    width: float | None = 0.002,
    **identify_kwargs,
) -> ContactLawComparison:
    r"""Fit each contact law to one record and rank them (module docstring).

    **Arguments:**

    - `orbit`, `guess`: as `identify` (the guess's kc is the linear law's, N/m; it is used
      only where a law's equation-error estimate fails).
    - `laws`: dict name -> hard law, default
      `{"linear": HardContact(), "hertz": HertzContact()}`.
    - `fit`: as `identify`, the same for every law, except that a `"contact.*"` name is
      fitted only in the laws that have the parameter (e.g. `"contact.alpha"` in the
      damped ones, from the law's `alpha`); the others are fitted without it and carry
      one free parameter fewer.
    - `width`: the final stage's smoothing width (`SmoothContact(width, law)`), or None to
      end on the hard law itself.
    - `identify_kwargs`: passed to `identify` (`anneal`, `window_revolutions`, ...).

    **Returns:** a `ContactLawComparison`.
    """
    if laws is None:
        laws = {"linear": HardContact(), "hertz": HertzContact()}
    if not isinstance(laws, Mapping) or not laws:
        raise TypeError(f"compare_contact_laws: laws must be a non-empty dict name -> law, got {laws!r}")
    for name, law in laws.items():
        if not isinstance(law, AbstractHardLaw):
            raise TypeError(
                f"compare_contact_laws: laws[{name!r}] must be a hard law (HardContact(...), "
                f"HertzContact(...)), got {law!r}"
            )
    if width is not None and not (isinstance(width, (int, float)) and 0 < width < 1):
        raise ValueError(f"compare_contact_laws: width must be in (0, 1) or None, got {width!r}")
    if "start" in identify_kwargs:
        raise TypeError("compare_contact_laws: every law starts from its own equation-error estimate")
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(",") if s.strip())
    fits = {}
    for name, law in laws.items():
        contact = law if width is None else SmoothContact(width, law)
        own = law_parameters(law)
        names = tuple(f for f in fit if not f.startswith("contact.") or f in own)
        fits[name] = identify(
            orbit, _start(guess, law), names, contact=contact, start="equation_error",
            **{"progress": False, **identify_kwargs},
        )  # fmt: skip
    return ContactLawComparison(fits)
