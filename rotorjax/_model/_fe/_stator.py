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

from .._elements._checks import as_real as as_real
from .._elements._checks import check_offset as check_offset
from .._elements._checks import check_scalar as check_scalar
from .._params import ParameterError

STATOR_FIELDS = ("stator_mass", "stator_kx", "stator_ky", "stator_cx", "stator_cy")
"""The flexible stator's scalar fields of an `FERotor` (None for a rigid stator)."""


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
