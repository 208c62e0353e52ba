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

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractContact, HardContact
from .._custom_types import Scalar, State
from ._statics import static_state
from ._params import RotorParams
from .._results import RESULTS, message

DEFAULT_MAX_STEPS = 4000
"""The integrator's default step budget per revolution (a leg of k revolutions gets k
times as many): every model's unless it needs more (`AbstractModel.default_max_steps`)."""

# Cody-Waite split of pi/2 (fdlibm's pio2_1, pio2_2, pio2_3): k * _PIO2_1 is exact for
# |k| < 2**20, so the reduction below is exact to double rounding for |x| < 1.6e6.
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
# Minimax coefficients of sin and cos on [-pi/4, pi/4] (fdlibm's __kernel_sin/cos).
_S = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
_C = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)
FORCING_RANGE = 1.6e6
"""|tau| below which `sincos` is accurate to about an ulp (2 pi x 250 000 revolutions)."""


def sincos(x):
    r"""$(\sin x, \cos x)$ to about 1 ulp for $|x| <$ `FORCING_RANGE`.

    The imbalance forcing needs both at every stage of every step. XLA's float64 `sin`
    and `cos` cost ~13 ns per element pair on a CPU, about half of a sweep's step;
    this shares one range reduction and evaluates two short polynomials (~2 ns).
    """
    k = jnp.round(x * (2.0 / np.pi))
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s_poly = _S[5]
    for c in _S[4::-1]:
        s_poly = c + z * s_poly
    c_poly = _C[5]
    for c in _C[4::-1]:
        c_poly = c + z * c_poly
    sin_r = r + r * z * s_poly
    cos_r = 1.0 - (0.5 * z - z * z * c_poly)
    quadrant = k.astype(jnp.int32) & 3
    odd = (quadrant & 1) == 1
    sin_x = jnp.where(odd, cos_r, sin_r)
    cos_x = jnp.where(odd, sin_r, cos_r)
    sin_x = jnp.where(quadrant >= 2, -sin_x, sin_x)
    cos_x = jnp.where((quadrant == 1) | (quadrant == 2), -cos_x, cos_x)
    return sin_x, cos_x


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
    - `imbalance_phase`: the direction $\varphi$ (rad) of the imbalance force at
      $\tau = 0$ (a keyphasor pulse): the forcing is $e(\cos(\tau+\varphi),
      \sin(\tau+\varphi))$; default 0, the paper's (exactly: $\tau + 0 = \tau$).
    - `fast_forcing`: evaluate $\sin\tau, \cos\tau$ with `sincos` (one shared range
      reduction, cheaper than XLA's pair on a CPU, valid for $|\tau| < 1.6\cdot10^6$);
      sweeps use it.

    Called as `field(tau, x, args)` (diffrax's `ODETerm` convention; `args` is unused).
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar
    imbalance_phase: Scalar = 0.0
    fast_forcing: bool = eqx.field(static=True, default=False)

    def __call__(self, tau: Scalar, x: State, args=None) -> State:
        p = self.params
        phase = tau + self.imbalance_phase
        ux, vx, uy, vy = x[0], x[1], x[2], x[3]
        inv_mn2 = 1.0 / (p.m * self.speed**2)
        damping = p.c / (p.m * self.speed)
        # Physical velocities (m/s) for damped and slip-dependent laws; the paper's law
        # never reads them, so its arithmetic is Eqs. (8)-(9) alone.
        fx, fy = self.contact.force(
            ux, uy, p.kc, p.mu, p.delta, vx=self.speed * vx, vy=self.speed * vy, speed=self.speed
        )
        if self.fast_forcing:
            sin_tau, cos_tau = sincos(phase)
        else:
            sin_tau, cos_tau = jnp.sin(phase), jnp.cos(phase)
        ax = -damping * vx + (fx - p.kxx * ux - p.kxy * uy) * inv_mn2 + p.e * cos_tau
        ay = (
            -damping * vy
            + (fy - p.kxy * ux - p.kyy * uy) * inv_mn2
            + p.e * sin_tau
            - p.g / self.speed**2
        )
        return jnp.stack([vx, ax, vy, ay])

    def switching(self, x: State):
        r"""The contact law's switching function along the state, $(g, g')$ with
        $g' = dg/d\tau = \partial_{u_x} g\, u_x' + \partial_{u_y} g\, u_y'$; `None` for
        a smooth law (see `AbstractContact.switching`)."""

        def g(ux, uy):
            return self.contact.switching(ux, uy, self.params.delta)

        if g(x[0], x[2]) is None:
            return None
        return jax.jvp(g, (x[0], x[2]), (x[1], x[3]))


class DimensionalVectorField(eqx.Module):
    r"""Right-hand side of Eqs. (10)-(11) in physical time $t$ (s).

    State $(u_x, \dot u_x, u_y, \dot u_y)$ in m and m/s. Used to check the scaled form; the
    solvers integrate `VectorField`.

    **Arguments:** as `VectorField` (`imbalance_phase` the direction at t = 0).
    """

    params: RotorParams
    contact: AbstractContact
    speed: Scalar
    imbalance_phase: Scalar = 0.0

    def __call__(self, t: Scalar, x: State, args=None) -> State:
        p = self.params
        n = self.speed
        ux, vx, uy, vy = x[0], x[1], x[2], x[3]
        fx, fy = self.contact.force(ux, uy, p.kc, p.mu, p.delta, vx=vx, vy=vy, speed=n)
        ax = (fx - p.c * vx - p.kxx * ux - p.kxy * uy) / p.m + p.e * n**2 * jnp.cos(
            n * t + self.imbalance_phase
        )
        ay = (
            (fy - p.c * vy - p.kxy * ux - p.kyy * uy) / p.m
            + p.e * n**2 * jnp.sin(n * t + self.imbalance_phase)
            - p.g
        )
        return jnp.stack([vx, ax, vy, ay])


DIVERGENCE_CLEARANCES = 100.0
"""The divergence bound in clearances: |u| > max(100 delta, 10 |static deflection|)."""
DIVERGENCE_STATIC = 10.0
"""The divergence bound's multiple of the linear static deflection's magnitude."""


def divergence_bound(params: RotorParams) -> Scalar:
    r"""The divergence bound (m): $\max(100\,\delta, 10\,|u_s|)$, $u_s$ the linear static
    deflection (0 where undefined, e.g. kxx = 0). Traceable, batchable."""
    ux, uy = params.static_deflection
    static = jnp.hypot(ux, uy)
    static = jnp.where(jnp.isfinite(static), static, 0.0)
    return jnp.maximum(DIVERGENCE_CLEARANCES * params.delta, DIVERGENCE_STATIC * static)


class AbstractModel(eqx.Module):
    """What `rotorjax._integrate.integrate` integrates: a rotor model in $\tau = n t$.

    A model supplies its vector field for a contact law and a speed, the size of its
    state, its default start (the static deflection), the divergence bound of its rub
    node and the output map from its state to the four columns $(u_x, u_x', u_y, u_y')$ at
    the rub node that the analyses read. `RotorModel` (the paper's two-degree-of-freedom
    rotor) is the first; a finite-element rotor with a rub at one node is another."""

    state_size: eqx.AbstractClassVar[int]

    @abc.abstractmethod
    def vector_field(self, contact: AbstractContact, speed: Scalar, fast_forcing: bool):
        """The right-hand side `f(tau, x, args)` in $\tau = n t$, with a `switching(x)`
        method (the contact law's switching function at the rub node, or None)."""

    @abc.abstractmethod
    def initial_state(self):
        """The default start: the static deflection under gravity, zero velocity."""

    @abc.abstractmethod
    def divergence_bound(self) -> Scalar:
        """The radius (m) at the rub node beyond which a solve has diverged."""

    @property
    @abc.abstractmethod
    def omega_bar(self) -> Scalar:
        r"""The reference frequency $\bar\omega_n$ (rad/s) of `speed_ratio` $= n/\bar\omega_n$."""

    @abc.abstractmethod
    def output(self, states) -> State:
        """The observed node's $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`): the
        four columns a `Response` keeps and the analyses read (the rub node unless the
        model observes another)."""

    def check_reference_frequency(self, caller: str) -> None:
        """Refuse (a `ParameterError` naming the field and why) a model whose `omega_bar`,
        the reference of `speed_ratio`, is undefined for concrete values that the model
        holds because other analyses take them (an `FERotor`'s free-free K, which modal
        analysis reads). The entry points that resolve a `speed_ratio` call it before any
        work; traced values pass."""

    @property
    def invalid_inputs_message(self) -> str:
        """What a solve's failure for out-of-range traced inputs (`RESULTS.invalid_inputs`)
        means for this model: the ranges of its own fields."""
        return message(RESULTS.invalid_inputs)

    @property
    def member_count(self) -> int | None:
        """None for one model; for a batch of models stacked along a leading member axis
        (`FERotor.stack`, one model per member of a sweep of the speed), the number of
        members."""
        return None

    def equilibrium_solve(self, contact: AbstractContact = HardContact()):
        """The static equilibrium with contact, `x0="equilibrium"`: (the state, whether it
        was found, the residual). A model that has none refuses it (`TypeError`)."""
        raise TypeError(
            f"x0='equilibrium' is not available for a {type(self).__name__} (RotorParams and "
            "FERotor have it); pass x0, a state of the model"
        )

    def default_max_steps(self, speeds) -> int:
        """The step budget per revolution that `max_steps=None` means for solves of this
        model at the shaft speeds `speeds` (rad/s, a number or an array of them):
        `DEFAULT_MAX_STEPS`, unless the model is stiff enough to need more (an
        `FERotor`'s, scaled from its highest natural frequency)."""
        return DEFAULT_MAX_STEPS

    def rub_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ of `states`: what the divergence bound
        is checked against. The observed node's (`output`) unless a model observes
        another node than the rub node."""
        return self.output(states)

    def contact_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ relative to the stator's centre, of
        `states`: what the contact law acts on, and what the divergence bound and the
        analyses that measure contact or penetration read. The rub node's own
        (`rub_output`) unless the model's stator is offset or moves (an `FERotor`'s)."""
        return self.rub_output(states)


class RotorModel(AbstractModel):
    """The paper's rotor (Eqs. (12)-(13)) as an `AbstractModel`: `RotorParams` and the
    imbalance phase (rad) at $\tau = 0$. Its state is the output: the rub node is the
    disc."""

    params: RotorParams
    imbalance_phase: Scalar = 0.0
    state_size = 4

    def vector_field(self, contact, speed, fast_forcing=False) -> VectorField:
        return VectorField(self.params, contact, speed, self.imbalance_phase, fast_forcing)

    def initial_state(self) -> State:
        return static_state(self.params)

    def divergence_bound(self) -> Scalar:
        return divergence_bound(self.params)

    @property
    def omega_bar(self) -> Scalar:
        return self.params.omega_bar

    def output(self, states) -> State:
        return states


def as_model(params) -> AbstractModel:
    """`params` as the model `integrate` takes: a model itself, or the paper's rotor
    (`RotorModel`) for `RotorParams`."""
    return params if isinstance(params, AbstractModel) else RotorModel(params)


def each_member(params, shape: tuple[int, ...], quantity):
    """`quantity(model)` of each member's model, shape `shape`: `params` is a model or
    `RotorParams` batched along the leading `shape` axes of every leaf (a sweep's or a
    batched response's `params`), each member's model is `as_model` of its slice. Asks
    each member rather than the batch, since a model's quantity need not broadcast (an
    `FERotor`'s `omega_bar` is an eigenvalue of its matrices)."""
    size = int(np.prod(shape, dtype=int))
    flat = jax.tree.map(lambda a: jnp.reshape(a, (size,) + jnp.shape(a)[len(shape) :]), params)
    values = jax.vmap(lambda member: quantity(as_model(member)))(flat)
    return jnp.reshape(values, shape)


def each_omega_bar(params, shape: tuple[int, ...]):
    r"""The reference frequency $\bar\omega_n$ (rad/s) of each member's model, shape
    `shape` (`each_member` of `omega_bar`): what a batched result's `speed_ratio` divides
    by."""
    return each_member(params, shape, lambda model: model.omega_bar)
