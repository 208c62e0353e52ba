r"""The one regularisation every smoothed law shares (`SmoothContact` applies it).

A hard law has three kinds of non-smoothness, all of the form "a quantity clipped at zero"
or "the sign of a quantity":

- the penetration $g\,h(g)$ of the gap $g = r - \delta$ (a kink at first contact);
- the Hunt-Crossley factor $\max(0, 1 + \tfrac32\alpha\dot g)$ (a kink where the damped
  force would turn adhesive);
- the direction $\operatorname{sign}(v_s)$ of velocity-dependent friction (a jump where the
  contact point's slip reverses).

`Exact` evaluates them as written; `Blend(width)` replaces each by the same $C^2$ blend over
a zone of half-width $h$ = `width` times the quantity's scale (the clearance $\delta$, 1,
the surface speed $R|n|$), equal to the hard form outside that zone:

- `ramp(x, h)`: $0$ for $s \le 0$, $2h(s^3 - s^4/2)$ for $0 < s < 1$, $x$ for $s \ge 1$,
  with $s = (x + h)/(2h)$: the slope follows the smoothstep $3s^2 - 2s^3$; the value
  differs from $\max(x, 0)$ by at most $3h/16$ (at $x = 0$);
- `sign(x, h)`: $2S(s) - 1$ with the smootherstep $S(s) = 6s^5 - 15s^4 + 10s^3$.

Both are $C^2$ and converge to the hard forms as `width` $\to 0$.
"""

import abc

import equinox as eqx
import jax.numpy as jnp

from ..._custom_types import Scalar
from .._entries import file_root


def ramp(x: Scalar, h: Scalar) -> Scalar:
    """$C^2$ blend of $\\max(x, 0)$ over $|x| < h$ (module docstring)."""
    s = jnp.clip((x + h) / (2.0 * h), 0.0, 1.0)
    blend = 2.0 * h * s**3 * (1.0 - 0.5 * s)
    return jnp.where(s >= 1.0, x, blend)


def smooth_sign(x: Scalar, h: Scalar) -> Scalar:
    """$C^2$ blend of $\\operatorname{sign}(x)$ over $|x| < h$ (module docstring)."""
    s = jnp.clip((x + h) / (2.0 * h), 0.0, 1.0)
    return 2.0 * s**3 * (10.0 - 15.0 * s + 6.0 * s * s) - 1.0


@file_root
class AbstractRegularisation(eqx.Module):
    """How a law evaluates its clips and signs: exactly (`Exact`) or blended (`Blend`)."""

    @abc.abstractmethod
    def clip(self, x: Scalar, scale: Scalar) -> Scalar:
        """$\\max(x, 0)$ or its blend; `scale` is the quantity's natural size."""

    @abc.abstractmethod
    def sign(self, x: Scalar, scale: Scalar) -> Scalar:
        """$\\operatorname{sign}(x)$ or its blend."""


class Exact(AbstractRegularisation):
    """The hard forms as written."""

    def clip(self, x, scale):
        return jnp.where(x > 0, x, 0.0)

    def sign(self, x, scale):
        return jnp.sign(x)


class Blend(AbstractRegularisation):
    """The $C^2$ blends over a zone of half-width `width` times the quantity's scale."""

    width: float | Scalar

    def clip(self, x, scale):
        return ramp(x, self.width * scale)

    def sign(self, x, scale):
        return smooth_sign(x, self.width * scale)
