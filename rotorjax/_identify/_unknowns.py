r"""The unknowns of an identification: which names may be fitted, their scaling, the
search box.

`identify` works on scaled unknowns $\theta$: log(value / start) for the fields that are
positive by the model's bounds (and every contact-law parameter), (value - start) / scale
for `kxy` (scale $\sqrt{k_{xx}k_{yy}}$) and `g` (1 m/s$^2$), the imbalance phase's
increment in rad and the probe offset's in delta. Their order is that of `unknown_labels`: the
fitted RotorParams fields and law parameters in `fit` order, then the phase and the two
offset components.
"""

import dataclasses
import math
from collections.abc import Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._model._contact import AbstractContact, law_parameters, replace_law_parameters
from .._model._params import RotorParams

# Fields identified in log space (positive by the model's bounds); kxy can take any sign.
_LOG_FIELDS = ("m", "kxx", "kyy", "c", "e", "delta", "mu", "kc")
_LINEAR_FIELDS = ("kxy", "g")
# The search box: log-space fields stay within this factor of their start, kxy and g within
# this many scales (sqrt(kxx kyy), 1 m/s^2) of it. A fit that ends on the box is not a success.
SEARCH_RANGE = 1e3
# The fields `fit=` may name of a model other than RotorParams (an FERotor): the contact's.
MODEL_FIELDS = ("kc", "mu", "delta")
# Nuisance parameters `fit=` may name beside RotorParams fields: the direction of the
# imbalance force at the keyphasor pulse (rad, one unknown) and the stator centre's
# position in the probes' frame (m, two unknowns).
NUISANCE = ("imbalance_phase", "probe_offset")
# The probe offset's search box (in delta): the stator centre within a clearance of the
# probes' zero. The imbalance phase is unbounded (reported wrapped to (-pi, pi]).
OFFSET_RANGE = 1.0


def check_fit(fit, guess: RotorParams, contact: AbstractContact) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(",") if s.strip())
    if not isinstance(fit, Sequence) or not all(isinstance(name, str) for name in fit):
        raise TypeError(
            f"identify: fit must be a sequence of names, e.g. ('kc', 'mu'), got {fit!r}"
        )
    fit = tuple(fit)
    law = law_parameters(contact)
    allowed = _LOG_FIELDS + _LINEAR_FIELDS + tuple(law) + NUISANCE
    if not isinstance(guess, RotorParams):
        # A model (an FERotor): its contact fields and the law's; no nuisance.
        allowed = MODEL_FIELDS + tuple(law)
    if not fit:
        raise ValueError(f"identify: fit must name at least one of {allowed}, got {fit!r}")
    for name in fit:
        if name not in allowed:
            hint = (
                " (a contact law's parameter is fitted from its value in `contact`: give "
                "e.g. contact=HardContact(alpha=0.1) to fit contact.alpha)"
                if name.startswith("contact.")
                else ""
            )
            what = (
                "RotorParams fields, the law's parameters or the nuisances"
                if isinstance(guess, RotorParams)
                else f"for an {type(guess).__name__} its fields or the law's parameters"
            )
            raise ValueError(f"identify: fit names {what} {allowed}; got {name!r}{hint}")
        if name in NUISANCE:
            continue
        start = float(law[name]) if name in law else float(getattr(guess, name))
        if is_log(name) and not start > 0:
            raise ValueError(
                f"identify: the guess of {name} must be > 0 (it is fitted in log space), got "
                f"{start}"
            )
    if len(set(fit)) != len(fit):
        raise ValueError(f"identify: fit names a field twice: {fit}")
    return fit


def is_log(name: str) -> bool:
    """Whether a fitted name is fitted in log space (the contact law's all are)."""
    return name in _LOG_FIELDS or name.startswith("contact.")


def fitted_value(params: RotorParams, contact: AbstractContact, name: str) -> float:
    """The value of a fitted name: a `RotorParams` field or a law parameter."""
    if name.startswith("contact."):
        return float(law_parameters(contact)[name])
    return float(getattr(params, name))


def build_contact(theta, contact: AbstractContact, fit: tuple[str, ...]) -> AbstractContact:
    """The law with its fitted parameters (`"contact.*"` names) from the scaled unknowns,
    log(value / value in `contact`); `contact` itself when none is fitted."""
    start = law_parameters(contact)
    rotor = [name for name in fit if name not in NUISANCE]  # the order of `unknown_labels`
    values = {
        name: start[name] * jnp.exp(theta[i]) for i, name in enumerate(rotor) if name in start
    }
    return replace_law_parameters(contact, values) if values else contact


def linear_scale(guess: RotorParams, name: str) -> float:
    if name == "kxy":
        return float(jnp.sqrt(guess.kxx * guess.kyy))
    return 1.0  # g in m/s^2


def unknown_labels(fit: tuple[str, ...]) -> tuple[str, ...]:
    """The scaled unknowns' names: the RotorParams fields in `fit` order, then the phase
    and the two offset components (`Fit.labels`)."""
    labels = [name for name in fit if name not in NUISANCE]
    if "imbalance_phase" in fit:
        labels.append("imbalance_phase")
    if "probe_offset" in fit:
        labels += ["probe_offset_x", "probe_offset_y"]
    return tuple(labels)


def nuisance_values(theta, fit, phase0, offset0):
    """(phase in rad, offset in delta) from the scaled unknowns: phase0 + theta and
    offset0 + theta (offset0 in delta), or the given values where not fitted."""
    labels = unknown_labels(fit)
    phase = phase0
    if "imbalance_phase" in fit:
        phase = phase0 + theta[labels.index("imbalance_phase")]
    offset = jnp.asarray(offset0)
    if "probe_offset" in fit:
        i = labels.index("probe_offset_x")
        offset = offset + theta[i : i + 2]
    return phase, offset


def build_params(theta, guess: RotorParams, fit: tuple[str, ...]) -> RotorParams:
    """Parameters from the scaled unknowns: log(value/guess), or (value-guess)/scale."""
    values = {}
    for i, name in enumerate(name for name in fit if name not in NUISANCE):
        if name.startswith("contact."):
            continue  # `build_contact`
        g = getattr(guess, name)
        if name in _LOG_FIELDS:
            values[name] = g * jnp.exp(theta[i])
        else:
            values[name] = g + linear_scale(guess, name) * theta[i]
    if isinstance(guess, RotorParams):
        return dataclasses.replace(guess, **values)
    # A model (an FERotor): its fitted fields are leaves, replaced as such.
    names = tuple(values)
    return eqx.tree_at(lambda p: [getattr(p, n) for n in names], guess, [values[n] for n in names])


def fitted_values(theta, guess, fit, problem, contact) -> np.ndarray:
    """The fitted unknowns in their units (the order of `unknown_labels`): field values, the
    phase (rad), the offset (m)."""
    theta = jnp.asarray(theta)
    params = build_params(theta, guess, fit)
    contact = build_contact(theta, contact, fit)
    phase, offset = nuisance_values(theta, fit, problem.phase0, problem.offset0)
    out = [fitted_value(params, contact, name) for name in fit if name not in NUISANCE]
    if "imbalance_phase" in fit:
        out.append(float(phase))
    if "probe_offset" in fit:
        out += list(np.asarray(offset) * float(guess.delta))
    return np.array(out)


def search_box(fit, guess, estimate=None) -> np.ndarray:
    """Half-width of the search box of each scaled unknown (`SEARCH_RANGE`; the phase
    unbounded, the offset `OFFSET_RANGE`). A field with an equation-error `estimate`
    (a dict) has its box widened to reach `SEARCH_RANGE` beyond the estimate too, so that
    a guess of the wrong magnitude (a linear law's kc for a Hertzian fit) does not box
    the fit out of the values the record itself points to."""
    box = {"imbalance_phase": math.inf, "probe_offset_x": OFFSET_RANGE}
    box["probe_offset_y"] = OFFSET_RANGE
    estimate = estimate or {}
    out = []
    for name in unknown_labels(fit):
        half = box.get(name, math.log(SEARCH_RANGE) if is_log(name) else SEARCH_RANGE)
        value = estimate.get(name)
        if is_log(name) and name in _LOG_FIELDS and isinstance(value, (int, float)):
            start = float(getattr(guess, name))
            if value > 0 and start > 0:
                half += abs(math.log(value / start))
        out.append(half)
    return np.array(out)


def project(x, box):
    """x with its first len(box) entries (the scaled fitted fields) clipped to the box."""
    x = np.array(x, dtype=np.float64)
    x[: box.size] = np.clip(x[: box.size], -box, box)
    return x


def scaled(values: dict, fit, guess, phase0, offset0) -> np.ndarray:
    """Scaled unknowns of given values (missing ones at the start)."""
    theta = []
    for name in unknown_labels(fit):
        if name == "imbalance_phase":
            theta.append(values.get(name, phase0) - phase0)
        elif name.startswith("probe_offset"):
            k = 0 if name.endswith("x") else 1
            theta.append((values.get("probe_offset", offset0)[k] - offset0[k]) / float(guess.delta))
        elif name in values:
            g = float(getattr(guess, name))
            theta.append(
                math.log(values[name] / g)
                if name in _LOG_FIELDS
                else (values[name] - g) / linear_scale(guess, name)
            )
        else:
            theta.append(0.0)
    return np.array(theta)
