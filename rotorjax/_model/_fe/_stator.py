r"""The stator of an `FERotor`'s rub: its centre offset and an optional flexible stator.

The clearance circle is centred at the stator's centre $o + u_s$: the offset $o = (o_x, o_y)$
(m, `stator_offset`) of its rest position from the origin of the rotor's coordinates, plus
the stator's own displacement $u_s = (u_{sx}, u_{sy})$ where it is flexible. The contact law
(`rotorjax._model._contact`) acts on the relative displacement and velocity at the rub node,

$$w = u_{rub} - u_s - o, \qquad \dot w = \dot u_{rub} - \dot u_s,$$

its force $f_c(w, \dot w)$ acting on the rotor's rub node and $-f_c$ on the stator.

A **flexible stator** (`stator_mass` given) is a mass $m_s$ (kg) on springs $k_{sx}, k_{sy}$
(N/m) and dampers $c_{sx}, c_{sy}$ (N s/m) to the ground, along $x$ and $y$:

$$m_s \ddot u_{sx} + c_{sx} \dot u_{sx} + k_{sx} u_{sx} = -f_{cx}, \qquad
  m_s \ddot u_{sy} + c_{sy} \dot u_{sy} + k_{sy} u_{sy} = -f_{cy},$$

without gravity (its weight is carried by its supports: $u_s$ is measured from its rest
position). In $\tau = n t$ (primes $d/d\tau$):
$u_s'' = [(-f_c - k_s u_s)/n^2 - c_s u_s'/n] / m_s$. Its four states
$(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ follow the rotor's $(q, q')$ (or a reduced model's
$(\eta, \eta')$) at the end of the integrated state; they are physical, never reduced.
"""

import jax.numpy as jnp
import numpy as np

from ..._custom_types import Scalar
from .._params import ParameterError, concrete_value

STATOR_FIELDS = ("stator_mass", "stator_kx", "stator_ky", "stator_cx", "stator_cy")
"""The flexible stator's scalar fields of an `FERotor` (None for a rigid stator)."""


def as_real(name: str, value, what: str = "a real number"):
    """`value` as a float64 array, or a `ParameterError` naming `name` (`what` it must be)
    for None, a string, a complex value or anything else that is not real numbers."""
    complex_array = hasattr(value, "dtype") and jnp.issubdtype(value.dtype, jnp.complexfloating)
    if value is None or isinstance(value, (str, bytes, complex)) or complex_array:
        raise ParameterError(name, f"FERotor: {name} must be {what}, got {value!r}")
    try:
        return jnp.asarray(value, dtype=jnp.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, f"FERotor: {name} must be {what}, got {value!r}") from None


def check_offset(value):
    """`stator_offset` as a finite float64 array of shape (2,), or a `ParameterError`."""
    a = as_real("stator_offset", value, "(o_x, o_y), two real numbers (m)")
    if a.shape != (2,):
        raise ParameterError(
            "stator_offset",
            f"FERotor: stator_offset must be (o_x, o_y) in m, shape (2,), got shape {a.shape}",
        )
    v = concrete_value(a)
    if v is not None and not np.all(np.isfinite(v)):
        raise ParameterError("stator_offset", f"FERotor: stator_offset must be finite, got {v}")
    return a


def check_scalar(name: str, value, strict: bool) -> Scalar:
    """`value` as a float64 scalar, finite and > 0 (`strict`) or >= 0 where concrete, or a
    `ParameterError` naming `name`."""
    a = as_real(name, value, f"a real number {'> 0' if strict else '>= 0'}")
    if a.ndim != 0:
        raise ParameterError(name, f"FERotor: {name} must be one number, got shape {a.shape}")
    v = concrete_value(a)
    bound = "> 0" if strict else ">= 0"
    if v is not None and not (np.isfinite(v) and (v > 0 if strict else v >= 0)):
        raise ParameterError(name, f"FERotor: {name} must be finite and {bound}, got {float(v)}")
    return a


def check_stator(mass, kx, ky, cx, cy) -> dict:
    """The flexible stator's fields (`STATOR_FIELDS`), checked: all None for a rigid stator
    (`mass` None, and none of the others given), else `mass`, `kx`, `ky` > 0 and `cx`,
    `cy` >= 0 (None: 0)."""
    given = dict(stator_kx=kx, stator_ky=ky, stator_cx=cx, stator_cy=cy)
    if mass is None:
        extra = [name for name, value in given.items() if value is not None]
        if extra:
            raise ParameterError(
                "stator_mass",
                f"FERotor: stator_mass (kg, > 0) must be given for a flexible stator; got "
                f"{', '.join(extra)} without it (a rigid stator takes none of them)",
            )
        return dict.fromkeys(STATOR_FIELDS)
    for name in ("stator_kx", "stator_ky"):
        if given[name] is None:
            raise ParameterError(
                name, f"FERotor: a flexible stator needs {name} (N/m, > 0), got None"
            )
    out = {"stator_mass": check_scalar("stator_mass", mass, strict=True)}
    for name in ("stator_kx", "stator_ky"):
        out[name] = check_scalar(name, given[name], strict=True)
    for name in ("stator_cx", "stator_cy"):
        out[name] = check_scalar(name, 0.0 if given[name] is None else given[name], strict=False)
    return out


def stator_rates(rotor, stator, force, speed):
    r"""$d/d\tau$ of the stator's $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ (`stator`, 4) under
    the contact force `force` $= (f_{cx}, f_{cy})$ (N) on the rotor, at speed `speed`
    (rad/s): $u_s'' = [(-f_c - k_s u_s)/n^2 - c_s u_s'/n] / m_s$ (module docstring)."""
    sx, vx, sy, vy = stator[0], stator[1], stator[2], stator[3]
    n, m = speed, rotor.stator_mass
    ax = ((-force[0] - rotor.stator_kx * sx) / n**2 - rotor.stator_cx * vx / n) / m
    ay = ((-force[1] - rotor.stator_ky * sy) / n**2 - rotor.stator_cy * vy / n) / m
    return jnp.stack([vx, ax, vy, ay])


def stator_compliance(rotor):
    r"""The stator's static compliance $\mathrm{diag}(1/k_{sx}, 1/k_{sy})$ (m/N), zero for a
    rigid stator: the static balance $k_s u_s = -f_c$ adds it to the rub node's compliance
    in `condensed_equilibrium_solve`."""
    if rotor.stator_mass is None:
        return jnp.zeros((2, 2))
    return jnp.diag(jnp.stack([1.0 / rotor.stator_kx, 1.0 / rotor.stator_ky]))
