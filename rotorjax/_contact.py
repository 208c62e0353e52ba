r"""Rotor-stator contact laws: the normal interference and the forces of Eqs. (3)-(9).

A contact law says how much the rotor effectively penetrates the stator. The forces follow
from it as in the paper: a linear elastic normal force $F_N = k_c\,p$ (Eq. 3) and Coulomb
friction $F_T = \mu F_N$ (Eq. 4) in the fixed negative tangential direction, projected on
$x, y$ by Eqs. (8)-(9):

$$F_{Cx} = k_c\frac{p}{r}(\mu u_y - u_x),\qquad F_{Cy} = k_c\frac{p}{r}(-u_y - \mu u_x).$$

For the paper's hard law $p = (r-\delta)\,h(r-\delta)$. Every law here has $p = 0$ in a
neighbourhood of the centred rotor, so $p/r$ (the paper's $\phi_L/\omega_c^2$, Eq. 17) and
its gradient are finite everywhere, including $r = 0$.
"""

import abc

import equinox as eqx
import jax.numpy as jnp

from ._custom_types import Scalar


class AbstractContact(eqx.Module):
    """A rotor-stator contact law.

    Subclasses define `interference`; the projection onto the inertial axes (Eqs. 5-9) is
    shared.
    """

    @abc.abstractmethod
    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        r"""The effective penetration $p \ge 0$ (m) for the gap $r - \delta$ (m)."""

    def phi(self, ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar:
        r"""$p(r-\delta)/r$, dimensionless; Eq. (17) without the factor $\omega_c^2$.

        Safe at $r = 0$ in value and gradient (the "double where" idiom).
        """
        r2 = ux * ux + uy * uy
        positive = r2 > 0
        r = jnp.sqrt(jnp.where(positive, r2, 1.0))
        return jnp.where(positive, self.interference(r - delta, delta) / r, 0.0)

    def force(self, ux: Scalar, uy: Scalar, kc: Scalar, mu: Scalar, delta: Scalar):
        """Contact force on the rotor `(F_Cx, F_Cy)` (N), Eqs. (8)-(9).

        **Arguments:**

        - `ux`, `uy`: rotor deflection (m).
        - `kc`: contact stiffness (N/m); `mu`: friction coefficient; `delta`: clearance (m).

        **Returns:** the pair `(F_Cx, F_Cy)`.
        """
        s = kc * self.phi(ux, uy, delta)
        return s * (mu * uy - ux), s * (-uy - mu * ux)

    def switching(self, ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar | None:
        r"""Where the law is not smooth: a switching function $g(u_x, u_y)$ (m) whose zero
        set is the surface across which the force's derivatives jump, or `None` for a law
        whose force is $C^2$ (the default).

        The integrator uses it to keep every Runge-Kutta step on one side of the surface
        (`rotorjax._controller.SwitchingController`): a step whose stages straddle a jump
        in the force's Jacobian makes the solution's derivatives with respect to parameters
        and initial state (and so Lyapunov exponents) only first-order accurate in the step
        size. A law with a kink at first contact returns the gap $r - \delta$; its gradient
        must be finite everywhere (`_gap` is safe at $r = 0$).
        """
        return None


def _gap(ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar:
    r"""$r - \delta$ with a finite gradient at $r = 0$ (where it is far from zero)."""
    r2 = ux * ux + uy * uy
    positive = r2 > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, r2, 1.0)), 0.0) - delta


class HardContact(AbstractContact):
    r"""The paper's contact law, Eqs. (3)-(9): $p = (r-\delta)\,h(r-\delta)$.

    The force is continuous at $r = \delta$ (it vanishes there) with a jump in its slope,
    so trajectories are $C^1$ across contact and the tangent flow is well defined. The
    switching function is the gap $r - \delta$.
    """

    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        return jnp.where(gap > 0, gap, 0.0)

    def switching(self, ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar:
        return _gap(ux, uy, delta)


class SmoothContact(AbstractContact):
    r"""A $C^2$ regularisation of the hard law, for gradient-based identification.

    With half-width $h = w\delta$ and $s = (r - \delta + h)/(2h)$, the interference is
    $0$ for $s \le 0$, $2h(s^3 - s^4/2)$ for $0 < s < 1$ and $r - \delta$ for $s \ge 1$: a
    ramp whose slope follows the smoothstep $3s^2 - 2s^3$. It agrees with the hard law
    outside $|r - \delta| < h$, differs from it by at most $3h/16$ (at $r = \delta$), and
    converges to it as $w \to 0$. Contact forces start at $r = \delta(1 - w)$. The force
    is $C^2$, so the law declares no switching function (`switching` is None).

    **Arguments:**

    - `width`: the half-width $w$ of the blending zone relative to the clearance, in (0, 1).
    """

    width: float | Scalar = 0.01

    def __check_init__(self):
        try:
            w = float(self.width)
        except Exception:  # traced width: unchecked
            return
        if not 0.0 < w < 1.0:
            raise ValueError(
                f"SmoothContact: width (relative to delta) must be in (0, 1), got {w}"
            )

    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        h = self.width * delta
        s = jnp.clip((gap + h) / (2.0 * h), 0.0, 1.0)
        blend = 2.0 * h * s**3 * (1.0 - 0.5 * s)
        return jnp.where(s >= 1.0, gap, blend)
