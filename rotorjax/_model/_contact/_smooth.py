r"""`SmoothContact`: the $C^2$ form of any hard law, for gradient-based identification."""

import jax
import jax.numpy as jnp
import numpy as np

from ..._custom_types import Scalar
from ._base import AbstractContact, AbstractHardLaw
from ._normal import HardContact
from ._regularise import Blend, ramp


class SmoothContact(AbstractContact):
    r"""A $C^2$ regularisation of a hard law (default the paper's, `HardContact()`).

    The law's penetration, Hunt-Crossley clip and friction sign are each replaced by the
    one shared blend of `_regularise` over a zone of relative half-width $w$ (of $\delta$,
    of 1, of the surface speed $R|n|$). For the penetration, with $h = w\delta$ and
    $s = (r - \delta + h)/(2h)$: $0$ for $s \le 0$, $2h(s^3 - s^4/2)$ for $0 < s < 1$ and
    $r - \delta$ for $s \ge 1$, a ramp whose slope follows the smoothstep $3s^2 - 2s^3$. It
    agrees with the hard law outside the blending zones, its penetration differs by at
    most $3h/16$ (at $r = \delta$), and the force converges to the hard law's as
    $w \to 0$. Contact forces start at $r = \delta(1 - w)$.

    **Arguments:**

    - `width`: the relative half-width $w$ of the blending zones, in (0, 1).
    - `law`: the hard law regularised (`HardContact`, `HertzContact`, damped or not, with
      either friction law).
    """

    width: float | Scalar = 0.01
    law: AbstractHardLaw = HardContact()

    def __check_init__(self):
        if not isinstance(self.law, AbstractHardLaw):
            raise TypeError(
                "SmoothContact: law must be a hard law (HardContact(...) or HertzContact(...)), "
                f"got {type(self.law).__name__}"
            )
        if isinstance(self.width, jax.core.Tracer):
            return  # traced: checked inside the solve (`valid`)
        allowed = "SmoothContact: width (relative to delta) must be a real number in (0, 1)"
        if isinstance(self.width, (str, bytes, bool)):
            raise TypeError(f"{allowed}, got {self.width!r}")
        try:
            w = np.asarray(self.width, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"{allowed}, got {self.width!r}") from None
        # An array of widths is a batch of laws (a vmapped result's contact): each in range.
        if not np.all((w > 0.0) & (w < 1.0)):
            raise ValueError(f"{allowed}, got {self.width!r}")

    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        return ramp(gap, self.width * delta)

    def valid(self):
        """The half-width `width` in (0, 1) and the regularised law's parameters in range
        (traceable)."""
        w = jnp.asarray(self.width)
        return jnp.all((w > 0.0) & (w < 1.0)) & self.law.valid()

    def force(self, ux, uy, kc, mu, delta, *, vx=None, vy=None, speed=None):
        return self.law.regularised_force(ux, uy, kc, mu, delta, vx, vy, speed, Blend(self.width))
