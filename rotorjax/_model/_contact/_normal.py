r"""Normal-force laws: the paper's linear law and a power (Hertzian) law, each optionally
damped (Hunt-Crossley) and with either friction law.

`HardContact` is the paper's law, Eqs. (3)-(9): $F_N = k_c g_+$, $k_c$ in N/m.
`HertzContact(exponent=1.5)`: $F_N = k_c g_+^{e}$, $k_c$ in N/m$^{e}$. With `alpha`
(s/m), either is damped in the Hunt-Crossley form

$$F_N = k_c\,P(g_+)\,\max\bigl(0, 1 + \tfrac32\alpha\dot g\bigr):$$

the force never turns adhesive. For small $\alpha v$ an impact at normal speed $v$ on this
law loses $\Delta E = \alpha m v^3$ (for any exponent; to first order in $\alpha v$), the
Hunt-Crossley restitution relation $e = 1 - \alpha v$, $1 - e^2 \approx 2\alpha v$.

**Where each is not smooth** (`switching` declares what a position-only switching function
can):

- `HardContact`: the force's slope jumps at first contact, $r = \delta$: the switching
  function is the gap $r - \delta$. With damping the rate term $\tfrac32\alpha k_c g\dot g$
  also vanishes there, so the surface is the same.
- `HertzContact` with exponent > 1: the force and its Jacobian are continuous at contact
  ($g^{e}$ has a zero slope at $g = 0$): no switching function. (Its second derivative is
  unbounded there for $e < 2$.)
- Damping: where $1 + \tfrac32\alpha\dot g$ crosses 0 during contact (fast separation) the
  Jacobian jumps across a surface in (position, velocity) space, not expressible by
  `switching(ux, uy, delta)`; it is not declared.
- `SlipFriction`: where the slip velocity $v_s$ crosses 0 during contact the force itself
  jumps (a surface in state space, not declared either). Use `SmoothContact(width, law)`
  where such crossings matter.

Fit-able parameters: `fit=(..., "contact.alpha", "contact.exponent", "contact.radius")`
names `alpha`, `exponent` and the friction's `radius` of the law given to `identify`
(`alpha` must then be given, as its starting value).
"""

import math

import jax.numpy as jnp

from ..._custom_types import Scalar
from ._base import AbstractHardLaw, gap
from ._friction import AbstractFriction, Coulomb


def _check_alpha(name, alpha):
    if alpha is None:
        return
    try:
        value = float(alpha)
    except Exception:  # traced: unchecked
        return
    if not value >= 0:
        raise ValueError(f"{name}: alpha (damping, s/m) must be >= 0 or None, got {value}")


class HardContact(AbstractHardLaw):
    r"""The paper's contact law, Eqs. (3)-(9): $F_N = k_c (r-\delta) h(r-\delta)$, Coulomb
    friction fixed by the shaft's rotation; optionally damped (module docstring).

    The force is continuous at $r = \delta$ (it vanishes there) with a jump in its slope,
    so trajectories are $C^1$ across contact and the tangent flow is well defined. The
    switching function is the gap $r - \delta$.

    **Arguments:**

    - `alpha`: Hunt-Crossley damping (s/m), or None (default): undamped, the paper's.
    - `friction`: `Coulomb()` (default, the paper's) or `SlipFriction(radius)`.
    """

    alpha: float | Scalar | None = None
    friction: AbstractFriction = Coulomb()

    def __check_init__(self):
        _check_alpha("HardContact", self.alpha)

    def profile(self, p: Scalar) -> Scalar:
        return p

    def switching(self, ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar:
        return gap(ux, uy, delta)


class HertzContact(AbstractHardLaw):
    r"""A power-law (Hertzian) normal force $F_N = k_c g_+^{e}$, $k_c$ in N/m$^e$;
    optionally damped, with either friction law (module docstring).

    **Arguments:**

    - `exponent`: $e \ge 1$ (default 1.5, Hertz's point contact). Fit-able.
    - `alpha`: Hunt-Crossley damping (s/m), or None (default).
    - `friction`: `Coulomb()` (default) or `SlipFriction(radius)`.
    """

    exponent: float | Scalar = 1.5
    alpha: float | Scalar | None = None
    friction: AbstractFriction = Coulomb()

    def __check_init__(self):
        _check_alpha("HertzContact", self.alpha)
        try:
            e = float(self.exponent)
        except Exception:  # traced: unchecked
            return
        if not e >= 1.0:
            raise ValueError(f"HertzContact: exponent must be >= 1, got {e}")

    def valid(self):
        """`exponent` >= 1 and the damping and friction parameters in range (traceable)."""
        return super().valid() & jnp.all(jnp.asarray(self.exponent) >= 1.0)

    def profile(self, p: Scalar) -> Scalar:
        # p ** e with finite derivatives in p and e at p = 0 (the "double where").
        inside = p > 0
        return jnp.where(inside, jnp.where(inside, p, 1.0) ** self.exponent, 0.0)


def matched_hertz(
    kc: float | Scalar,
    penetration: float | Scalar,
    exponent: float = 1.5,
    *,
    alpha: float | None = None,
    friction: AbstractFriction = Coulomb(),
):
    r"""A `HertzContact` and its contact stiffness matched to the paper's linear law
    (`HardContact`): the same normal force at the penetration $g_0$,

    $$k_c^{H} g_0^{e} = k_c\, g_0 \quad\Longrightarrow\quad k_c^{H} = k_c\, g_0^{1 - e}.$$

    **Arguments:**

    - `kc`: the linear law's contact stiffness $k_c$ (N/m), finite and > 0.
    - `penetration`: $g_0 = r - \delta$ (m) where the two forces agree, finite and > 0.
    - `exponent`: the Hertzian law's $e \ge 1$.
    - `alpha`, `friction`: the Hertzian law's damping and friction law (`HertzContact`).

    **Returns:** `(law, kc_hertz)`: the `HertzContact` and $k_c^{H}$ in N/m$^{e}$, to pass
    as `kc` with that law.

    **Raises:** `ValueError` naming `kc` or `penetration` when either is not finite and > 0
    (traced values pass unchecked), and `HertzContact`'s for `exponent` or `alpha`.
    """
    for name, value in (("kc", kc), ("penetration", penetration)):
        try:
            v = float(value)
        except Exception:  # traced: unchecked
            continue
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"matched_hertz: {name} must be finite and > 0, got {value}")
    law = HertzContact(exponent=exponent, alpha=alpha, friction=friction)
    return law, kc * penetration ** (1.0 - exponent)
