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

import dataclasses
import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Scalar, State
from ._contact import AbstractContact, HardContact
from ._interface import DIVERGENCE_CLEARANCES as DIVERGENCE_CLEARANCES
from ._interface import DIVERGENCE_STATIC as DIVERGENCE_STATIC
from ._elements._rub import RUB_PARAMETERS, Rub
from ._interface import AbstractModel, Parameter
from ._controls import PARAM_FIELDS, RATIOS
from ._params import BOUNDS, RotorParams, concrete_value
from ._statics import equilibrium_solve, static_state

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


@functools.cache
def _disc_template() -> Rub:
    return Rub(0, 1.0, 0.0, 0.0, name="disc")


def disc_rub(params: RotorParams) -> Rub:
    """The paper's rub as a `Rub` element at the disc (the one node, the stator centred and
    rigid), holding `params`' `delta`, `kc` and `mu` as they are (traced or batched: the
    element's checks are the parameters' own, made by `RotorParams`)."""
    return eqx.tree_at(
        lambda r: (r.delta, r.kc, r.mu), _disc_template(), (params.delta, params.kc, params.mu)
    )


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
        # The rub at the disc, the FE rotor's element (its law given physical velocities,
        # m/s, for damped and slip-dependent laws; the paper's law never reads them, so its
        # arithmetic is Eqs. (8)-(9) alone).
        fx, fy, _ = disc_rub(p).force(x, None, self.contact, self.speed)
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

        return disc_rub(self.params).switching(x, self.contact)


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


def divergence_bound(params: RotorParams) -> Scalar:
    r"""The divergence bound (m): $\max(100\,\delta, 10\,|u_s|)$, $u_s$ the linear static
    deflection (0 where undefined, e.g. kxx = 0). Traceable, batchable."""
    ux, uy = params.static_deflection
    static = jnp.hypot(ux, uy)
    static = jnp.where(jnp.isfinite(static), static, 0.0)
    return jnp.maximum(DIVERGENCE_CLEARANCES * params.delta, DIVERGENCE_STATIC * static)


class RotorModel(AbstractModel):
    """The paper's rotor (Eqs. (12)-(13)) as an `AbstractModel`: `RotorParams` and the
    imbalance phase (rad) at $\tau = 0$. Its state is the output: the rub node is the
    disc."""

    params: RotorParams
    # None: the paper's 0, as a constant (no leaf, so a batch of members adds nothing to
    # tau and compiles the forcing as the paper's).
    imbalance_phase: Scalar | None = None
    state_size = 4

    def vector_field(self, contact, speed, fast_forcing=False) -> VectorField:
        phase = 0.0 if self.imbalance_phase is None else self.imbalance_phase
        return VectorField(self.params, contact, speed, phase, fast_forcing)

    def initial_state(self) -> State:
        return static_state(self.params)

    def divergence_bound(self) -> Scalar:
        return divergence_bound(self.params)

    @property
    def omega_bar(self) -> Scalar:
        return self.params.omega_bar

    def output(self, states) -> State:
        return states

    @property
    def public(self) -> RotorParams:
        return self.params

    @property
    def parameters(self) -> dict[str, Parameter]:
        # Every RotorParams field, with its range (RotorParams validates the same bounds);
        # kxy (either sign) and g are fitted as increments over a scale, the rest in log space;
        # the disc's rub's kc, mu, delta with a rub's roles.
        # kxy's scale is sqrt(kxx kyy), traced where the stiffnesses are (identify's residual
        # reads its guess's inside jit).
        kxx, kyy = concrete_value(self.params.kxx), concrete_value(self.params.kyy)
        # (Asked also of values out of range, whose solve reports them invalid.)
        if kxx is None or kyy is None:
            kxy_scale = jnp.sqrt(self.params.kxx * self.params.kyy)
        elif np.ndim(kxx) == 0 and np.ndim(kyy) == 0 and kxx * kyy > 0:
            kxy_scale = float(np.sqrt(kxx * kyy))
        else:
            kxy_scale = 1.0
        out = {}
        for name in PARAM_FIELDS:
            unit = _UNITS[name]
            if name in ("kxy", "g"):
                scale = kxy_scale if name == "kxy" else 1.0
                out[name] = Parameter(name, -math.inf, unit=unit, log=False, scale=scale)
            else:
                low, strict, _ = BOUNDS[name]
                role = RUB_PARAMETERS[name].role if name in RUB_PARAMETERS else ""
                out[name] = Parameter(name, low, strict, unit=unit, role=role)
        return out

    def parameter(self, name: str) -> Scalar:
        if name not in PARAM_FIELDS:
            raise self.unknown_parameter("parameter", name)
        return getattr(self.params, name)

    def with_parameters(self, values) -> "RotorModel":
        unknown = [name for name in values if name not in PARAM_FIELDS]
        if unknown:
            raise self.unknown_parameter("with_parameters", unknown[0])
        # RotorParams validates concrete values, naming the field.
        return dataclasses.replace(self, params=dataclasses.replace(self.params, **values))

    @property
    def controls(self) -> tuple[str, ...]:
        return super().controls + tuple(RATIOS)

    @property
    def nuisances(self) -> tuple[str, ...]:
        # The disc is the observed node and its state is the whole state.
        return ("imbalance_phase", "probe_offset")

    def with_imbalance_phase(self, imbalance_phase: Scalar | float) -> "RotorModel":
        return dataclasses.replace(self, imbalance_phase=imbalance_phase)

    @property
    def has_equation_error_estimate(self) -> bool:
        return True

    def with_control(self, name: str, value) -> "RotorModel":
        if name in RATIOS:
            varied, fixed = RATIOS[name]
            return self.with_parameters({varied: value * getattr(self.params, fixed)})
        return self.with_parameters({name: value})

    def equilibrium_solve(self, contact: AbstractContact = HardContact(), speed=None):
        u, ok, residual = equilibrium_solve(self.params, contact)
        zero = jnp.zeros_like(u[..., 0])
        return jnp.stack([u[..., 0], zero, u[..., 1], zero], axis=-1), ok, residual

    @property
    def output_is_state(self) -> bool:
        return True

    @property
    def damping_ratio(self) -> Scalar:
        return self.params.zeta

    @property
    def eccentricity(self) -> Scalar:
        return self.params.e

    @property
    def state_text(self) -> str:
        return "[ux, ux', uy, uy']"

    def undefined_start_message(self, caller: str) -> str:
        p = self.params
        return (
            f"{caller}: the default start, the static deflection of the linear support "
            "K u = (0, -m g), is undefined: the stiffness matrix [[kxx, kxy], [kxy, kyy]] "
            f"is singular (kxx={concrete_value(p.kxx)}, kyy={concrete_value(p.kyy)}, "
            f"kxy={concrete_value(p.kxy)}); pass x0 (a state [ux, ux', uy, uy'] in "
            "metres), or x0='equilibrium' where the stator holds the rotor"
        )

    def describe(self) -> dict:
        # The parameter set alone: a store of the paper's rotor records its fields.
        return {f: float(getattr(self.params, f)) for f in PARAM_FIELDS}


# The SI unit of each RotorParams field, for messages.
_UNITS = {
    "m": "kg",
    "kxx": "N/m",
    "kyy": "N/m",
    "kxy": "N/m",
    "c": "N s/m",
    "e": "m",
    "delta": "m",
    "mu": "",
    "kc": "N/m",
    "g": "m/s^2",
}


def as_model(params, caller: str = "rotorjax", name: str = "params") -> AbstractModel:
    """`params` as a model: a model itself, or the paper's rotor (`RotorModel`) for
    `RotorParams`; what every entry point does once with the input it was given.
    `TypeError` naming `caller` and the argument `name` for anything else."""
    if isinstance(params, AbstractModel):
        return params
    if isinstance(params, RotorParams):
        return RotorModel(params)
    raise TypeError(
        f"{caller}: {name} must be RotorParams or an FERotor, got {type(params).__name__}"
    )


def each_member(params, shape: tuple[int, ...], quantity, *batched):
    """`quantity(model, *args)` of each member's model, shape `shape` followed by the
    quantity's own axes: `params` is a model or `RotorParams` batched along the leading
    `shape` axes of every leaf (a sweep's or a batched response's `params`), each member's
    model is `as_model` of its slice; `batched`: arrays with the same leading axes, each
    member's slices passed as `args`. Asks each member rather than the batch, since a
    model's quantity need not broadcast (an `FERotor`'s `omega_bar` is an eigenvalue of its
    matrices)."""
    size = int(np.prod(shape, dtype=int))

    def flat(a):
        return jnp.reshape(a, (size,) + jnp.shape(a)[len(shape) :])

    # The leaves every member has alike enter unbatched, so that what depends on them alone
    # (an FERotor's omega_bar: an eigenproblem of M and K) is computed once, not per member.
    # `shared`: those leaves' first member, None elsewhere; `varying`: the others.
    shared = jax.tree.map(lambda a: _first_if_alike(a, len(shape)), params)
    varies = jax.tree.map(lambda first: first is None, shared, is_leaf=lambda x: x is None)
    varying = eqx.filter(params, varies)
    args = (jax.tree.map(flat, varying), tuple(flat(b) for b in batched))
    if not jax.tree_util.tree_leaves(args):
        one = quantity(as_model(shared))
        values = jnp.broadcast_to(one, (size,) + jnp.shape(one))
    else:
        values = jax.vmap(lambda v, b: quantity(as_model(eqx.combine(v, shared)), *b))(*args)
    return jnp.reshape(values, shape + jnp.shape(values)[1:])


def _first_if_alike(a, lead: int):
    """A concrete leaf's first member where every member (its leading `lead` axes) has the
    same value, else None (and for a traced leaf)."""
    if isinstance(a, jax.core.Tracer):
        return None
    value = np.asarray(a)
    if value.size == 0:
        return None
    first = value[(0,) * lead]
    # A broadcast view (a sweep's members) is alike by its strides, without a comparison.
    if all(stride == 0 for stride in value.strides[:lead]):
        return first
    same = value == first
    if np.issubdtype(value.dtype, np.floating):
        same = same & (np.signbit(value) == np.signbit(first))  # -0.0 is not 0.0 here
    return first if bool(np.all(same)) else None


def each_omega_bar(params, shape: tuple[int, ...]):
    r"""The reference frequency $\bar\omega_n$ (rad/s) of each member's model, shape
    `shape` (`each_member` of `omega_bar`): what a batched result's `speed_ratio` divides
    by."""
    return each_member(params, shape, lambda model: model.omega_bar)
