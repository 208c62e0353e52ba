r"""The unknowns of an identification: which names may be fitted, their scaling, the
search box.

`identify` works on scaled unknowns $\theta$: log(value / start) for the model's parameters
it fits in log space (`Parameter.log`: those positive by their range) and every contact-law
parameter, (value - start) / scale for the others (`Parameter.scale`: the two-DOF rotor's
`kxy`, scale $\sqrt{k_{xx}k_{yy}}$, and `g`, 1 m/s$^2$), the imbalance phase's increment in
rad and the probe offset's in delta. What `fit=` may name is the model's: its `parameters`
marked `fit`, the law's and its `nuisances`. Their order is that of `unknown_labels`: the
fitted parameters and law parameters in `fit` order, then the phase and the two offset
components.
"""

import math
from collections.abc import Sequence

import jax.numpy as jnp
import numpy as np

from .._model._contact import AbstractContact, law_parameters, replace_law_parameters
from .._model._interface import AbstractModel

# The search box: log-space fields stay within this factor of their start, linear ones
# (kxy, g) within this many scales of it. A fit that ends on the box is not a success.
SEARCH_RANGE = 1e3
# Nuisance parameters `fit=` may name beside a model's parameters, where the model has
# them (`AbstractModel.nuisances`): the direction of the imbalance force at the keyphasor
# pulse (rad, one unknown) and the stator centre's position in the probes' frame (m, two
# unknowns).
NUISANCE = ("imbalance_phase", "probe_offset")
# The probe offset's search box (in delta): the stator centre within a clearance of the
# probes' zero. The imbalance phase is unbounded (reported wrapped to (-pi, pi]).
OFFSET_RANGE = 1.0


def fitted_fields(model: AbstractModel) -> tuple[str, ...]:
    """The model's parameters `identify` may fit (`Parameter.fit`), in the model's order."""
    return tuple(name for name, p in model.parameters.items() if p.fit)


def check_fit(fit, model: AbstractModel, contact: AbstractContact) -> tuple[str, ...]:
    """The fitted names, checked against what the model and the law have (a `ValueError`
    listing them) and their starts (> 0 where fitted in log space)."""
    if isinstance(fit, str):
        fit = tuple(s.strip() for s in fit.split(",") if s.strip())
    if not isinstance(fit, Sequence) or not all(isinstance(name, str) for name in fit):
        raise TypeError(
            f"identify: fit must be a sequence of names, e.g. ('kc', 'mu'), got {fit!r}"
        )
    fit = tuple(fit)
    law = law_parameters(contact)
    allowed = fitted_fields(model) + tuple(law) + model.nuisances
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
            kind = type(model.public).__name__
            what = (
                f"{kind} fields, the law's parameters or the nuisances"
                if model.nuisances
                else f"for an {kind} its fields or the law's parameters"
            )
            raise ValueError(f"identify: fit names {what} {allowed}; got {name!r}{hint}")
        if name in NUISANCE:
            continue
        start = float(law[name]) if name in law else float(model.parameter(name))
        if is_log(name, model) and not start > 0:
            raise ValueError(
                f"identify: the guess of {name} must be > 0 (it is fitted in log space), got "
                f"{start}"
            )
    if len(set(fit)) != len(fit):
        raise ValueError(f"identify: fit names a field twice: {fit}")
    return fit


def is_log(name: str, model: AbstractModel) -> bool:
    """Whether a fitted name is fitted in log space: a law parameter (all are), or a
    parameter of `model` whose `Parameter.log` says so."""
    if name.startswith("contact."):
        return True
    parameter = model.parameters.get(name)
    return parameter is not None and parameter.log


def role(name: str, model: AbstractModel) -> str:
    """The role (`Parameter.role`: `"contact_stiffness"`, `"friction"`, `"clearance"` or
    `""`) of a fitted name: its parameter's in `model`, `""` for a law parameter or a
    nuisance."""
    parameter = model.parameters.get(name)
    return "" if parameter is None else parameter.role


def contact_only(fit: tuple[str, ...], model: AbstractModel) -> bool:
    """Whether every fitted name acts only in contact, so that the rotor's motion clear of
    the stator holds none of them: a law parameter (`"contact.*"`) or a parameter of
    `model` that says so (`Parameter.contact_only`: any contact's stiffness or friction,
    `"kc"` or `"seal_1.kc"`)."""
    parameters = model.parameters
    return all(
        name.startswith("contact.") or (name in parameters and parameters[name].contact_only)
        for name in fit
    )


def fitted_value(model: AbstractModel, contact: AbstractContact, name: str) -> float:
    """The value of a fitted name: a parameter of `model` or a law parameter."""
    if name.startswith("contact."):
        return float(law_parameters(contact)[name])
    return float(model.parameter(name))


def build_contact(theta, contact: AbstractContact, fit: tuple[str, ...]) -> AbstractContact:
    """The law with its fitted parameters (`"contact.*"` names) from the scaled unknowns,
    log(value / value in `contact`); `contact` itself when none is fitted."""
    start = law_parameters(contact)
    rotor = [name for name in fit if name not in NUISANCE]  # the order of `unknown_labels`
    values = {
        name: start[name] * jnp.exp(theta[i]) for i, name in enumerate(rotor) if name in start
    }
    return replace_law_parameters(contact, values) if values else contact


def linear_scale(model: AbstractModel, name: str):
    """The scale of a parameter fitted linearly (`Parameter.scale`; traced where the model's
    values are)."""
    return model.parameters[name].scale


def unknown_labels(fit: tuple[str, ...]) -> tuple[str, ...]:
    """The scaled unknowns' names: the fitted parameters in `fit` order, then the phase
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


def build_params(theta, guess: AbstractModel, fit: tuple[str, ...]) -> AbstractModel:
    """The model from the scaled unknowns: log(value/guess), or (value-guess)/scale
    (traceable)."""
    values = {}
    for i, name in enumerate(name for name in fit if name not in NUISANCE):
        if name.startswith("contact."):
            continue  # `build_contact`
        g = guess.parameter(name)
        if is_log(name, guess):
            values[name] = g * jnp.exp(theta[i])
        else:
            values[name] = g + linear_scale(guess, name) * theta[i]
    return guess.with_parameters(values)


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
        out += list(np.asarray(offset) * float(guess.clearance))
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
        log = is_log(name, guess)
        half = box.get(name, math.log(SEARCH_RANGE) if log else SEARCH_RANGE)
        value = estimate.get(name)
        if log and name in guess.parameters and isinstance(value, (int, float)):
            start = float(guess.parameter(name))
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
            delta = float(guess.clearance)
            theta.append((values.get("probe_offset", offset0)[k] - offset0[k]) / delta)
        elif name in values:
            g = float(guess.parameter(name))
            theta.append(
                math.log(values[name] / g)
                if is_log(name, guess)
                else (values[name] - g) / float(linear_scale(guess, name))
            )
        else:
            theta.append(0.0)
    return np.array(theta)
