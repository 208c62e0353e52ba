r"""A rub: a contact law at one node against a stator, rigid or flexible.

The clearance circle is centred at the stator's centre $o + u_s$: the offset
$o = (o_x, o_y)$ (m) of its rest position, plus a flexible stator's displacement $u_s$.
The law (`rotorjax._model._contact`) acts on the node's displacement and velocity relative
to that centre, $w = u - u_s - o$, $w' = u' - u_s'$, with the clearance `delta`, the
stiffness `kc` and the friction `mu`; its force $f_c(w, w')$ acts on the node and $-f_c$ on
the stator.

A flexible stator (`Stator`) is a mass $m_s$ on springs $k_{sx}, k_{sy}$ and dampers
$c_{sx}, c_{sy}$ to the ground, without gravity ($u_s$ from its rest position):
$m_s \ddot u_s + c_s \dot u_s + k_s u_s = -f_c$ per direction, in $\tau = n t$
$u_s'' = [(-f_c - k_s u_s)/n^2 - c_s u_s'/n] / m_s$; its four states
$(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ are the element's own.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from ..._custom_types import Array, Float, Scalar, State
from .._contact import AbstractContact
from .._entries import file_root
from .._interface import CLEARANCE, CONTACT_STIFFNESS, FRICTION, Parameter
from .._params import ParameterError
from ._base import AbstractElement
from ._checks import check_name, check_node, check_offset, check_scalar

RUB_PARAMETERS = {
    "kc": Parameter("kc", unit="N/m", role=CONTACT_STIFFNESS),
    "mu": Parameter("mu", role=FRICTION),
    "delta": Parameter("delta", 0.0, True, unit="m", role=CLEARANCE),
}
"""A rub's parameters, with the roles (`Parameter.role`) that identify reads."""
STATOR_PARAMETERS = {
    "stator_mass": Parameter("stator_mass", 0.0, True, unit="kg", fit=False),
    "stator_kx": Parameter("stator_kx", 0.0, True, unit="N/m", fit=False),
    "stator_ky": Parameter("stator_ky", 0.0, True, unit="N/m", fit=False),
    "stator_cx": Parameter("stator_cx", unit="N s/m", fit=False),
    "stator_cy": Parameter("stator_cy", unit="N s/m", fit=False),
}
"""A flexible stator's parameters, as a `Rub` names them (`Stator`'s fields)."""


@file_root
class Stator(eqx.Module):
    """A flexible stator: a mass on springs and dampers to the ground (module docstring).

    **Arguments:** `mass` (kg, > 0), `kx`, `ky` (N/m, > 0), `cx`, `cy` (N s/m, >= 0,
    default 0). A `ParameterError` naming the rotor's field (`stator_mass`, ...) for a
    value out of range."""

    mass: Scalar
    kx: Scalar
    ky: Scalar
    cx: Scalar
    cy: Scalar

    def __init__(self, mass, kx, ky, cx=0.0, cy=0.0):
        self.mass = check_scalar("stator_mass", mass, strict=True)
        self.kx = check_scalar("stator_kx", kx, strict=True)
        self.ky = check_scalar("stator_ky", ky, strict=True)
        self.cx = check_scalar("stator_cx", cx, strict=False)
        self.cy = check_scalar("stator_cy", cy, strict=False)

    def rates(self, own, force, speed):
        r"""$d/d\tau$ of $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ (`own`) under the contact force
        `force` $= (f_{cx}, f_{cy})$ (N) on the rotor at speed `speed` (rad/s)."""
        sx, vx, sy, vy = own[0], own[1], own[2], own[3]
        n, m = speed, self.mass
        ax = ((-force[0] - self.kx * sx) / n**2 - self.cx * vx / n) / m
        ay = ((-force[1] - self.ky * sy) / n**2 - self.cy * vy / n) / m
        return jnp.stack([vx, ax, vy, ay])


class Rub(AbstractElement):
    r"""A rub at one node (module docstring): `rotorjax.Rub(node, delta, kc, mu)`.

    **Arguments:**

    - `node`: the node whose $x, y$ meet the stator (checked against the rotor's nodes by
      `FERotor`).
    - `delta`: the radial clearance (m, > 0); `kc`: the contact stiffness (N/m, >= 0);
      `mu`: the friction coefficient (>= 0).
    - `contact`: the rub's contact law (`AbstractContact`); None (default): the law the
      analysis is given (`simulate(..., contact=...)`, `HardContact()` by default), so that
      `compare_contact_laws` and the CLI's `--contact` choose it.
    - `stator`: a flexible `Stator`, or None (default) for a rigid one.
    - `stator_offset`: the stator's centre $(o_x, o_y)$ (m) at rest; default (0, 0).
    - `name`: the name that prefixes the rub's parameters in a rotor with several elements
      (`"seal_1.kc"`); default `f"rub_{node}"`.

    **Raises:** `ParameterError` naming the argument for a value out of range.
    """

    delta: Scalar
    kc: Scalar
    mu: Scalar
    stator_offset: Float[Array, "2"]
    stator: Stator | None
    contact: AbstractContact | None
    node: int = eqx.field(static=True)
    name: str = eqx.field(static=True)

    def __init__(
        self,
        node: int,
        delta,
        kc,
        mu,
        contact=None,
        stator=None,
        stator_offset=(0.0, 0.0),
        name=None,
    ):
        self.node = check_node("Rub", node)
        self.delta = check_scalar("delta", delta, strict=True)
        self.kc = check_scalar("kc", kc, strict=False)
        self.mu = check_scalar("mu", mu, strict=False)
        if contact is not None and not isinstance(contact, AbstractContact):
            raise ParameterError(
                "contact", f"Rub: contact must be an AbstractContact or None, got {contact!r}"
            )
        self.contact = contact
        if stator is not None and not isinstance(stator, Stator):
            raise ParameterError(
                "stator", f"Rub: stator must be a Stator(mass, kx, ky) or None, got {stator!r}"
            )
        self.stator = stator
        self.stator_offset = check_offset(stator_offset)
        self.name = check_name("Rub", name, f"rub_{self.node}", "seal_1")

    @property
    def parameters(self) -> dict[str, Parameter]:
        out = dict(RUB_PARAMETERS)
        if self.stator is not None:
            out.update(STATOR_PARAMETERS)
        return out

    def parameter(self, name: str) -> Scalar:
        if name in RUB_PARAMETERS:
            return getattr(self, name)
        if self.stator is not None and name in STATOR_PARAMETERS:
            return getattr(self.stator, name.removeprefix("stator_"))
        raise KeyError(name)

    @property
    def state_size(self) -> int:
        return 0 if self.stator is None else 4

    @property
    def clearance(self) -> Scalar:
        return self.delta

    def law(self, contact: AbstractContact) -> AbstractContact:
        return contact if self.contact is None else self.contact

    def own_law(self) -> AbstractContact | None:
        return self.contact

    def file_arrays(self) -> dict:
        """Its parameters' leaves and the stator's offset."""
        return {**super().file_arrays(), "stator_offset": self.stator_offset}

    def relative(self, node_state: State, own) -> State:
        r"""$(w_x, w_x', w_y, w_y')$: the node's relative to the stator's centre."""
        out = node_state
        if self.stator is not None:
            out = out - own
        ox, oy = self.stator_offset[0], self.stator_offset[1]
        return out - jnp.stack([ox, jnp.zeros_like(ox), oy, jnp.zeros_like(oy)])

    def force(self, relative: State, own, contact: AbstractContact, speed: Scalar):
        ux, vx, uy, vy = relative[0], relative[1], relative[2], relative[3]
        n = speed
        fx, fy = self.law(contact).force(
            ux, uy, self.kc, self.mu, self.delta, vx=n * vx, vy=n * vy, speed=n
        )
        rates = None if self.stator is None else self.stator.rates(own, jnp.stack([fx, fy]), n)
        return fx, fy, rates

    def switching(self, relative: State, contact: AbstractContact):
        r"""The law's switching function at the relative displacement and its
        $\tau$-derivative, or None for a smooth law."""
        law = self.law(contact)
        if law.switching(jnp.zeros(()), jnp.zeros(()), self.delta) is None:
            return None
        ux, vx, uy, vy = relative[0], relative[1], relative[2], relative[3]

        def g(ux, uy):
            return law.switching(ux, uy, self.delta)

        return jax.jvp(g, (ux, uy), (vx, vy))

    @property
    def centre(self):
        return self.stator_offset

    def compliance(self):
        r"""The stator's $\mathrm{diag}(1/k_{sx}, 1/k_{sy})$ (m/N), zero for a rigid one."""
        if self.stator is None:
            return jnp.zeros((2, 2))
        return jnp.diag(jnp.stack([1.0 / self.stator.kx, 1.0 / self.stator.ky]))

    def static_force(self, ux, uy, contact: AbstractContact, speed=None):
        return self.law(contact).force(ux, uy, self.kc, self.mu, self.delta)

    def static_states(self, force):
        if self.stator is None:
            return jnp.zeros(0)
        sx, sy = -force[0] / self.stator.kx, -force[1] / self.stator.ky
        return jnp.stack([sx, jnp.zeros_like(sx), sy, jnp.zeros_like(sy)])
