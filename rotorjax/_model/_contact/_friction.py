r"""Friction laws: the direction of the tangential force $F_T = \mu F_N$ (Eq. 4).

The friction force on the rotor is $-\mu F_N\,\sigma\,\hat t$ with $\hat t = (-u_y, u_x)/r$
the counter-clockwise tangent (the shaft turns counter-clockwise, $n > 0$) and
$\sigma \in [-1, 1]$ the direction the law gives:

- `Coulomb` (the paper's, Eqs. 4-9): $\sigma = 1$, fixed by the shaft's rotation.
- `SlipFriction(radius)`: $\sigma = \operatorname{sign}(v_s)$ on the relative surface
  velocity of the rotor at the contact point,
  $$v_s = R\,n + \frac{u_x\dot u_y - u_y\dot u_x}{r},$$
  the journal surface speed $R n$ plus the whirl's tangential velocity. Backward whirl
  fast enough to make the contact point slip backward ($v_s < 0$) reverses the friction:
  the driving mechanism of dry-friction backward whirl. The smoothed form blends the sign
  over $|v_s| <$ `width` $R|n|$ (`_regularise.smooth_sign`).

**Where the two coincide.** Whenever $v_s > 0$ throughout contact, i.e. the surface speed
dominates the backward tangential whirl velocity,
$R n > -(u_x\dot u_y - u_y\dot u_x)/r$ (for the smoothed forms: by more than
`width` $R n$), the forces are identical; for the paper's orbits, whose whirl speeds
$r\Omega \sim \delta\,n$ are tiny against a journal's $R n$, that is every forward-whirl
and every rub with $R \gg \delta$. They differ only when the contact point slips
backward (`tests/test_contact.py`).
"""

import abc

import equinox as eqx
import jax.numpy as jnp

from ..._custom_types import Scalar
from .._entries import file_root
from ._regularise import AbstractRegularisation


@file_root
class AbstractFriction(eqx.Module):
    """A friction law: the direction $\\sigma$ of $F_T$ relative to the paper's."""

    @abc.abstractmethod
    def direction(self, ux, uy, vx, vy, r, speed, reg: AbstractRegularisation) -> Scalar | None:
        r"""$\sigma$ at the state (positions m, velocities m/s, $r$ m, speed rad/s), or
        `None` for the paper's fixed direction ($\sigma = 1$, no arithmetic)."""

    def valid(self):
        """Whether the law's parameters are in range (traceable); True here."""
        return jnp.asarray(True)


class Coulomb(AbstractFriction):
    """The paper's Coulomb friction (Eq. 4): always in the negative tangential direction."""

    def direction(self, ux, uy, vx, vy, r, speed, reg):
        return None


class SlipFriction(AbstractFriction):
    r"""Coulomb friction on the relative surface velocity $v_s = R n + (u_x\dot u_y -
    u_y\dot u_x)/r$ at the contact point (module docstring).

    **Arguments:**

    - `radius`: the journal radius $R$ (m) at the contact, > 0. Fit-able as
      `"contact.radius"`.

    Called without velocities and speed (a static force balance), the contact point slips
    forward: $\sigma = 1$.
    """

    radius: float | Scalar = 0.01

    def __check_init__(self):
        try:
            radius = float(self.radius)
        except Exception:  # traced: unchecked
            return
        if not radius > 0:
            raise ValueError(f"SlipFriction: radius must be > 0 (m), got {radius}")

    def valid(self):
        """`radius` > 0 (traceable)."""
        return jnp.all(jnp.asarray(self.radius) > 0.0)

    def surface_velocity(self, ux, uy, vx, vy, r, speed) -> Scalar:
        """$v_s$ (m/s)."""
        return self.radius * speed + (ux * vy - uy * vx) / r

    def direction(self, ux, uy, vx, vy, r, speed, reg):
        if speed is None:
            return None
        v = self.surface_velocity(ux, uy, vx, vy, r, speed)
        return reg.sign(v, self.radius * jnp.abs(speed))
