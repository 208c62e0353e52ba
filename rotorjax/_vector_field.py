r"""The equations of motion as diffrax vector fields.

`VectorField` is the form rotorjax integrates: Eqs. (12)-(13) in the scaled time
$\tau = n t$, state $x = (u_x, u_x', u_y, u_y')$ with $(\cdot)' = d/d\tau$, so that one
shaft revolution is $2\pi$ and the synchronous frequency is 1 whatever the speed.

Eq. (16) of the paper, the same equations in matrix form, prints a common factor $1/n^2$
in front of the whole matrix. That is inconsistent with Eqs. (12)-(13): the kinematic row
$x_1' = x_2$ carries no $1/n^2$ and the damping column carries $1/n$
($c/(m n) = 2\zeta\bar\omega_n/n$). We implement Eqs. (12)-(13), which follow from
Eqs. (10)-(11) by dividing by $m n^2$; `DimensionalVectorField` (Eqs. 10-11 in $t$) is kept
so that tests can check that the two agree.
"""

import equinox as eqx
import jax.numpy as jnp

from ._contact import AbstractContact
from ._custom_types import Scalar, State
from ._params import RotorParams


class VectorField(eqx.Module):
    r"""Right-hand side of Eqs. (12)-(13) in $\tau = n t$.

    $$u_x'' = -\frac{c}{mn}u_x' - \frac{k_{xx}u_x + k_{xy}u_y}{mn^2}
              + \frac{F_{Cx}}{mn^2} + e\cos\tau$$
    $$u_y'' = -\frac{c}{mn}u_y' - \frac{k_{xy}u_x + k_{yy}u_y}{mn^2}
              + \frac{F_{Cy}}{mn^2} + e\sin\tau - \frac{g}{n^2}$$

    **Arguments:**

    - `params`: the `RotorParams`.
    - `contact`: the contact law giving $F_{Cx}, F_{Cy}$ (Eqs. 8-9).
    - `speed`: the shaft speed $n$ (rad/s).

    Called as `field(tau, x, args)` (diffrax's `ODETerm` convention; `args` is unused).
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar

    def __call__(self, tau: Scalar, x: State, args=None) -> State:
        p = self.params
        ux, vx, uy, vy = x[0], x[1], x[2], x[3]
        inv_mn2 = 1.0 / (p.m * self.speed**2)
        damping = p.c / (p.m * self.speed)
        fx, fy = self.contact.force(ux, uy, p.kc, p.mu, p.delta)
        ax = (
            -damping * vx
            + (fx - p.kxx * ux - p.kxy * uy) * inv_mn2
            + p.e * jnp.cos(tau)
        )
        ay = (
            -damping * vy
            + (fy - p.kxy * ux - p.kyy * uy) * inv_mn2
            + p.e * jnp.sin(tau)
            - p.g / self.speed**2
        )
        return jnp.stack([vx, ax, vy, ay])


class DimensionalVectorField(eqx.Module):
    r"""Right-hand side of Eqs. (10)-(11) in physical time $t$ (s).

    State $(u_x, \dot u_x, u_y, \dot u_y)$ in m and m/s. Used to check the scaled form; the
    solvers integrate `VectorField`.

    **Arguments:** as `VectorField`.
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar

    def __call__(self, t: Scalar, x: State, args=None) -> State:
        p = self.params
        n = self.speed
        ux, vx, uy, vy = x[0], x[1], x[2], x[3]
        fx, fy = self.contact.force(ux, uy, p.kc, p.mu, p.delta)
        ax = (fx - p.c * vx - p.kxx * ux - p.kxy * uy) / p.m + p.e * n**2 * jnp.cos(n * t)
        ay = (
            (fy - p.c * vy - p.kxy * ux - p.kyy * uy) / p.m
            + p.e * n**2 * jnp.sin(n * t)
            - p.g
        )
        return jnp.stack([vx, ax, vy, ay])
