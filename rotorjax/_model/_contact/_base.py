r"""The contact-law interface and the force every law shares (Eqs. 3-9, generalised).

A law gives the normal force $F_N$ from the penetration $g = r - \delta$ (clipped at zero)
and its rate $\dot g = (u_x\dot u_x + u_y\dot u_y)/r$, and friction $F_T = \mu F_N\sigma$
in the direction $\sigma$ of its friction law (`_friction.py`). Projected on $x, y$ as in
Eqs. (8)-(9):

$$F_{Cx} = \frac{F_N}{r}(\mu\sigma u_y - u_x),\qquad F_{Cy} = \frac{F_N}{r}(-u_y - \mu\sigma u_x),$$
$$F_N = k_c\, P(g_+)\,\max\bigl(0, 1 + \tfrac32\alpha\dot g\bigr),$$

with $P(g) = g$ (`HardContact`, the paper's) or $g^{e}$ (`HertzContact`), and the
Hunt-Crossley factor present only when the law has a damping `alpha` (s/m). Every law has
$F_N = 0$ in a neighbourhood of the centred rotor, so $F_N/r$ and its gradient are finite
everywhere, including $r = 0$.

**The force interface.** `force(ux, uy, kc, mu, delta, *, vx=None, vy=None, speed=None)`:
the positions (m), and the rotor's velocity $(\dot u_x, \dot u_y)$ (m/s, physical
time) and the shaft speed $n$ (rad/s), which damping and `SlipFriction` need. Laws that
use neither (the paper's) never touch them, so their arithmetic is that of Eqs. (8)-(9)
alone. Without velocities (a static force balance) the rate is 0 and the contact point
slips forward.
"""

import abc

import equinox as eqx
import jax.numpy as jnp

from ..._custom_types import Scalar
from .._entries import file_root
from ._friction import AbstractFriction
from ._regularise import AbstractRegularisation, Exact


@file_root
class AbstractContact(eqx.Module):
    """A rotor-stator contact law: `force` and, for hard laws, where it is not smooth."""

    @abc.abstractmethod
    def force(self, ux, uy, kc, mu, delta, *, vx=None, vy=None, speed=None):
        """Contact force on the rotor `(F_Cx, F_Cy)` (N), Eqs. (8)-(9) (module docstring).

        **Arguments:**

        - `ux`, `uy`: rotor deflection (m); `kc`: contact stiffness (N/m^exponent);
          `mu`: friction coefficient; `delta`: clearance (m).
        - `vx`, `vy`: rotor velocity (m/s) and `speed`: shaft speed (rad/s), used by damped
          and velocity-dependent laws; None for a static balance.

        **Returns:** the pair `(F_Cx, F_Cy)`.
        """

    @abc.abstractmethod
    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        r"""The effective penetration $p \ge 0$ (m) for the gap $r - \delta$ (m)."""

    def switching(self, ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar | None:
        r"""Where the law is not smooth: a switching function $g(u_x, u_y)$ (m) whose zero
        set is the surface across which the force's derivatives jump, or `None` for a law
        with no such surface in position space (the default).

        The integrator uses it to keep every Runge-Kutta step on one side of the surface
        (`rotorjax._integrate._controller.SwitchingController`): a step whose stages straddle a jump
        in the force's Jacobian makes the solution's derivatives with respect to parameters
        and initial state (and so Lyapunov exponents) only first-order accurate in the step
        size. A law with a kink at first contact returns the gap $r - \delta$; its gradient
        must be finite everywhere (`gap` is safe at $r = 0$). Jumps across surfaces that
        involve velocities (the Hunt-Crossley clip, `SlipFriction`'s slip reversal) cannot
        be declared here (`_normal.py`).
        """
        return None

    def valid(self):
        """Whether the law's own parameters are in range, as a traceable boolean, checked
        inside every solve so that a traced bad value fails the solve (result code) rather
        than giving plausible data; True here."""
        return jnp.asarray(True)


def gap(ux: Scalar, uy: Scalar, delta: Scalar) -> Scalar:
    r"""$r - \delta$ with a finite gradient at $r = 0$ (where it is far from zero)."""
    r2 = ux * ux + uy * uy
    positive = r2 > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, r2, 1.0)), 0.0) - delta


class AbstractHardLaw(AbstractContact):
    r"""A law defined by its normal profile $P$, optional damping and a friction law
    (module docstring); `SmoothContact(width, law)` regularises any of them.

    Subclasses define `profile` and the fields `alpha` (s/m, or None: no damping) and
    `friction`.
    """

    alpha: eqx.AbstractVar[float | Scalar | None]
    friction: eqx.AbstractVar[AbstractFriction]

    @abc.abstractmethod
    def profile(self, p: Scalar) -> Scalar:
        r"""$P(p)$ for a penetration $p \ge 0$ (m); $F_N = k_c P$ without damping."""

    def interference(self, gap: Scalar, delta: Scalar) -> Scalar:
        return jnp.where(gap > 0, gap, 0.0)

    def valid(self):
        """`alpha` >= 0 (when damped) and the friction law's parameters in range."""
        ok = self.friction.valid()
        if self.alpha is not None:
            ok = ok & jnp.all(jnp.asarray(self.alpha) >= 0.0)
        return ok

    def force(self, ux, uy, kc, mu, delta, *, vx=None, vy=None, speed=None):
        return self.regularised_force(ux, uy, kc, mu, delta, vx, vy, speed, Exact())

    def regularised_force(self, ux, uy, kc, mu, delta, vx, vy, speed, reg: AbstractRegularisation):
        """The force with the clips and signs evaluated by `reg` (exact or blended)."""
        r2 = ux * ux + uy * uy
        positive = r2 > 0
        r = jnp.sqrt(jnp.where(positive, r2, 1.0))
        normal = self.profile(reg.clip(r - delta, delta))
        if self.alpha is not None and vx is not None:
            rate = (ux * vx + uy * vy) / r
            normal = normal * reg.clip(1.0 + 1.5 * self.alpha * rate, 1.0)
        s = kc * jnp.where(positive, normal / r, 0.0)
        sigma = None if vx is None else self.friction.direction(ux, uy, vx, vy, r, speed, reg)
        if sigma is not None:
            mu = mu * sigma
        return s * (mu * uy - ux), s * (-uy - mu * ux)


def law_parameters(contact: AbstractContact) -> dict:
    """The fit-able parameters of a law by their `fit=` names ("contact.alpha",
    "contact.exponent", "contact.radius"), with their values; only those the law has
    (alpha only when not None)."""
    law = getattr(contact, "law", contact)
    found = {}
    if getattr(law, "alpha", None) is not None:
        found["contact.alpha"] = law.alpha
    if hasattr(law, "exponent"):
        found["contact.exponent"] = law.exponent
    if hasattr(getattr(law, "friction", None), "radius"):
        found["contact.radius"] = law.friction.radius
    return found


def replace_law_parameters(contact: AbstractContact, values: dict) -> AbstractContact:
    """`contact` with the named parameters (`law_parameters` names) replaced."""
    wrapped = hasattr(contact, "law")
    for name, value in values.items():
        field = name.removeprefix("contact.")

        def where(c, field=field):
            law = c.law if wrapped else c
            return law.friction.radius if field == "radius" else getattr(law, field)

        contact = eqx.tree_at(where, contact, value)
    return contact
