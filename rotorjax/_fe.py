r"""A finite-element rotor with a rub at one node: the linear lateral dynamics

$$M \ddot q + (C + n G)\,\dot q + K q = f_u(t) + f_g + f_c(q, \dot q)$$

of any rotor, as an `AbstractModel` (`rotorjax._vector_field`) that `simulate` integrates.

Degrees of freedom: 4 per node, in the order $(x, y, \alpha, \beta)$ (ROSS's order without the
axial and torsional ones), node $k$ at rows $4k, \dots, 4k+3$. A one-node rotor may instead
be given 2x2 matrices: only $(x, y)$, the Jeffcott rotor (`RotorParams`) as a special case.

Forces: the unbalance $m_e n^2 (\cos(nt + \varphi), \sin(nt + \varphi))$ at each node of
`imbalance` (`m_e` in kg m, $\varphi$ in rad); gravity $-g$ along $y$ on the whole mass,
$f_g = -g M e_y$ ($e_y$ one at every $y$ DOF: a rigid unit translation, so lumped and
consistent mass matrices alike give the weight); the contact law's force (`rotorjax._contact`)
at the rub node's $x, y$ with the clearance `delta`, stiffness `kc` and friction `mu`, the
same names and units as `RotorParams`.

Time: as for the paper's rotor, $\tau = n t$ and primes $d/d\tau$ (`VectorField`); dividing
by $n^2$, the state $z = (q, q')$ obeys

$$q'' = M^{-1}\Big[\frac{f_g + f_c - K q}{n^2} - \Big(\frac{C}{n} + G\Big) q'
        + \sum_{\text{imbalance}} m_e \big(\cos(\tau + \varphi), \sin(\tau + \varphi)\big)
        \Big],$$

the unbalance entering at its node's $x, y$ rows; $M^{-1}$ is formed once per solve
(from the Cholesky factor of $M$), outside the integrator's loop.

The output map (`FERotor.output`) gives the rub node's $(u_x, u_x', u_y, u_y')$, the four
columns that `Response` keeps and every analysis reads.
"""

import copy

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractContact, HardContact
from ._custom_types import Array, Float, Scalar, State
from ._params import ParameterError, concrete_value
from ._statics import condensed_equilibrium_solve
from ._vector_field import DIVERGENCE_CLEARANCES, DIVERGENCE_STATIC, AbstractModel, sincos

Matrix = Float[Array, "dofs dofs"]

_SYMMETRY_RTOL = 1e-10


def _matrix(name: str, value, shape=None) -> Matrix:
    """`value` as a finite float64 square matrix (of `shape` when given)."""
    a = jnp.asarray(value, dtype=jnp.float64)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (shape is not None and a.shape != shape):
        want = f"shape {shape}" if shape is not None else "a square matrix"
        raise ParameterError(name, f"FERotor: {name} must be {want}, got shape {a.shape}")
    v = concrete_value(a)
    if v is not None and not np.all(np.isfinite(v)):
        raise ParameterError(name, f"FERotor: {name} must be finite, got non-finite entries")
    return a


def _check_symmetric(name: str, a: Matrix) -> None:
    v = concrete_value(a)
    if v is None:
        return
    scale = max(float(np.max(np.abs(v))), np.finfo(float).tiny)
    asymmetry = float(np.max(np.abs(v - v.T)))
    if asymmetry > _SYMMETRY_RTOL * scale:
        raise ParameterError(
            name,
            f"FERotor: {name} must be symmetric (|{name} - {name}^T| <= {_SYMMETRY_RTOL:g} "
            f"max|{name}|), got an asymmetry of {asymmetry:.3g} against max|{name}| = {scale:.3g}",
        )


def _check_positive_definite(name: str, a: Matrix) -> None:
    v = concrete_value(a)
    if v is None:
        return
    lowest = float(np.min(np.linalg.eigvalsh(v)))
    if not lowest > 0:
        raise ParameterError(
            name,
            f"FERotor: {name} must be positive definite (every eigenvalue > 0), got a lowest "
            f"eigenvalue of {lowest:.3g}",
        )


def _check_scalar(name: str, value, strict: bool) -> Scalar:
    a = jnp.asarray(value, dtype=jnp.float64)
    if a.ndim != 0:
        raise ParameterError(name, f"FERotor: {name} must be one number, got shape {a.shape}")
    v = concrete_value(a)
    bound = "> 0" if strict else ">= 0"
    if v is not None and not (np.isfinite(v) and (v > 0 if strict else v >= 0)):
        raise ParameterError(name, f"FERotor: {name} must be finite and {bound}, got {float(v)}")
    return a


def _check_node(name: str, node, nodes: int) -> int:
    """`node` as a node index in [0, `nodes` - 1], or a `ParameterError` naming `name`."""
    if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
        raise ParameterError(name, f"FERotor: {name} must be an integer, got {node!r}")
    if not 0 <= node < nodes:
        raise ParameterError(
            name,
            f"FERotor: {name} must be in [0, {nodes - 1}] (the rotor has {nodes} nodes), "
            f"got {node}",
        )
    return int(node)


def _imbalance_arrays(imbalance, nodes: int):
    """`{node: (m_e, phase)}` as (nodes tuple, m_e array, phase array), checked."""
    if not isinstance(imbalance, dict):
        raise ParameterError(
            "imbalance",
            f"FERotor: imbalance must be a dict {{node: (m_e, phase)}} (kg m, rad), got "
            f"{type(imbalance).__name__}",
        )
    keys, masses, phases = [], [], []
    for node, value in sorted(imbalance.items()):
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            raise ParameterError(
                "imbalance", f"FERotor: imbalance's nodes must be integers, got {node!r}"
            )
        if not 0 <= node < nodes:
            raise ParameterError(
                "imbalance",
                f"FERotor: imbalance's node must be in [0, {nodes - 1}] (the rotor has {nodes} "
                f"nodes), got {node}",
            )
        if np.shape(value) != (2,):
            raise ParameterError(
                "imbalance", f"FERotor: imbalance[{node}] must be (m_e, phase), got {value!r}"
            )
        keys.append(int(node))
        masses.append(_check_scalar(f"imbalance[{node}] m_e", value[0], strict=False))
        phases.append(jnp.asarray(value[1], dtype=jnp.float64))
    stack = jnp.stack if keys else (lambda _: jnp.zeros(0))
    return tuple(keys), stack(masses), stack(phases)


class FERotor(AbstractModel):
    r"""A finite-element rotor with a rub at one node (module docstring: the equations).

    **Arguments:**

    - `M`, `K`: the mass (kg, kg m^2) and stiffness (N/m, N m/rad) matrices, symmetric, of
      shape (4 N, 4 N) for N nodes in the DOF order $(x, y, \alpha, \beta)$ per node, or
      (2, 2) for one node with $(x, y)$ only (the Jeffcott rotor); M positive definite.
    - `C`: the damping matrix (N s/m), same shape; None for none.
    - `G`: the gyroscopic matrix, skew-symmetric, multiplied by the speed $n$ (rad/s);
      None for none.
    - `rub_node`: the node whose $x, y$ meet the stator, in [0, N - 1].
    - `delta`: the radial clearance (m) at the rub node; `kc`: the contact stiffness
      (N/m); `mu`: the friction coefficient (as `RotorParams`).
    - `imbalance`: `{node: (m_e, phase)}`, the unbalance at each node (kg m) and its
      direction at $\tau = 0$ (rad); default none.
    - `g`: gravitational acceleration (m/s^2) along $-y$; default 0 (no gravity).
    - `probe_node`: the node whose $(u_x, u_x', u_y, u_y')$ the analyses read (`output`);
      default None, the rub node. `observed_at(node)` gives a copy observed elsewhere.

    Speeds: `speed_ratio` is relative to `omega_bar`, the lowest undamped natural frequency
    of the non-rotating rotor without contact.

    **Analyses that accept it:** `simulate` (its `Response` holds the observed
    node's $(u_x, u_x', u_y, u_y')$; its `final_state` is the whole state $(q, q')$, from
    which a later `simulate(..., x0=...)` continues), `x0="equilibrium"`, `Response.at`,
    `sweep` (speed and the scalar fields), `lyapunov`, `classify`, `save`/`load` and the
    figures of a `Response` or `Sweep`.
    """

    M: Matrix
    K: Matrix
    C: Matrix
    G: Matrix
    delta: Scalar
    kc: Scalar
    mu: Scalar
    imbalance_mass: Float[Array, " unbalances"]
    imbalance_phase: Float[Array, " unbalances"]
    g: Scalar
    rub_node: int = eqx.field(static=True)
    imbalance_nodes: tuple = eqx.field(static=True)
    probe_node: int | None = eqx.field(static=True)

    def __init__(
        self,
        M,
        K,
        C=None,
        G=None,
        *,
        rub_node: int,
        delta,
        kc,
        mu,
        imbalance: dict | None = None,
        g: float = 0.0,
        probe_node: int | None = None,
    ):
        self.M = _matrix("M", M)
        dofs = self.M.shape[0]
        if dofs != 2 and dofs % 4 != 0:
            raise ParameterError(
                "M",
                f"FERotor: M must be (4 N, 4 N) for N nodes with DOFs (x, y, alpha, beta), or "
                f"(2, 2) for one node with (x, y), got shape {self.M.shape}",
            )
        self.K = _matrix("K", K, self.M.shape)
        zero = jnp.zeros_like(self.M)
        self.C = zero if C is None else _matrix("C", C, self.M.shape)
        self.G = zero if G is None else _matrix("G", G, self.M.shape)
        for name in ("M", "K"):
            _check_symmetric(name, getattr(self, name))
        _check_positive_definite("M", self.M)
        nodes = 1 if dofs == 2 else dofs // 4
        self.rub_node = int(_check_node("rub_node", rub_node, nodes))
        self.probe_node = (
            None if probe_node is None else _check_node("probe_node", probe_node, nodes)
        )
        self.delta = _check_scalar("delta", delta, strict=True)
        self.kc = _check_scalar("kc", kc, strict=False)
        self.mu = _check_scalar("mu", mu, strict=False)
        self.g = _check_scalar("g", g, strict=False)
        self.imbalance_nodes, self.imbalance_mass, self.imbalance_phase = _imbalance_arrays(
            {} if imbalance is None else imbalance, nodes
        )

    @property
    def dofs_per_node(self) -> int:
        """4, or 2 for a one-node rotor given as 2x2 matrices."""
        return 2 if self.M.shape[0] == 2 else 4

    @property
    def state_size(self) -> int:
        """The length of the state $(q, q')$: twice the DOFs."""
        return 2 * self.M.shape[0]

    def _dof(self, node: int, direction: int) -> int:
        return self.dofs_per_node * node + direction

    def _translations(self, direction: int):
        """A vector with 1 at every node's `direction` DOF (0: x, 1: y)."""
        e = np.zeros(self.M.shape[0])
        e[direction :: self.dofs_per_node] = 1.0
        return jnp.asarray(e)

    def _unbalance(self):
        """The unbalance force over $n^2$ as (a, b): the coefficients of cos tau, sin tau."""
        a = jnp.zeros(self.M.shape[0])
        b = jnp.zeros(self.M.shape[0])
        for k, node in enumerate(self.imbalance_nodes):
            m_e, phase = self.imbalance_mass[k], self.imbalance_phase[k]
            x, y = self._dof(node, 0), self._dof(node, 1)
            # m_e (cos(tau + phase), sin(tau + phase)) expanded in cos tau, sin tau.
            a = a.at[x].add(m_e * jnp.cos(phase)).at[y].add(m_e * jnp.sin(phase))
            b = b.at[x].add(-m_e * jnp.sin(phase)).at[y].add(m_e * jnp.cos(phase))
        return a, b

    def gravity_force(self):
        """$f_g = -g M e_y$ (N): the weight of every mass along $-y$."""
        return -self.g * (self.M @ self._translations(1))

    @property
    def omega_bar(self) -> Scalar:
        """The lowest undamped natural frequency (rad/s) of the non-rotating rotor without
        contact, $\\sqrt{\\lambda_{min}}$ of $K v = \\lambda M v$: the reference of
        `speed_ratio`."""
        chol = jnp.linalg.cholesky(self.M)
        a = jax.scipy.linalg.solve_triangular(chol, self.K, lower=True)
        a = jax.scipy.linalg.solve_triangular(chol, a.T, lower=True)
        return jnp.sqrt(jnp.linalg.eigvalsh(0.5 * (a + a.T))[0])

    def vector_field(self, contact: AbstractContact, speed, fast_forcing: bool = False):
        """The right-hand side in $\\tau = n t$ (module docstring) for `contact` at shaft
        speed `speed` (rad/s); `fast_forcing`: `sincos` for the unbalance."""
        chol = jnp.linalg.cholesky(self.M)
        inverse = jax.scipy.linalg.cho_solve((chol, True), jnp.eye(self.M.shape[0]))
        cos_load, sin_load = self._unbalance()
        return _FEField(
            self,
            contact,
            jnp.asarray(speed, dtype=jnp.float64),
            inverse,
            self.gravity_force(),
            cos_load,
            sin_load,
            fast_forcing,
        )

    def initial_state(self):
        """The static deflection under gravity, $K q = f_g$, with zero velocity."""
        q = jnp.linalg.solve(self.K, self.gravity_force())
        return jnp.concatenate([q, jnp.zeros_like(q)])

    def divergence_bound(self) -> Scalar:
        r"""$\max(100\,\delta, 10\,|u_s|)$ (m), $u_s$ the rub node's static deflection."""
        out = self.rub_output(self.initial_state())
        static = jnp.hypot(out[0], out[2])
        static = jnp.where(jnp.isfinite(static), static, 0.0)
        return jnp.maximum(DIVERGENCE_CLEARANCES * self.delta, DIVERGENCE_STATIC * static)

    @property
    def nodes(self) -> int:
        """The number of nodes."""
        return self.M.shape[0] // self.dofs_per_node

    def observed_at(self, node: int) -> "FERotor":
        """This rotor observed at `node` (a bearing probe's node, say): the same model, whose
        `output` (what a `Response`'s `waveform` and `poincare` hold and the analyses read)
        is `node`'s $(u_x, u_x', u_y, u_y')$. The rub stays at `rub_node`."""
        node = _check_node("node", node, self.nodes)
        observed = copy.copy(self)
        # A static field: the same model (the same leaves), another output map.
        object.__setattr__(observed, "probe_node", node)
        return observed

    def node_output(self, states, node: int) -> State:
        """Node `node`'s $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        dofs = self.M.shape[0]
        x, y = self._dof(node, 0), self._dof(node, 1)
        return states[..., jnp.array([x, dofs + x, y, dofs + y])]

    def output(self, states) -> State:
        """The observed node's (`probe_node`, by default the rub node's)
        $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        node = self.rub_node if self.probe_node is None else self.probe_node
        return self.node_output(states, node)

    def rub_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        return self.node_output(states, self.rub_node)

    def equilibrium_solve(self, contact: AbstractContact = HardContact()):
        """The static equilibrium with contact $K q = f_g + f_c$ at the rub node
        (`x0="equilibrium"`), by static condensation onto the rub node's $(x, y)$ and
        Newton's method: (the state $(q, 0)$, found, the residual in clearances)."""
        return condensed_equilibrium_solve(self, contact)


class _FEField(eqx.Module):
    r"""The FE rotor's right-hand side for one contact law and speed (`FERotor.vector_field`),
    with the switching function at the rub node; `inverse_mass`, `gravity` ($f_g$) and the
    unbalance's coefficients of $\cos\tau$, $\sin\tau$ (over $n^2$) are formed once."""

    rotor: FERotor
    contact: AbstractContact
    speed: Scalar
    inverse_mass: Matrix
    gravity: Float[Array, " dofs"]
    cos_load: Float[Array, " dofs"]
    sin_load: Float[Array, " dofs"]
    fast_forcing: bool = eqx.field(static=True, default=False)

    def __call__(self, tau, z, args=None):
        rotor, n = self.rotor, self.speed
        dofs = rotor.M.shape[0]
        q, v = z[:dofs], z[dofs:]
        ux, vx, uy, vy = rotor.rub_output(z)
        fx, fy = self.contact.force(
            ux, uy, rotor.kc, rotor.mu, rotor.delta, vx=n * vx, vy=n * vy, speed=n
        )
        x, y = rotor._dof(rotor.rub_node, 0), rotor._dof(rotor.rub_node, 1)
        static = (self.gravity - rotor.K @ q).at[x].add(fx).at[y].add(fy)
        if self.fast_forcing:
            sin_tau, cos_tau = sincos(tau)
        else:
            sin_tau, cos_tau = jnp.sin(tau), jnp.cos(tau)
        unbalance = self.cos_load * cos_tau + self.sin_load * sin_tau
        load = static / n**2 - (rotor.C / n + rotor.G) @ v + unbalance
        return jnp.concatenate([v, self.inverse_mass @ load])

    def switching(self, z):
        r"""The contact law's switching function at the rub node and its $\tau$-derivative,
        or None for a smooth law (`VectorField.switching`)."""
        rotor = self.rotor
        if self.contact.switching(jnp.zeros(()), jnp.zeros(()), rotor.delta) is None:
            return None
        ux, vx, uy, vy = rotor.rub_output(z)

        def g(ux, uy):
            return self.contact.switching(ux, uy, rotor.delta)

        return jax.jvp(g, (ux, uy), (vx, vy))
