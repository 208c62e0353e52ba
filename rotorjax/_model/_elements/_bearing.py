r"""A plain journal bearing: the short-bearing (Ocvirk) oil film with Gümbel cavitation.

The journal, of radius $R = D/2$, turns at $\omega$ in a bore of radial clearance $c$ and
length $L$ filled with oil of viscosity $\eta$. With the journal's centre at $(x, y)$ from
the bore's and moving at $(\dot x, \dot y)$, the film is $h(\theta) = c - x\cos\theta -
y\sin\theta$ at the angle $\theta$ from the $x$ axis. Without the circumferential pressure
gradient (a short bearing, $L/D \lesssim 1$) and with $p = 0$ at both ends, Reynolds's
equation $\partial_z(h^3 \partial_z p) = 12\eta\,G(\theta)$, $G = \tfrac{\omega}{2}
\partial_\theta h + \partial_t h = A\cos\theta + B\sin\theta$,
$A = -\tfrac{\omega}{2} y - \dot x$, $B = \tfrac{\omega}{2} x - \dot y$, gives
$p = 6\eta G (z^2 - L^2/4)/h^3$, and over the length $P(\theta) = -\eta L^3 G/h^3$.
Gümbel's (half-Sommerfeld) condition keeps the positive part: the film carries load where
$G < 0$, a half circle that turns with the squeeze term. The force on the journal is

$$ (f_x, f_y) = -R \int_0^{2\pi} \max(P, 0)\,(\cos\theta, \sin\theta)\,d\theta. $$

In closed form: in the frame of the line of centres ($\psi = \theta - \phi$, $\phi$ the
journal's angle, $\varepsilon = e/c$), $G = a\cos\psi + b\sin\psi$ and the load-carrying
arc is $\psi \in (\beta + \pi/2, \beta + 3\pi/2)$, $\beta = \operatorname{atan2}(b, a)$;

$$ f_r = K (a I_{cc} + b I_{sc}), \quad f_t = K (a I_{sc} + b I_{ss}), \quad
K = \frac{\eta R L^3}{c^3}, $$

with $I_{cc}, I_{sc}, I_{ss}$ the integrals of $\cos^2\psi$, $\sin\psi\cos\psi$,
$\sin^2\psi$ over $(1 - \varepsilon\cos\psi)^3$ on the arc, elementary after Sommerfeld's
substitution (the eccentric-to-true-anomaly map of Kepler's orbit, continuous in $\psi$):
$\int \cos^2\psi\,w^{-3} = (1-\varepsilon^2)^{-5/2} [(\varepsilon^2 + \tfrac12)\nu +
2\varepsilon\sin\nu + \tfrac14\sin 2\nu]$, $\int \sin^2\psi\,w^{-3} =
(1-\varepsilon^2)^{-3/2}[\nu/2 - \tfrac14\sin 2\nu]$, $\int \sin\psi\cos\psi\,w^{-3} =
-\cos^2\psi/(2w^2)$, $w = 1 - \varepsilon\cos\psi$. For the journal at rest in the bore
this is Ocvirk's result: $f_r = -\eta\omega R L^3 \varepsilon^2 / (c^2 (1-\varepsilon^2)^2)$
along the line of centres, $f_t = \pi\eta\omega R L^3 \varepsilon / (4 c^2
(1-\varepsilon^2)^{3/2})$ across it, the attitude angle $\tan\psi_a =
\pi\sqrt{1-\varepsilon^2}/(4\varepsilon)$.

The force is continuously differentiable in the journal's position and velocity: the
pressure vanishes at both ends of the arc, so the moving ends add nothing, and at the
centre, where the arc's direction is undefined, the force is linear to first order,
$\tfrac{\pi}{2} K (A, B)$, whatever the arc. It is undefined at and beyond the clearance
($\varepsilon \ge 1$): a solve stops before it (`JournalBearing.divergence_bound`).

`JournalBearing.coefficients` linearises the film about the journal's static equilibrium
under a load: the stiffness and damping coefficients $f = -K u - C \dot u$ by automatic
differentiation of the force, the coefficients of Friswell et al. (2010, section 5.5).
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ..._custom_types import Array, Bool, Float, Scalar, State
from .._contact import AbstractContact
from .._interface import Parameter
from .._params import ParameterError, concrete_value
from ._base import AbstractElement
from ._checks import as_real, check_name, check_node, check_scalar

OWNER = "JournalBearing"
MAX_LENGTH_RATIO = 1.0
"""The largest L/D the short-bearing theory is accepted for."""
MAX_ECCENTRICITY = 0.99
r"""The eccentricity ratio $e/c$ at which a solve stops as diverged: the film is then 1 %
of the clearance, where a real journal touches its bore."""

BEARING_PARAMETERS = {
    "viscosity": Parameter("viscosity", 0.0, True, unit="Pa s"),
    "clearance": Parameter("clearance", 0.0, True, unit="m"),
    "diameter": Parameter("diameter", 0.0, True, unit="m", fit=False),
    "length": Parameter("length", 0.0, True, unit="m", fit=False),
}
"""A journal bearing's parameters."""


def _safe_norm(x, y):
    """$\\sqrt{x^2 + y^2}$, with 0 (not NaN) as its derivative at the origin."""
    square = x * x + y * y
    positive = square > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, square, 1.0)), 0.0)


def _true_anomaly(psi, eps):
    r"""Sommerfeld's angle $\nu(\psi)$, $\cos\nu = (\cos\psi - \varepsilon)/(1 -
    \varepsilon\cos\psi)$, continuous in $\psi$: $\nu = \psi + 2\arctan(b\sin\psi / (1 -
    b\cos\psi))$, $b = \varepsilon/(1 + \sqrt{1 - \varepsilon^2}) < 1$."""
    b = eps / (1.0 + jnp.sqrt(1.0 - eps * eps))
    return psi + 2.0 * jnp.arctan(b * jnp.sin(psi) / (1.0 - b * jnp.cos(psi)))


def short_bearing_force(x, y, vx, vy, speed, diameter, length, clearance, viscosity):
    r"""The film force $(f_x, f_y)$ (N) on a journal at $(x, y)$ (m) from the bore's centre,
    moving at $(\dot x, \dot y)$ (m/s) and turning at `speed` $\omega$ (rad/s): the short
    bearing with Gümbel cavitation in closed form (module docstring). NaN at and beyond the
    clearance. Traceable and differentiable."""
    R, c = 0.5 * diameter, clearance
    scale = viscosity * R * length**3 / c**3
    A = -0.5 * speed * y - vx
    B = 0.5 * speed * x - vy
    e = _safe_norm(x, y)
    centred = e == 0
    e_safe = jnp.where(centred, 1.0, e)
    cphi = jnp.where(centred, 1.0, x / e_safe)
    sphi = jnp.where(centred, 0.0, y / e_safe)
    eps = e / c
    a = A * cphi + B * sphi
    b = -A * sphi + B * cphi
    still = (a == 0) & (b == 0)
    beta = jnp.arctan2(jnp.where(still, 0.0, b), jnp.where(still, 1.0, a))
    start = beta + 0.5 * math.pi
    end = start + math.pi
    root = jnp.sqrt(1.0 - eps * eps)

    def cos_cos(psi):
        nu = _true_anomaly(psi, eps)
        primitive = (eps * eps + 0.5) * nu + 2.0 * eps * jnp.sin(nu) + 0.25 * jnp.sin(2.0 * nu)
        return primitive / root**5

    def sin_sin(psi):
        nu = _true_anomaly(psi, eps)
        return (0.5 * nu - 0.25 * jnp.sin(2.0 * nu)) / root**3

    def sin_cos(psi):
        return -(jnp.cos(psi) ** 2) / (2.0 * (1.0 - eps * jnp.cos(psi)) ** 2)

    i_cc = cos_cos(end) - cos_cos(start)
    i_ss = sin_sin(end) - sin_sin(start)
    i_sc = sin_cos(end) - sin_cos(start)
    radial = scale * (a * i_cc + b * i_sc)
    tangential = scale * (a * i_sc + b * i_ss)
    fx = radial * cphi - tangential * sphi
    fy = radial * sphi + tangential * cphi
    return fx, fy


class JournalBearing(AbstractElement):
    r"""A plain journal bearing at one node: the short-bearing film with Gümbel cavitation
    (module docstring), `rotorjax.JournalBearing(node, diameter, length, clearance,
    viscosity)`.

    **Arguments:**

    - `node`: the node of the journal (checked against the rotor's nodes by `FERotor`).
    - `diameter` $D$, `length` $L$ (m, > 0, $L/D \le$ `MAX_LENGTH_RATIO`), `clearance`
      $c$ (the radial clearance, m, > 0), `viscosity` $\eta$ (Pa s, > 0).
    - `name`: the name that prefixes its parameters in a rotor with several elements
      (`"bearing_0.viscosity"`); default `f"bearing_{node}"`.

    The bore is centred at the node's rest position, (0, 0).

    **Raises:** `ParameterError` naming the argument for a value out of range.
    """

    diameter: Scalar
    length: Scalar
    radial_clearance: Scalar
    viscosity: Scalar
    node: int = eqx.field(static=True)
    name: str = eqx.field(static=True)

    def __init__(self, node: int, diameter, length, clearance, viscosity, name=None):
        self.node = check_node(OWNER, node)
        self.diameter = check_scalar("diameter", diameter, strict=True, owner=OWNER)
        self.length = check_scalar("length", length, strict=True, owner=OWNER)
        self.radial_clearance = check_scalar("clearance", clearance, strict=True, owner=OWNER)
        self.viscosity = check_scalar("viscosity", viscosity, strict=True, owner=OWNER)
        ratio = concrete_value(self.length / self.diameter)
        if ratio is not None and float(ratio) > MAX_LENGTH_RATIO:
            raise ParameterError(
                "length",
                f"JournalBearing: length / diameter must be <= {MAX_LENGTH_RATIO} (the short-"
                f"bearing theory), got {float(ratio):.4g}",
            )
        self.name = check_name(OWNER, name, f"bearing_{self.node}", "bearing_1")

    @property
    def parameters(self) -> dict[str, Parameter]:
        return dict(BEARING_PARAMETERS)

    def parameter(self, name: str) -> Scalar:
        if name == "clearance":
            return self.radial_clearance
        if name in BEARING_PARAMETERS:
            return getattr(self, name)
        raise KeyError(name)

    @property
    def clearance(self) -> Scalar:
        return self.radial_clearance

    def divergence_bound(self, static) -> Scalar:
        """`MAX_ECCENTRICITY` times the clearance (m), whatever the static deflection
        `static`: the film force has no value at the clearance."""
        return MAX_ECCENTRICITY * self.radial_clearance

    def start_bound(self, static) -> Scalar:
        """`divergence_bound`: any start inside the bore is a journal's."""
        return self.divergence_bound(static)

    def film_force(self, ux, uy, vx, vy, speed):
        """The film force `(fx, fy)` (N) at the journal's displacement `(ux, uy)` (m) and
        velocity `(vx, vy)` (m/s, time derivatives) at `speed` (rad/s)
        (`short_bearing_force`)."""
        return short_bearing_force(
            ux,
            uy,
            vx,
            vy,
            speed,
            self.diameter,
            self.length,
            self.radial_clearance,
            self.viscosity,
        )

    def coefficients(self, load, speed) -> "BearingCoefficients":
        r"""The film linearised about the journal's static equilibrium under `load` $W$ (N,
        > 0, along $-y$: the rotor's weight on this bearing) at `speed` $\omega$ (rad/s,
        > 0; an array of speeds gives one set a speed): `BearingCoefficients`.

        The equilibrium solves $f(u, 0) = (0, W)$ by Newton's method (optimistix) from
        Ocvirk's steady solution; the coefficients are $K = -\partial f/\partial u$,
        $C = -\partial f/\partial \dot u$ there, by forward-mode differentiation. Traceable;
        a failed solve is `ok` False, not an error."""
        load = check_scalar("load", load, strict=True, owner=OWNER)
        speed = as_real("speed", speed, "a shaft speed > 0 (rad/s) or an array of them", OWNER)
        concrete = concrete_value(speed)
        if concrete is not None and not np.all(np.isfinite(concrete) & (concrete > 0)):
            raise ParameterError(
                "speed", f"JournalBearing: speed must be > 0 (rad/s), got {concrete}"
            )
        if jnp.ndim(speed) > 0:
            return jax.vmap(lambda w: self.coefficients(load, w))(speed)
        return _coefficients(self, load, speed)

    def force(self, relative: State, own, contact: AbstractContact, speed: Scalar):
        ux, vx, uy, vy = relative[0], relative[1], relative[2], relative[3]
        n = speed
        fx, fy = self.film_force(ux, uy, n * vx, n * vy, n)
        return fx, fy, None

    def static_force(self, ux, uy, contact: AbstractContact, speed=None):
        """The film force at rest at `(ux, uy)`: the journal still, turning at `speed`
        (rad/s), which a fluid film needs (`TypeError` without it)."""
        if speed is None:
            raise TypeError(
                "JournalBearing: the static equilibrium of an oil film depends on the shaft "
                "speed: give the analysis a speed (x0='equilibrium' at that speed)"
            )
        zero = jnp.zeros_like(ux)
        return self.film_force(ux, uy, zero, zero, speed)

    def static_support(self, speed) -> Scalar:
        r"""The film's stiffness scale at `speed`, $\eta\omega R L^3/c^3$ (N/m): a support for
        a structure that only its bearings hold."""
        R = 0.5 * self.diameter
        return self.viscosity * speed * R * self.length**3 / self.radial_clearance**3

    def static_start(self, static):
        """The structure's static deflection `static`, brought within half the clearance:
        the film's force has no value beyond the clearance."""
        r = jnp.hypot(static[0], static[1])
        limit = 0.5 * self.radial_clearance
        return static * jnp.where(r > limit, limit / jnp.where(r > 0, r, 1.0), 1.0)


class BearingCoefficients(eqx.Module):
    r"""A journal bearing linearised about its static equilibrium
    (`JournalBearing.coefficients`), ROSS's convention $f = -K u - C \dot u$ in $(x, y)$.

    - `speed` (rad/s), `load` (N, along $-y$).
    - `position`: the journal's $(x, y)$ (m) from the bore's centre; `eccentricity`: $e/c$;
      `attitude_angle`: the angle (rad) from the load's line to the journal's, in the sense
      of rotation.
    - `sommerfeld`: $S = (\eta N L D / W)(R/c)^2$, $N$ the speed in rev/s;
      `modified_sommerfeld`: Ocvirk's number $\eta \omega D L^3 / (8 c^2 W)$.
    - `stiffness`, `damping`: $K$ (N/m) and $C$ (N s/m), (2, 2), rows $(f_x, f_y)$.
    - `ok`: whether Newton's method converged (the relative force residual below 1e-10).
    """

    speed: Scalar
    load: Scalar
    position: Float[Array, "2"]
    eccentricity: Scalar
    attitude_angle: Scalar
    sommerfeld: Scalar
    modified_sommerfeld: Scalar
    stiffness: Float[Array, "2 2"]
    damping: Float[Array, "2 2"]
    ok: Bool[Array, ""]


def ocvirk_load(eps, speed, diameter, length, clearance, viscosity):
    r"""The load (N) a short bearing carries with the journal at rest at the eccentricity
    ratio `eps`: $\frac{\eta\omega R L^3}{c^2} \frac{\varepsilon}{(1-\varepsilon^2)^2}
    \sqrt{\varepsilon^2 + \pi^2 (1 - \varepsilon^2)/16}$, increasing from 0 to infinity."""
    R = 0.5 * diameter
    scale = viscosity * speed * R * length**3 / clearance**2
    s = 1.0 - eps * eps
    return scale * eps / s**2 * jnp.sqrt(eps * eps + math.pi**2 * s / 16.0)


def _ocvirk_start(bearing, load, speed):
    """Ocvirk's steady solution for `load` at `speed`: the eccentricity ratio by bisection
    of `ocvirk_load` (60 halvings of (0, 1)), and the position it gives."""
    geometry = (bearing.diameter, bearing.length, bearing.radial_clearance, bearing.viscosity)

    def halve(_, bracket):
        low, high = bracket
        mid = 0.5 * (low + high)
        below = ocvirk_load(mid, speed, *geometry) < load
        return jnp.where(below, mid, low), jnp.where(below, high, mid)

    low, high = jax.lax.fori_loop(0, 60, halve, (jnp.zeros(()), jnp.ones(())))
    eps = 0.5 * (low + high)
    attitude = jnp.arctan2(math.pi * jnp.sqrt(1.0 - eps * eps), 4.0 * eps)
    c = bearing.radial_clearance
    return eps * c * jnp.stack([jnp.sin(attitude), -jnp.cos(attitude)])


@eqx.filter_jit
def _coefficients(bearing, load, speed):
    c = bearing.radial_clearance

    def residual(u_scaled, _):
        u = u_scaled * c
        fx, fy = bearing.film_force(u[0], u[1], 0.0, 0.0, speed)
        return jnp.stack([fx, fy - load]) / load

    start = _ocvirk_start(bearing, load, speed) / c
    sol = optx.root_find(
        residual, optx.Newton(rtol=1e-13, atol=1e-13), start, max_steps=50, throw=False
    )
    u = sol.value * c
    worst = jnp.max(jnp.abs(residual(sol.value, None)))
    ok = (sol.result == optx.RESULTS.successful) & (worst < 1e-10) & (jnp.hypot(*u) < c)

    def film(state):
        return jnp.stack(bearing.film_force(state[0], state[1], state[2], state[3], speed))

    jac = jax.jacfwd(film)(jnp.concatenate([u, jnp.zeros(2)]))
    R, D, L = 0.5 * bearing.diameter, bearing.diameter, bearing.length
    eta = bearing.viscosity
    return BearingCoefficients(
        speed=speed,
        load=load,
        position=u,
        eccentricity=jnp.hypot(u[0], u[1]) / c,
        attitude_angle=jnp.arctan2(u[0], -u[1]),
        sommerfeld=eta * speed / (2.0 * math.pi) * L * D / load * (R / c) ** 2,
        modified_sommerfeld=eta * speed * D * L**3 / (8.0 * c**2 * load),
        stiffness=-jac[:, :2],
        damping=-jac[:, 2:],
        ok=ok,
    )
