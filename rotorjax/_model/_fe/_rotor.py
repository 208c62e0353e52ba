r"""A finite-element rotor: a linear structure plus force elements (rubs), the dynamics

$$M \ddot q + (C + n G)\,\dot q + K q = f_u(t) + f_g + \sum_e P_e f_e(q, \dot q)$$

of any rotor, as an `AbstractModel` (`rotorjax._model._interface`) that `simulate` integrates.

Degrees of freedom: 4 per node, in the order $(x, y, \alpha, \beta)$ (ROSS's order without the
axial and torsional ones), node $k$ at rows $4k, \dots, 4k+3$. A one-node rotor may instead
be given 2x2 matrices: only $(x, y)$, the Jeffcott rotor (`RotorParams`) as a special case.

Forces: the unbalance $m_e n^2 (\cos(nt + \varphi), \sin(nt + \varphi))$ at each node of
`imbalance` (`m_e` in kg m, $\varphi$ in rad); gravity $-g$ along $y$ on the whole mass,
$f_g = -g M e_y$ ($e_y$ one at every $y$ DOF: a rigid unit translation, so lumped and
consistent mass matrices alike give the weight); each element's force $f_e$ at its node's
$x, y$ ($P_e$ places it): a rub's (`rotorjax._model._elements._rub`) is its contact law's
(`rotorjax._model._contact`) with its clearance `delta`, stiffness `kc` and friction `mu`,
the same names and units as `RotorParams`.

Time: as for the paper's rotor, $\tau = n t$ and primes $d/d\tau$ (`VectorField`); dividing
by $n^2$, the state $z = (q, q')$ obeys

$$q'' = M^{-1}\Big[\frac{f_g + \sum_e P_e f_e - K q}{n^2} - \Big(\frac{C}{n} + G\Big) q'
        + \sum_{\text{imbalance}} m_e \big(\cos(\tau + \varphi), \sin(\tau + \varphi)\big)
        \Big],$$

the unbalance entering at its node's $x, y$ rows. $M^{-1}K$, $M^{-1}C$, $M^{-1}G$ and
$M^{-1}$ times the loads are formed once per solve (from the Cholesky factor of $M$),
outside the integrator's loop; each evaluation gets $M^{-1}K q$, $M^{-1}C q'$, $M^{-1}G q'$
and every element's node's $(u_x, u_x', u_y, u_y')$ from the state in one matrix product.

The output map (`FERotor.output`) gives the (first) rub node's $(u_x, u_x', u_y, u_y')$, the
four columns that `Response` keeps and every analysis reads.

**The stator** (`rotorjax._model._elements._rub`): a rub's clearance circle is centred at its
`stator_offset` plus, for a flexible stator (a mass on springs and dampers in $x$ and $y$),
its displacement; the contact law acts on the rub node's displacement and velocity relative
to that centre (`FERotor.element_output`), and each flexible stator's four states follow
the rotor's in the integrated state, in the order of the elements.

**Modal reduction** (`modes=k`): $q = T\eta$ with the basis $T$ (dofs x r) of the k lowest
undamped modes of the non-rotating rotor ($K\varphi = \omega^2 M\varphi$, mass-normalised)
and a static correction: the static deflections $K^{-1}e_j$ under unit loads at the $x, y$
DOFs of every element's node, the observed node, the `probe_nodes` and the unbalanced nodes, and
the gravity shape $K^{-1}M e_y$, each made $M$-orthogonal to the kept modes (and so
$K$-orthogonal too), orthonormalised in the $M$ inner product (dependent ones dropped) and
rotated to diagonalise their block of $T^T K T$ (residual pseudo-modes, Craig-Bampton-like).
The reduced rotor integrates $(\eta, \eta')$ with $T^T M T$, $T^T K T$, $T^T C T$,
$T^T G T$ and the loads $T^T f$ in the equation above (full order is $T = I$: one code
path); a node's $(u_x, u_y)$ is its two rows of $T$ times $\eta$. The static deflection
under gravity, the contact force at the rub node and the unbalance loads are exact in the
span; so is the quasi-static response at the corrected nodes. The basis is computed once, at
construction, from the concrete M and K, and held fixed (a leaf: derivatives with respect to
`kc`, `mu`, `delta`, ... pass through the reduced model as through the full one).
"""

import copy
import dataclasses
import hashlib
import math
import os

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._custom_types import Array, Float, Scalar, State
from .._contact import AbstractContact, HardContact
from .._elements._base import AbstractElement
from .._elements._rub import Rub, Stator
from .._interface import Parameter, DEFAULT_MAX_STEPS, AbstractModel
from .._params import ParameterError, concrete_value
from .._rigid import sincos
from .._statics import condensed_equilibrium_solve
from ._files import rotor_file_entries, rotor_from_file_entries
from ._stator import STATOR_FIELDS, as_real, check_scalar, check_stator

Matrix = Float[Array, "dofs dofs"]

_SYMMETRY_RTOL = 1e-10
ONE_RUB_PARAMETERS = ("delta", "kc", "mu", "g", *STATOR_FIELDS)
"""The named parameters of a one-rub `FERotor` (the shorthand's fields), in their order:
what `--set` names for a rotor file."""
SHORTHAND = ("rub_node", "delta", "kc", "mu", "stator_offset", *STATOR_FIELDS)
"""The one-rub shorthand's arguments of `FERotor` (they build one `Rub`)."""
STEPS_PER_PERIOD = 40
"""The default step budget (`FERotor.default_max_steps`) per period of the model's fastest
linear motion: twice the most an explicit solver was measured to take (docs/flexible_rotor.md)."""


def _matrix(name: str, value, shape=None) -> Matrix:
    """`value` as a finite float64 square matrix (of `shape` when given, else at least
    2x2)."""
    a = as_real(name, value, "a real matrix")
    square = a.ndim == 2 and a.shape[0] == a.shape[1]
    if not square or (shape is not None and a.shape != shape) or a.size == 0:
        want = f"shape {shape}" if shape is not None else "a square matrix, at least (2, 2)"
        raise ParameterError(name, f"FERotor: {name} must be {want}, got shape {a.shape}")
    v = concrete_value(a)
    if v is not None and not np.all(np.isfinite(v)):
        raise ParameterError(name, f"FERotor: {name} must be finite, got non-finite entries")
    return a


def _check_symmetric(name: str, a: Matrix, sign: float = 1.0) -> None:
    """`a` symmetric (`sign` 1) or skew-symmetric (`sign` -1) to `_SYMMETRY_RTOL` of its
    largest entry, where concrete; else a `ParameterError` naming `name`."""
    v = concrete_value(a)
    if v is None:
        return
    scale = max(float(np.max(np.abs(v))), np.finfo(float).tiny)
    asymmetry = float(np.max(np.abs(v - sign * v.T)))
    if asymmetry > _SYMMETRY_RTOL * scale:
        kind, op = ("symmetric", "-") if sign > 0 else ("skew-symmetric", "+")
        raise ParameterError(
            name,
            f"FERotor: {name} must be {kind} (|{name} {op} {name}^T| <= {_SYMMETRY_RTOL:g} "
            f"max|{name}|), got {asymmetry:.3g} against max|{name}| = {scale:.3g}",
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


RIGID_BODY_TOL = 1e-12
"""A generalized eigenvalue of (K, M) at most this times the largest is a rigid-body mode
(zero up to rounding): `FERotor.check_reference_frequency` refuses it."""


def _generalized_range(M, K):
    r"""The smallest and largest eigenvalues of $K v = \lambda M v$ (NumPy), or
    (None, None) for traced matrices."""
    M, K = concrete_value(M), concrete_value(K)
    if M is None or K is None:
        return None, None
    # Batched matrices (a stack of rotors) too: the range over all of them.
    chol = np.linalg.cholesky(M)
    a = np.linalg.solve(chol, np.swapaxes(np.linalg.solve(chol, K), -1, -2))
    values = np.linalg.eigvalsh(0.5 * (a + np.swapaxes(a, -1, -2)))
    return float(np.min(values)), max(float(np.max(np.abs(values))), np.finfo(float).tiny)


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


def _shorthand_rub(nodes: int, stator_offset, rub_node, delta, kc, mu, **stator) -> Rub:
    """The one rub that the shorthand `FERotor(..., rub_node=, delta=, kc=, mu=, stator_*=)`
    describes, checked with the errors naming those arguments."""
    if rub_node is None:
        raise ParameterError(
            "rub_node",
            "FERotor: give elements=(Rub(...), ...) or the one-rub shorthand rub_node=, "
            "delta=, kc=, mu=; got neither elements nor rub_node",
        )
    node = _check_node("rub_node", rub_node, nodes)
    fields = check_stator(*(stator[k] for k in STATOR_FIELDS))
    flexible = None
    if fields["stator_mass"] is not None:
        flexible = Stator(*(fields[k] for k in STATOR_FIELDS))
    return Rub(node, delta, kc, mu, stator=flexible, stator_offset=stator_offset)


def _is_origin(offset) -> bool:
    try:
        return bool(np.all(np.asarray(offset, dtype=np.float64) == 0.0))
    except (TypeError, ValueError):
        return False


def _check_elements(elements, nodes: int) -> tuple:
    """`elements` as a non-empty tuple of `AbstractElement`s at nodes of the rotor, with
    distinct names; else a `ParameterError` naming `elements`."""
    if not isinstance(elements, (tuple, list)) or not elements:
        raise ParameterError(
            "elements",
            f"FERotor: elements must be a non-empty tuple of elements (rotorjax.Rub, ...), "
            f"got {elements!r}",
        )
    for k, element in enumerate(elements):
        if not isinstance(element, AbstractElement):
            raise ParameterError(
                "elements",
                f"FERotor: elements[{k}] must be an element (rotorjax.Rub, ...), got "
                f"{type(element).__name__}",
            )
        if not 0 <= element.node < nodes:
            raise ParameterError(
                "elements",
                f"FERotor: elements[{k}] ({element.name}) acts at node {element.node}; the "
                f"node must be in [0, {nodes - 1}] (the rotor has {nodes} nodes)",
            )
    names = [e.name for e in elements]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ParameterError(
            "elements",
            f"FERotor: elements' names must differ (they name their parameters, "
            f"'<name>.kc'); {', '.join(repeated)} is repeated: give each a name=",
        )
    return tuple(elements)


def imbalance_names(node: int) -> tuple[str, str]:
    """The parameter names of the unbalance at `node` (`FERotor.parameters`): its magnitude
    $m_e$ (kg m) and its phase (rad), `("imbalance_<node>.m_e", "imbalance_<node>.phase")`."""
    return f"imbalance_{node}.m_e", f"imbalance_{node}.phase"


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
        # The pair's length, not np.shape: its entries may be traced (jax.grad with respect
        # to a mass or phase), which NumPy cannot read.
        pair = isinstance(value, (tuple, list)) and len(value) == 2
        if not (pair or getattr(value, "shape", None) == (2,)):
            raise ParameterError(
                "imbalance", f"FERotor: imbalance[{node}] must be (m_e, phase), got {value!r}"
            )
        keys.append(int(node))
        mass = f"imbalance[{node}] m_e (kg m)"
        phase = f"imbalance[{node}] phase (rad)"
        try:
            masses.append(check_scalar(mass, value[0], strict=False))
            phases.append(as_real(phase, value[1], "one real number"))
        except ParameterError as error:  # named by the argument, as the CLI's flag is
            raise ParameterError("imbalance", str(error)) from None
        if phases[-1].ndim != 0:
            raise ParameterError(
                "imbalance", f"FERotor: {phase} must be one number, got shape {phases[-1].shape}"
            )
        v = concrete_value(phases[-1])
        if v is not None and not np.isfinite(v):
            raise ParameterError("imbalance", f"FERotor: {phase} must be finite, got {float(v)}")
    stack = jnp.stack if keys else (lambda _: jnp.zeros(0))
    return tuple(keys), stack(masses), stack(phases)


def _check_modes(modes, dofs: int) -> int | None:
    """`modes` as None or an integer in [1, `dofs`], or a `ParameterError`."""
    if modes is None:
        return None
    if (
        isinstance(modes, bool)
        or not isinstance(modes, (int, np.integer))
        or not (1 <= modes <= dofs)
    ):
        raise ParameterError(
            "modes",
            f"FERotor: modes must be None (full order) or an integer in [1, {dofs}] (the "
            f"rotor's DOFs), got {modes!r}",
        )
    return int(modes)


def _reduction_basis(M, K, modes: int, loaded_dofs, extra_loads) -> np.ndarray:
    """The basis T (dofs x r) of the `modes` lowest mass-normalised modes of (K, M) and the
    static correction for unit loads at `loaded_dofs` and the load vectors `extra_loads`
    (module docstring), in NumPy."""
    chol = np.linalg.cholesky(M)
    a = np.linalg.solve(chol, np.linalg.solve(chol, K).T)
    _, vectors = np.linalg.eigh(0.5 * (a + a.T))
    kept = np.linalg.solve(chol.T, vectors[:, :modes])
    loads = np.zeros((M.shape[0], len(loaded_dofs)))
    loads[list(loaded_dofs), np.arange(len(loaded_dofs))] = 1.0
    loads = np.concatenate([loads, np.reshape(extra_loads, (M.shape[0], -1))], axis=1)
    static = np.linalg.solve(K, loads)
    size = np.einsum("ij,ij->j", static, M @ static)
    static = static - kept @ (kept.T @ (M @ static))
    # Orthonormal in M; directions the kept modes already span (to 1e-10 in M-norm, the
    # projection's rounding) are dropped.
    gram = static.T @ M @ static
    weight, rotation = np.linalg.eigh(0.5 * (gram + gram.T))
    keep = weight > 1e-20 * np.max(size)
    residual = static @ rotation[:, keep] / np.sqrt(weight[keep])
    # Diagonalise the residual block of T^T K T (K-orthogonal to the kept modes already).
    stiffness = residual.T @ K @ residual
    _, rotation = np.linalg.eigh(0.5 * (stiffness + stiffness.T))
    return np.concatenate([kept, residual @ rotation], axis=1)


BASIS_TOLERANCE = 1e-8
"""How far a given reduction basis may be from an M-orthonormal basis of the span that M, K
and `modes` give (`FERotor.with_basis`): in the M-norm of each column, which is 1."""


def _basis_mismatch(M, computed, given) -> str | None:
    """What makes `given` other than `computed` up to an orthogonal change of coordinates
    (signs, rotations of repeated modes), or None. Both are (dofs, r)."""
    if not np.all(np.isfinite(given)):
        return "has non-finite entries"
    # Both Gram matrices are the identity up to the rounding of the basis's construction.
    gram = given.T @ M @ given
    orthonormality = float(np.max(np.abs(gram - computed.T @ M @ computed)))
    if not orthonormality <= BASIS_TOLERANCE:
        return (
            f"is not orthonormal in M (max |T^T M T - I| = {orthonormality:.3g}, > "
            f"{BASIS_TOLERANCE:g}): scaled, zeroed or not a basis of modes"
        )
    # The part of each column outside the computed span, in the M-norm.
    outside = given - computed @ np.linalg.solve(computed.T @ M @ computed, computed.T @ M @ given)
    distance = float(np.sqrt(np.max(np.einsum("ij,ij->j", outside, M @ outside))))
    if not distance <= BASIS_TOLERANCE:
        return (
            f"spans other shapes than the {computed.shape[1]} that M, K and modes give (a "
            f"column {distance:.3g} outside their span in the M-norm, > {BASIS_TOLERANCE:g})"
        )
    return None


class FERotor(AbstractModel):
    r"""A finite-element rotor: a linear structure and force elements, each at a node (module
    docstring: the equations; `rotorjax.Rub`: a rub). `FERotor(M, K, C, G,
    elements=(Rub(1, delta, kc, mu, name="seal_1"), Rub(3, ...)))`, or the one-rub shorthand
    `FERotor(M, K, C, G, rub_node=1, delta=..., kc=..., mu=...)`.

    **Arguments:**

    - `M`, `K`: the mass (kg, kg m^2) and stiffness (N/m, N m/rad) matrices, symmetric, of
      shape (4 N, 4 N) for N nodes in the DOF order $(x, y, \alpha, \beta)$ per node, or
      (2, 2) for one node with $(x, y)$ only (the Jeffcott rotor); M positive definite.
      A K that is not positive definite (a free-free rotor) is taken for modal analysis;
      a speed ratio refuses it (`check_reference_frequency`).
    - `C`: the damping matrix (N s/m), same shape; None for none.
    - `G`: the gyroscopic matrix, skew-symmetric (refused otherwise), multiplied by the
      speed $n$ (rad/s); None for none.
    - `elements`: the force elements, a non-empty tuple of `rotorjax.Rub`s at nodes in
      [0, N - 1] with distinct names; their forces add. With several, an element's
      parameter is named `"<element name>.<field>"` (`"seal_1.kc"`: `parameters`,
      `sweep`, `identify`'s `fit`, files), and the one-rub properties (`rub_node`,
      `delta`, `contact_output`, `stator_offset`, `stator_output`) are the first
      element's, the primary rub whose node the default output observes; `kc`, `mu` and
      the stator's values are then asked by name (`parameter("seal_1.kc")`). A rub
      without its own law takes the analysis's (`simulate(..., contact=...)`). None
      (default): the one-rub shorthand below builds the one `Rub` (named `f"rub_{node}"`),
      whose parameters keep their plain names (`"kc"`).
    - `rub_node`: the node whose $x, y$ meet the stator, in [0, N - 1].
    - `delta`: the radial clearance (m) at the rub node; `kc`: the contact stiffness
      (N/m); `mu`: the friction coefficient (as `RotorParams`).
    - `imbalance`: `{node: (m_e, phase)}`, the unbalance at each node (kg m, >= 0) and its
      direction at $\tau = 0$ (rad, finite); default none. Both may be traced: a
      function that builds the rotor from them is differentiable in them.
    - `g`: gravitational acceleration (m/s^2) along $-y$; default 0 (no gravity).
    - `probe_node`: the node whose $(u_x, u_x', u_y, u_y')$ the analyses read (`output`);
      default None, the rub node. `observed_at(node)` gives a copy observed elsewhere.
    - `modes`: None (default) for full order, or the number k in [1, dofs] of the lowest
      undamped modes a reduced model keeps, with the static correction (module docstring);
      its state is then $(\eta, \eta')$, of length `state_size`, and `full_state` maps it
      back to $(q, q')$.
    - `probe_nodes`: nodes (besides the rub and probe nodes) whose $x, y$ a reduced model
      keeps in its static correction, e.g. the bearing probes' nodes that `observed_at` will
      read; default none. `observed_at` keeps the basis (the same model): at a node outside
      the corrected set its output is the modal reconstruction.
    - `stator_offset`: the stator's centre $(o_x, o_y)$ (m) at rest, the centre of the
      clearance circle; default (0, 0) (`rotorjax.Rub`: the contact acts on the rub
      node's displacement relative to the stator's centre, `contact_output`).
    - `stator_mass` (kg, > 0), `stator_kx`, `stator_ky` (N/m, > 0), `stator_cx`,
      `stator_cy` (N s/m, >= 0, default 0): a flexible stator on springs and dampers to the
      ground, without gravity, pushed by $-f_c$; its $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$
      follow the rotor's in the state (physical, also with `modes`), read by
      `stator_output`. None (default): a rigid stator.

    Speeds: `speed_ratio` is relative to `omega_bar`, the lowest undamped natural frequency
    of the non-rotating rotor without contact.

    What accepts an `FERotor`, and what each analysis reads of it: docs/flexible_rotor.md.
    """

    M: Matrix
    K: Matrix
    C: Matrix
    G: Matrix
    elements: tuple[AbstractElement, ...]
    imbalance_mass: Float[Array, " unbalances"]
    imbalance_phase: Float[Array, " unbalances"]
    g: Scalar
    basis: Matrix | None
    imbalance_nodes: tuple = eqx.field(static=True)
    probe_node: int | None = eqx.field(static=True)
    modes: int | None = eqx.field(static=True)
    probe_nodes: tuple = eqx.field(static=True)

    def __init__(
        self,
        M,
        K,
        C=None,
        G=None,
        *,
        elements: tuple | None = None,
        rub_node: int | None = None,
        delta=None,
        kc=None,
        mu=None,
        imbalance: dict | None = None,
        g: float = 0.0,
        probe_node: int | None = None,
        modes: int | None = None,
        probe_nodes: tuple = (),
        stator_offset=(0.0, 0.0),
        stator_mass=None,
        stator_kx=None,
        stator_ky=None,
        stator_cx=None,
        stator_cy=None,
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
        _check_symmetric("G", self.G, sign=-1.0)
        _check_positive_definite("M", self.M)
        nodes = 1 if dofs == 2 else dofs // 4
        shorthand = dict(
            rub_node=rub_node,
            delta=delta,
            kc=kc,
            mu=mu,
            stator_mass=stator_mass,
            stator_kx=stator_kx,
            stator_ky=stator_ky,
            stator_cx=stator_cx,
            stator_cy=stator_cy,
        )
        if elements is None:
            self.elements = (_shorthand_rub(nodes, stator_offset, **shorthand),)
        else:
            given = [k for k, v in shorthand.items() if v is not None]
            if given or not _is_origin(stator_offset):
                given += [] if _is_origin(stator_offset) else ["stator_offset"]
                raise ParameterError(
                    "elements",
                    f"FERotor: give either elements or the one-rub shorthand (rub_node, delta, "
                    f"kc, mu, stator_*), not both; got elements and {', '.join(given)}",
                )
            self.elements = _check_elements(elements, nodes)
        self.probe_node = (
            None if probe_node is None else _check_node("probe_node", probe_node, nodes)
        )
        self.g = check_scalar("g", g, strict=False)
        self.imbalance_nodes, self.imbalance_mass, self.imbalance_phase = _imbalance_arrays(
            {} if imbalance is None else imbalance, nodes
        )
        if not isinstance(probe_nodes, (tuple, list)):
            raise ParameterError(
                "probe_nodes", f"FERotor: probe_nodes must be a tuple of nodes, got {probe_nodes!r}"
            )
        self.probe_nodes = tuple(_check_node("probe_nodes", k, nodes) for k in probe_nodes)
        self.modes = _check_modes(modes, dofs)
        self.basis = None if self.modes is None else self._basis()

    # The one-rub properties: the first element's (the primary rub, which the default
    # output observes and the divergence test and penetration analyses read); its
    # parameters' values only for a rotor with one element (else `parameter("<name>.kc")`).

    @property
    def rub(self) -> AbstractElement:
        """The first element: the primary rub."""
        return self.elements[0]

    @property
    def rub_node(self) -> int:
        """The primary rub's node."""
        return self.elements[0].node

    @property
    def delta(self) -> Scalar:
        """The primary rub's clearance (m): the unit of the analyses' displacements."""
        return self.elements[0].clearance

    @property
    def stator_offset(self):
        """The primary rub's stator centre $(o_x, o_y)$ (m), (0, 0) for an element without."""
        return self.elements[0].centre

    def _one(self, name: str):
        if len(self.elements) != 1:
            names = ", ".join(e.name for e in self.elements)
            raise AttributeError(
                f"FERotor.{name}: this rotor has {len(self.elements)} elements ({names}); "
                f"name one: rotor.parameter('{self.elements[0].name}.{name}')"
            )
        element = self.elements[0]
        return element.parameter(name) if name in element.parameters else None

    kc = property(lambda self: self._one("kc"), doc="The one rub's contact stiffness (N/m).")
    mu = property(lambda self: self._one("mu"), doc="The one rub's friction coefficient.")
    stator_mass = property(
        lambda self: self._one("stator_mass"), doc="The one rub's stator mass (kg; None: rigid)."
    )
    stator_kx = property(lambda self: self._one("stator_kx"), doc="Its stiffness in x (N/m).")
    stator_ky = property(lambda self: self._one("stator_ky"), doc="Its stiffness in y (N/m).")
    stator_cx = property(lambda self: self._one("stator_cx"), doc="Its damping in x (N s/m).")
    stator_cy = property(lambda self: self._one("stator_cy"), doc="Its damping in y (N s/m).")

    def _basis(self):
        """The reduction basis (module docstring) from the concrete M and K."""
        M, K = concrete_value(self.M), concrete_value(self.K)
        if M is None or K is None:
            raise ParameterError("modes", "FERotor: modes needs concrete M and K (not traced)")
        corrected = {*(e.node for e in self.elements), *self.probe_nodes, *self.imbalance_nodes}
        if self.probe_node is not None:
            corrected.add(self.probe_node)
        loaded = [self._dof(k, d) for k in sorted(corrected) for d in (0, 1)]
        try:
            return jnp.asarray(
                _reduction_basis(M, K, self.modes, loaded, M @ np.asarray(self._translations(1)))
            )
        except np.linalg.LinAlgError as error:
            raise ParameterError(
                "modes", f"FERotor: modes needs a nonsingular K for the static correction ({error})"
            ) from None

    def with_basis(self, basis) -> "FERotor":
        """This reduced rotor with `basis` in place of the one it computed from its M and K
        (a file's basis, kept bit for bit), after checking that `basis` is that basis up to
        the conventions an eigensolver is free in: the modes' signs and the rotation of
        repeated modes (a basis of the same span, orthonormal in M).

        **Arguments:** `basis`: a (dofs, r) matrix, r the computed basis's columns.

        **Returns:** the rotor with `basis`. **Raises:** `ParameterError` ("basis") for a
        full-order rotor, a basis of another shape, a non-finite one, or one that is not
        an M-orthonormal basis of the computed span (to `BASIS_TOLERANCE`)."""
        if self.basis is None:
            raise ParameterError(
                "basis", "FERotor: a full-order rotor (modes None) has no reduction basis"
            )
        stored = jnp.asarray(basis, dtype=jnp.float64)
        if stored.shape != self.basis.shape:
            raise ParameterError(
                "basis",
                f"FERotor: the basis must have shape {self.basis.shape} (M's rows, and the "
                f"{self.modes} modes with their static correction), got {stored.shape}",
            )
        mismatch = _basis_mismatch(
            np.asarray(self.M, dtype=np.float64),
            np.asarray(self.basis, dtype=np.float64),
            np.asarray(stored, dtype=np.float64),
        )
        if mismatch is not None:
            raise ParameterError("basis", f"FERotor: the basis {mismatch}")
        return eqx.tree_at(lambda r: r.basis, self, stored)

    @property
    def dofs_per_node(self) -> int:
        """4, or 2 for a one-node rotor given as 2x2 matrices."""
        return 2 if self.M.shape[0] == 2 else 4

    @property
    def coordinates(self) -> int:
        """The number of integrated coordinates: the DOFs, or the reduced basis's size (of
        each member of a batch of rotors, whose leaves have leading member axes)."""
        return self.M.shape[-1] if self.basis is None else self.basis.shape[-1]

    @property
    def state_size(self) -> int:
        r"""The length of the integrated state: $(q, q')$, twice the DOFs, or $(\eta,
        \eta')$ of a reduced model; a flexible stator's four states
        $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ follow, each element's in turn (`rotorjax.Rub`)."""
        return 2 * self.coordinates + sum(e.state_size for e in self.elements)

    def _own_slices(self):
        """Each element's own states' (start, stop) in the integrated state."""
        start, out = 2 * self.coordinates, []
        for e in self.elements:
            out.append((start, start + e.state_size))
            start += e.state_size
        return out

    def _project(self, a):
        """A matrix (or, with `a` 1-D, a load) in the integrated coordinates: $T^T a T$ and
        $T^T f$, or `a` itself at full order."""
        if self.basis is None:
            return a
        return self.basis.T @ a if a.ndim == 1 else self.basis.T @ a @ self.basis

    def _rows(self, node: int):
        """The (2, `coordinates`) map from the integrated coordinates to `node`'s $(u_x,
        u_y)$: two rows of the identity, or of the basis."""
        x, y = self._dof(node, 0), self._dof(node, 1)
        if self.basis is None:
            return jnp.asarray(np.eye(self.M.shape[0])[[x, y]])
        return self.basis[jnp.array([x, y])]

    def _node_map(self, node: int):
        r"""The (2 `coordinates`, 4) map from $(q, q')$ (or $(\eta, \eta')$) to `node`'s
        $(u_x, u_x', u_y, u_y')$."""
        rows = self._rows(node).T
        zero = jnp.zeros_like(rows[:, 0])
        displacement = jnp.stack([rows[:, 0], zero, rows[:, 1], zero], axis=1)
        velocity = jnp.stack([zero, rows[:, 0], zero, rows[:, 1]], axis=1)
        return jnp.concatenate([displacement, velocity])

    def full_state(self, states):
        r"""The whole state $(q, q')$ (..., 2 dofs) of integrated `states` (..., `state_size`):
        $(T\eta, T\eta')$ for a reduced model, `states` itself at full order; a flexible
        stator's four states follow unchanged (the full-order model's state)."""
        if self.basis is None:
            return states
        n = self.coordinates
        parts = [states[..., :n] @ self.basis.T, states[..., n : 2 * n] @ self.basis.T]
        return jnp.concatenate([*parts, states[..., 2 * n :]], axis=-1)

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

    def check_reference_frequency(self, caller: str) -> None:
        r"""Refuse a K that is not positive definite (`ParameterError` naming `K`): the
        lowest eigenvalue $\lambda$ of $K v = \lambda M v$ at most `RIGID_BODY_TOL` times
        the largest (a free-free rotor: a rigid-body mode the supports do not hold) or
        negative. `omega_bar`, the reference of `speed_ratio`, is then undefined, and so is
        a stable static deflection. Its modal analysis (`natural_frequencies`,
        `mode_shapes`) takes it, and `simulate(..., speed=..., x0=...)` integrates a rotor
        that only the stator holds. Traced K passes."""
        lowest, highest = _generalized_range(self.M, self.K)
        if lowest is None or lowest > RIGID_BODY_TOL * highest:
            return
        raise ParameterError(
            "K",
            f"{caller}: K must be positive definite (the supports must hold every rigid-body "
            f"mode): the smallest eigenvalue of K v = lambda M v is {lowest:.3g} 1/s^2, "
            f"{lowest / highest:.3g} of the largest (a free-free or unsupported rotor, or a "
            "negative stiffness), so omega_bar (the reference of speed_ratio) and the static "
            "deflection are undefined; give speed (rad/s) and x0 to integrate a rotor that "
            "only the stator holds; natural_frequencies and mode_shapes take it as it is",
        )

    @property
    def invalid_inputs_message(self) -> str:
        """An `FERotor`'s ranges (`AbstractModel.invalid_inputs_message`)."""
        return (
            "invalid input values inside jit/vmap/grad: an FERotor's delta must be > 0; kc, "
            "mu and g >= 0; a flexible stator's stator_mass, stator_kx, stator_ky > 0 and "
            "stator_cx, stator_cy >= 0; speed > 0 (speed_ratio times omega_bar, which needs "
            "K positive definite); rtol in (0, 1) and atol > 0; every value (M, K, C, G, the "
            "imbalance masses and phases, stator_offset, speed, x0, tolerances) finite; the "
            "contact law's own parameters in range (SmoothContact width in (0, 1))"
        )

    @property
    def omega_bar(self) -> Scalar:
        """The lowest undamped natural frequency (rad/s) of the non-rotating rotor without
        contact, $\\sqrt{\\lambda_{min}}$ of $K v = \\lambda M v$: the reference of
        `speed_ratio`."""
        chol = jnp.linalg.cholesky(self.M)
        a = jax.scipy.linalg.solve_triangular(chol, self.K, lower=True)
        a = jax.scipy.linalg.solve_triangular(chol, a.T, lower=True)
        return jnp.sqrt(jnp.linalg.eigvalsh(0.5 * (a + a.T))[0])

    def default_max_steps(self, speeds) -> int:
        r"""The step budget per revolution that `max_steps=None` means at the shaft speeds
        `speeds` (rad/s, a number or an array): $\max(4000, \lceil 40\,\rho/n \rceil)$,
        $\rho$ the largest eigenvalue magnitude (rad/s) of the linear model in contact
        (`linear_rate`) and $n$ the speed, the largest over the lowest and the highest of
        `speeds`: 40 steps a period of the fastest linear motion, $\rho/n$ periods a
        revolution, which a full-order model's high bending modes make many (an explicit
        solver's stability or accuracy sets its step there; docs/flexible_rotor.md). 4000
        where the speeds or the matrices are traced."""
        speeds = concrete_value(speeds)
        if speeds is None:
            return DEFAULT_MAX_STEPS
        speeds = speeds[np.isfinite(speeds) & (speeds > 0)]
        if speeds.size == 0:
            return DEFAULT_MAX_STEPS
        ends = sorted({float(np.min(speeds)), float(np.max(speeds))})
        rates = [self.linear_rate(n) for n in ends]
        if any(r is None for r in rates):
            return DEFAULT_MAX_STEPS
        ratio = max(r / n for r, n in zip(rates, ends))
        return max(DEFAULT_MAX_STEPS, math.ceil(STEPS_PER_PERIOD * ratio))

    def linear_rate(self, speed) -> float | None:
        r"""The largest eigenvalue magnitude $\rho$ (rad/s, in physical time) of the
        integrated model, linearised with the stator in contact, at shaft speed `speed`
        (rad/s): of $\dot z = A z$ for $M\ddot q + (C + nG)\dot q + (K + k_c B^T B) q = 0$,
        $B$ the rub node's $(x, y)$ rows relative to the stator (whose mass, springs and
        dampers join the system where it is flexible), in the integrated coordinates
        (a reduced model's are fewer and slower). The fastest rate an explicit solver's step
        must resolve; None where a matrix or parameter is traced. NumPy."""
        values = [concrete_value(a) for a in (self.M, self.K, self.C, self.G)]
        if any(v is None for v in values):
            return None
        M, K, C, G = values
        if self.basis is not None:
            T = np.asarray(self.basis)
            M, K, C, G = (T.T @ a @ T for a in (M, K, C, G))
        C = C + speed * G
        coupling = []  # each element's (kc, its node's rows, its stator's first coordinate)
        for element in self.elements:
            names = element.parameters
            kc = concrete_value(element.parameter("kc")) if "kc" in names else 0.0
            stator = [concrete_value(element.parameter(n)) for n in STATOR_FIELDS if n in names]
            if kc is None or any(v is None for v in stator):
                return None
            at = None
            if stator:
                mass, kx, ky, cx, cy = stator
                at = M.shape[0]
                M = _block_diagonal(M, mass * np.eye(2))
                K = _block_diagonal(K, np.diag([kx, ky]))
                C = _block_diagonal(C, np.diag([cx, cy]))
            coupling.append((kc, np.asarray(self._rows(element.node)), at))
        for kc, rows, at in coupling:
            B = np.zeros((2, M.shape[0]))
            B[:, : rows.shape[1]] = rows
            if at is not None:
                B[:, at : at + 2] = -np.eye(2)
            K = K + kc * B.T @ B
        size = M.shape[0]
        A = np.block(
            [
                [np.zeros((size, size)), np.eye(size)],
                [-np.linalg.solve(M, K), -np.linalg.solve(M, C)],
            ]
        )
        return float(np.max(np.abs(np.linalg.eigvals(A))))

    def vector_field(self, contact: AbstractContact, speed, fast_forcing: bool = False):
        """The right-hand side in $\\tau = n t$ (module docstring) for `contact` at shaft
        speed `speed` (rad/s), in the integrated coordinates (full or reduced);
        `fast_forcing`: `sincos` for the unbalance."""
        mass = self._project(self.M)
        chol = jnp.linalg.cholesky(mass)

        def solve(a):
            return jax.scipy.linalg.cho_solve((chol, True), a)

        cos_load, sin_load = self._unbalance()
        matrices = [self._project(a) for a in (self.K, self.C, self.G)]
        r = self.coordinates
        a_k, a_c, a_g = (solve(a).T for a in matrices)
        zero = jnp.zeros((r, r))
        linear = jnp.block([[a_k, zero, zero], [zero, a_c, a_g]])
        nodes = jnp.concatenate([self._node_map(e.node) for e in self.elements], axis=1)
        operator = jnp.concatenate([linear, nodes], axis=1)
        # The elements' own states enter through their own `relative`, not the product.
        operator = jnp.pad(operator, ((0, self.state_size - 2 * r), (0, 0)))
        projected = _Projected(
            operator=operator,
            gravity=solve(self._project(self.gravity_force())),
            cos_load=solve(self._project(cos_load)),
            sin_load=solve(self._project(sin_load)),
            loads=tuple(solve(self._rows(e.node).T) for e in self.elements),
        )
        return _FEField(
            self, jnp.asarray(speed, dtype=jnp.float64), projected, contact, fast_forcing
        )

    def initial_state(self):
        """The static deflection under gravity, $K q = f_g$ (in the integrated coordinates),
        with zero velocity; a flexible stator at rest."""
        q = jnp.linalg.solve(self._project(self.K), self._project(self.gravity_force()))
        own = jnp.zeros(sum(e.state_size for e in self.elements))
        return jnp.concatenate([q, jnp.zeros_like(q), own])

    def divergence_bound(self) -> Scalar:
        r"""$\max(100\,\delta, 10\,|w_s|)$ (m), $w_s$ the rub node's static deflection
        relative to the stator's centre (`contact_output`); with several elements the
        largest of `divergence_bounds`."""
        return jnp.max(self.divergence_bounds(), axis=-1)

    def divergence_bounds(self):
        r"""Each element's bound (m), shape `(elements,)`: its `divergence_bound` of its
        node's static deflection $|w_{s,i}|$ as its force reads it (`element_output`), for a
        rub $\max(100\,\delta_i, 10\,|w_{s,i}|)$."""
        return self._element_bounds(lambda e, static: e.divergence_bound(static))

    def _element_bounds(self, bound):
        """`bound(element, static)` of each element, `static` its node's static deflection
        (0 where undefined), shape `(elements,)`."""
        start = self.initial_state()
        bounds = []
        for k, element in enumerate(self.elements):
            out = self.element_output(start, k)
            static = jnp.hypot(out[0], out[2])
            static = jnp.where(jnp.isfinite(static), static, 0.0)
            bounds.append(bound(element, static))
        return jnp.stack(bounds, axis=-1)

    def start_bound(self):
        """The largest of the elements' `start_bound` of their nodes' static deflections
        (`AbstractModel.start_bound`)."""
        return jnp.max(self._element_bounds(lambda e, static: e.start_bound(static)), axis=-1)

    def divergence_outputs(self, states):
        """Every element's node's $(u_x, u_x', u_y, u_y')$ as its force reads it
        (`element_output`), shape (..., elements, 4): a solve has diverged when any is
        beyond its element's bound (`divergence_bounds`)."""
        return jnp.stack(
            [self.element_output(states, k) for k in range(len(self.elements))], axis=-2
        )

    @property
    def member_count(self) -> int | None:
        # One rotor's M is a matrix; a stack of them (`stack`) has a leading member axis.
        return None if jnp.ndim(self.M) == 2 else int(jnp.shape(self.M)[0])

    @classmethod
    def stack(cls, rotors) -> "FERotor":
        r"""The `FERotor`s `rotors`, one per member of a sweep of the speed, as one batched
        `FERotor` (every array with a leading member axis): `rotorjax.sweep(stack,
        "speed", speeds)` runs member i as `simulate(rotors[i], speed=speeds[i])`. For
        bearings that depend on speed: `FERotor.stack([FERotor.from_ross(rotor, speed=n,
        ...) for n in speeds])`.

        **Arguments:**

        - `rotors`: a non-empty sequence of `FERotor`s of the same size, rub node, probe
          node, unbalance nodes, reduction and stator (rigid or flexible); their matrices
          and scalars may differ.

        **Returns:** the batched `FERotor` (`member_count` = `len(rotors)`). A
        `ValueError` naming `rotors` where they cannot be stacked.
        """
        rotors = list(rotors)
        if not rotors or not all(isinstance(r, cls) for r in rotors):
            raise ValueError(
                f"FERotor.stack: rotors must be a non-empty sequence of {cls.__name__}s"
            )
        if any(r.member_count is not None for r in rotors):
            raise ValueError("FERotor.stack: rotors must be single rotors, not stacks")
        first = jax.tree.structure(rotors[0])
        shapes = [jnp.shape(a) for a in jax.tree.leaves(rotors[0])]
        for i, r in enumerate(rotors[1:], 1):
            same = jax.tree.structure(r) == first and shapes == [
                jnp.shape(a) for a in jax.tree.leaves(r)
            ]
            if not same:
                raise ValueError(
                    f"FERotor.stack: rotors[{i}] differs from rotors[0] in its size, nodes "
                    "(rub, probe, unbalance), modes or stator; only the values of the "
                    "matrices and scalars may differ"
                )
        return jax.tree.map(lambda *a: jnp.stack(a), *rotors)

    @property
    def parameters(self) -> dict[str, Parameter]:
        """The named scalar parameters: every element's (a rub's `delta`, `kc`, `mu`, fitted
        by `identify`, and a flexible stator's), named `"<element name>.<name>"` where the
        rotor has several elements and by their own names where it has one, gravity `g`,
        and each unbalanced node's `imbalance` entry as `"imbalance_<node>.m_e"` (kg m,
        >= 0, fitted in log space) and `"imbalance_<node>.phase"` (rad, any real, fitted
        linearly in rad) (`imbalance_names`)."""
        several = len(self.elements) > 1
        out = {}
        for element in self.elements:
            for local, parameter in element.parameters.items():
                name = f"{element.name}.{local}" if several else local
                out[name] = dataclasses.replace(parameter, name=name)
        out["g"] = Parameter("g", unit="m/s^2", fit=False)
        for node in self.imbalance_nodes:
            # The unbalance's magnitude in log space (a start > 0), its direction linearly.
            mass, phase = imbalance_names(node)
            out[mass] = Parameter(mass, unit="kg m")
            out[phase] = Parameter(phase, -math.inf, unit="rad", log=False)
        if not several:  # the shorthand's order: kc, mu, delta, g, stator_*
            order = {name: k for k, name in enumerate(("kc", "mu", "delta", "g", *STATOR_FIELDS))}
            out = dict(sorted(out.items(), key=lambda item: order.get(item[0], len(order))))
        return out

    @property
    def controls(self) -> tuple[str, ...]:
        # The one rub's in the constructor's order (delta, kc, mu; `parameters` lists them in
        # identify's fit order), then g and a flexible stator's; several elements' as named.
        rub = tuple(name for name in ("delta", "kc", "mu") if name in self.parameters)
        rest = tuple(name for name in self.parameters if name not in rub)
        return ("speed_ratio", "speed") + rub + rest

    def parameter(self, name: str) -> Scalar:
        """The value (the leaf itself) of the named parameter `name` (one of `parameters`)."""
        if name not in self.parameters:
            raise self.unknown_parameter("parameter", name)
        if name == "g":
            return self.g
        if name in self._imbalance_slots:
            field, k = self._imbalance_slots[name]
            return getattr(self, field)[..., k]
        if len(self.elements) == 1:
            return self.elements[0].parameter(name)
        element, local = name.split(".", 1)
        return next(e for e in self.elements if e.name == element).parameter(local)

    def with_parameters(self, values) -> "FERotor":
        parameters = self.parameters
        for name, value in values.items():
            if name not in parameters:
                raise self.unknown_parameter("with_parameters", name)
            parameters[name].check("FERotor", value)
        slots = self._imbalance_slots
        names = tuple(n for n in values if n not in slots)
        out = self
        for name in (n for n in values if n in slots):
            # An entry of the unbalance arrays, not a leaf of its own: set by index.
            field, k = slots[name]
            value = jnp.asarray(values[name], dtype=jnp.float64)
            array = jnp.asarray(getattr(out, field), dtype=jnp.float64).at[..., k].set(value)
            out = eqx.tree_at(lambda r, field=field: getattr(r, field), out, array)
        if not names:
            return out
        new = [jnp.asarray(values[n], dtype=jnp.float64) for n in names]
        return eqx.tree_at(lambda r: [r.parameter(n) for n in names], out, new)

    @property
    def _imbalance_slots(self) -> dict[str, tuple[str, int]]:
        """Each unbalance parameter's name -> (its array field, its index there)."""
        out = {}
        for k, node in enumerate(self.imbalance_nodes):
            mass, phase = imbalance_names(node)
            out[mass], out[phase] = ("imbalance_mass", k), ("imbalance_phase", k)
        return out

    def file_entries(self) -> tuple[dict, dict]:
        """What a file (`rotorjax.save`) and a sweep store's definition hold of this rotor:
        (its static entries: nodes, modes; its array entries, None where absent), by
        name. A one-rub rotor's are the shorthand's fields (`rub_node`, `delta`, `kc`,
        `mu`, `stator_offset`, `stator_*`); a rotor with several elements has `elements`
        (each one's type, name, node, whether its stator is flexible and whether it carries
        its own law), each element's leaves as `"<name>.<field>"` (`"seal_1.kc"`,
        `"seal_1.stator_offset"`) and its own law's block `"<name>.contact"`
        (`rotorjax._model._fe._files`)."""
        return rotor_file_entries(self)

    @classmethod
    def from_file_entries(cls, static: dict, arrays: dict, members=None) -> "FERotor":
        """The rotor of a file's entries (`file_entries`; `AbstractModel.from_file_entries`),
        rebuilt by the constructor member by member of a batch, every entry checked against
        the others (node lists, shapes, member axes, a basis against M, K and `modes`).

        **Returns:** the rotor, every leaf the stored one. **Raises:** `EntryError` naming
        the entry; `ParameterError` naming the constructor's argument."""
        return rotor_from_file_entries(cls, static, arrays, members)

    def describe(self) -> dict:
        """What a sweep store records of this rotor (`AbstractModel.describe`): its type and
        its `file_entries`, scalars by value, arrays by the SHA-256 of their bytes, static
        entries by their repr."""
        out = {"type": type(self).__name__}
        static, arrays = self.file_entries()
        for name, value in {**arrays, **static}.items():
            if name in static or value is None:
                out[name] = repr(value)
            elif np.ndim(value) == 0:
                out[name] = float(value)
            else:
                a = np.ascontiguousarray(np.asarray(value, dtype=np.float64))
                out[name] = {"shape": list(a.shape), "sha256": hashlib.sha256(a).hexdigest()}
        return out

    @property
    def clearance(self) -> Scalar:
        """The primary rub's clearance `delta` (m): the unit of the analyses' scaled states."""
        return self.delta

    @property
    def nodes(self) -> int:
        """The number of nodes."""
        return self.M.shape[0] // self.dofs_per_node

    def observed_at(self, node: int | None = None) -> "FERotor":
        """This rotor observed at `node` (a bearing probe's node, say; None: the rub node):
        the same model, whose `output` (what a `Response`'s `waveform` and `poincare` hold
        and the analyses read) is `node`'s $(u_x, u_x', u_y, u_y')$. The rub stays at
        `rub_node`."""
        node = self.rub_node if node is None else _check_node("node", node, self.nodes)
        observed = copy.copy(self)
        # A static field: the same model (the same leaves), another output map.
        object.__setattr__(observed, "probe_node", node)
        return observed

    @property
    def observes_rub(self) -> bool:
        """Whether the observed radius over `delta` says where the rotor is in contact: the
        observed node (`probe_node`) is the rub node, and every other element with a
        clearance acts there too, about the same centre, with a clearance no smaller than
        the primary rub's (a rub elsewhere, or a tighter one, touches where the observed
        radius does not say). False where those values are traced."""
        if not (self.probe_node is None or self.probe_node == self.rub_node):
            return False
        primary = self.elements[0]
        delta, centre = concrete_value(primary.clearance), concrete_value(primary.centre)
        for element in self.elements[1:]:
            if element.clearance is None:
                continue
            clearance, other = concrete_value(element.clearance), concrete_value(element.centre)
            if element.node != primary.node or any(
                v is None for v in (delta, centre, clearance, other)
            ):
                return False
            if not (np.all(clearance >= delta) and np.array_equal(other, centre)):
                return False
        return True

    @property
    def stator_centre(self) -> tuple:
        """The stator's centre at rest, `stator_offset` (m)."""
        return (self.stator_offset[0], self.stator_offset[1])

    def node_output(self, states, node: int) -> State:
        """Node `node`'s $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        # One product (not two and a stack): fewer kernels in a solve's step.
        return states[..., : 2 * self.coordinates] @ self._node_map(node)

    def output(self, states) -> State:
        """The observed node's (`probe_node`, by default the rub node's)
        $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        node = self.rub_node if self.probe_node is None else self.probe_node
        return self.node_output(states, node)

    def rub_output(self, states) -> State:
        """The rub node's $(u_x, u_x', u_y, u_y')$ of `states` (..., `state_size`)."""
        return self.node_output(states, self.rub_node)

    def own_states(self, states, element: int = 0):
        """Element `element`'s own states of `states` (..., `state_size`): a flexible
        stator's $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$; empty for an element without."""
        start, stop = self._own_slices()[element]
        return jnp.asarray(states)[..., start:stop]

    def element_output(self, states, element: int = 0) -> State:
        r"""Element `element`'s node's $(u_x, u_x', u_y, u_y')$ as its force reads it, of
        `states` (..., `state_size`): a rub's relative to its stator's centre,
        $w = u - u_s - o$, $w' = u' - u_s'$."""
        e = self.elements[element]
        return e.relative(self.node_output(states, e.node), self.own_states(states, element))

    def stator_output(self, states) -> State:
        r"""The primary rub's stator's $(u_{sx}, u_{sx}', u_{sy}, u_{sy}')$ (m, primes
        $d/d\tau$) of `states` (..., `state_size`), from its rest position (the offset not
        included): a flexible stator's four states, zeros for a rigid stator."""
        states = jnp.asarray(states)
        if self.elements[0].state_size == 0:
            return jnp.zeros(states.shape[:-1] + (4,), states.dtype)
        return self.own_states(states, 0)

    def contact_output(self, states) -> State:
        r"""The primary rub's node's $(w_x, w_x', w_y, w_y')$ relative to its stator's
        centre, of `states` (..., `state_size`): $w = u_{rub} - u_s - o$,
        $w' = u_{rub}' - u_s'$ (`rotorjax._model._elements._rub`), what its law acts on."""
        return self.element_output(states, 0)

    @classmethod
    def from_ross(
        cls,
        rotor,
        speed=None,
        *,
        elements: tuple | None = None,
        rub_node: int | None = None,
        delta=None,
        kc=None,
        mu=None,
        imbalance: dict | None = None,
        g: float = 0.0,
        probe_node: int | None = None,
        modes: int | None = None,
        probe_nodes: tuple = (),
        stator_offset=(0.0, 0.0),
        stator_mass=None,
        stator_kx=None,
        stator_ky=None,
        stator_cx=None,
        stator_cy=None,
    ) -> "FERotor":
        r"""The lateral `FERotor` of a ROSS rotor (`ross.Rotor`, ROSS 2.3: `pip install
        rotorjax[ross]`), with its force `elements` (or the one rub at `rub_node`).

        ROSS's matrices (`Rotor.M`, `K`, `C`, `G`) are taken as they are, in ROSS's sign
        convention, which is `FERotor`'s, keeping each node's $(x, y, \alpha, \beta)$ and
        dropping its axial and torsional DOFs (refused where the matrices couple them to the
        lateral ones). Node $k$ of the FERotor is ROSS's node $k$.

        **Arguments:**

        - `rotor`: the `ross.Rotor`, or the path of a ROSS rotor file (`.toml`, what
          `Rotor.save` writes; read by `ross.Rotor.load` once checked to be TOML with the
          `[parameters]` table: a `ValueError` naming the file and what it lacks or what
          ROSS's reader refused otherwise, `FileNotFoundError` for no such file).
        - `speed`: the shaft speed (rad/s) at which speed-dependent bearings are evaluated
          (their stiffness, damping and mass at that frequency, as ROSS's
          `run_modal(speed)` does); the FERotor then holds those values at every speed.
          None: the bearings' only value, where none depends on speed (otherwise a
          `ValueError` naming `speed`).
        - `elements`, `rub_node`, `delta`, `kc`, `mu`, `imbalance`, `g`, `probe_node`, `modes`,
          `probe_nodes`, `stator_offset`, `stator_mass`, `stator_kx`, `stator_ky`,
          `stator_cx`, `stator_cy`: as `FERotor` (`modes=k`: the reduced model of its k
          lowest modes).

        **Returns:** the `FERotor`. Without ROSS, an `ImportError` saying `pip install
        rotorjax[ross]`.
        """
        from ._ross import ross_matrices, ross_rotor

        if isinstance(rotor, str | os.PathLike):
            rotor = ross_rotor(rotor)
        matrices = ross_matrices(rotor, speed)
        return cls(
            **matrices,
            elements=elements,
            rub_node=rub_node,
            delta=delta,
            kc=kc,
            mu=mu,
            imbalance=imbalance,
            g=g,
            probe_node=probe_node,
            modes=modes,
            probe_nodes=probe_nodes,
            stator_offset=stator_offset,
            stator_mass=stator_mass,
            stator_kx=stator_kx,
            stator_ky=stator_ky,
            stator_cx=stator_cx,
            stator_cy=stator_cy,
        )

    @property
    def has_modes(self) -> bool:
        return True

    def linearised(self, speed) -> tuple[np.ndarray, np.ndarray]:
        r"""The stiffness and damping matrices (N/m, N s/m) of the rotor linearised at shaft
        speed `speed` (rad/s): $K$ and $C$ with, at each journal bearing's node (an element
        that lends the structure its support, `static_support`), the film's
        $K_b = -\partial f/\partial u$ and $C_b = -\partial f/\partial \dot u$ at the
        rotor's static equilibrium at that speed (`equilibrium_solve`); $K$ and $C$ as they
        are for a rotor without bearings. The rubs are left out (the rotor without contact).
        **Raises:** `RuntimeError` where the equilibrium is not found. NumPy."""
        from ._modal import check_speed

        speed = check_speed("FERotor.linearised", speed)
        K, C = np.array(self.K, dtype=float), np.array(self.C, dtype=float)
        bearings = [k for k, e in enumerate(self.elements) if e.static_support(speed) is not None]
        if not bearings:
            return K, C
        state, ok, residual = self.equilibrium_solve(HardContact(), speed)
        if not bool(ok):
            raise RuntimeError(
                f"FERotor.linearised: no static equilibrium at speed {speed:.6g} rad/s "
                f"(residual {float(residual):.3g} clearances); the bearings cannot be linearised"
            )
        for k in bearings:
            element = self.elements[k]
            node = self.element_output(state, k)

            def force(node_state, element=element, k=k):
                own = self.own_states(state, k)
                relative = element.relative(node_state, own)
                fx, fy, _ = element.force(relative, own, HardContact(), speed)
                return jnp.stack([fx, fy])

            jac = np.asarray(jax.jacfwd(force)(node))  # over (u_x, u_x', u_y, u_y'), ' = d/dtau
            rows = [self._dof(element.node, 0), self._dof(element.node, 1)]
            K[np.ix_(rows, rows)] -= jac[:, [0, 2]]
            C[np.ix_(rows, rows)] -= jac[:, [1, 3]] / speed
        return K, C

    def natural_frequencies(self, speed) -> np.ndarray:
        r"""The damped natural frequencies (rad/s) without contact at shaft speed `speed`
        (rad/s), ascending: $\operatorname{Im}\lambda > 0$ of the eigenvalues of
        $M \ddot q + (C + \Omega G)\dot q + K q = 0$, ROSS's `run_modal` `wd` of the
        underdamped modes (`rotorjax._model._fe._modal`: overdamped modes,
        $-\operatorname{Re} \lambda \ge$ `OVERDAMPED` $\operatorname{Im}\lambda$, and
        rigid-body modes are left out). With journal bearings, $K$ and $C$ are the rotor's
        `linearised` at that speed. NumPy, not differentiable."""
        return self.mode_shapes(speed).frequencies

    def stability_threshold(self, speeds) -> float | None:
        r"""The lowest shaft speed (rad/s) in the range of `speeds` (increasing) at which
        the least-damped mode's logarithmic decrement (`mode_shapes`) crosses zero: the
        onset of oil whirl on journal bearings. Bracketed by `speeds` and refined by the
        Illinois method to 1e-12 relative; None where every mode is damped over the whole
        range, `speeds[0]` where the rotor is unstable there already."""
        from ._modal import illinois, check_speeds

        speeds = check_speeds("stability_threshold", speeds)

        def least(n):
            return float(np.min(self.mode_shapes(n).log_decrements))

        values = [least(n) for n in speeds]
        if values[0] <= 0:
            return float(speeds[0])
        for i in range(len(speeds) - 1):
            if values[i + 1] <= 0:
                return float(illinois(least, speeds[i], speeds[i + 1]))
        return None

    def mode_shapes(self, speed, modes: int | None = None):
        r"""The `modes` lowest modes (None: all) without contact at shaft speed `speed`
        (rad/s), ascending in damped natural frequency.

        **Returns:** a `ModeShapes` (`rotorjax._model._fe._modal`): `frequencies` (rad/s),
        `damping_ratios`, `log_decrements`, `shapes` (complex, (modes, nodes, DOFs a
        node), the largest translation of each 1) and `forward` (whether each whirls
        forward)."""
        from ._modal import modal_analysis

        K, C = self.linearised(speed)
        return modal_analysis(self.M, K, C, self.G, speed, self.dofs_per_node, modes)

    def critical_speeds(self, speeds, modes: int | None = None) -> np.ndarray:
        r"""The critical speeds (rad/s) in the range of `speeds` (rad/s, increasing):
        where one of the `modes` lowest damped natural frequencies (None: every one found
        at all of `speeds`) equals the shaft speed, the 1x line of a Campbell diagram,
        bracketed by `speeds` and solved to 1e-12 relative. Ascending."""
        from ._modal import check_speeds, critical_speeds

        speeds = check_speeds("critical_speeds", speeds)
        if modes is None:
            modes = min(self.natural_frequencies(n).size for n in speeds)
            if modes == 0:  # no oscillating mode (a rigid free body): no critical speed
                return np.zeros(0)
        self.mode_shapes(speeds[0], modes)  # checks `modes`
        return critical_speeds(self.natural_frequencies, speeds, modes)

    def equilibrium_solve(self, contact: AbstractContact = HardContact(), speed=None):
        r"""The static equilibrium with contact $K q = f_g + f_c$ at the rub node
        (`x0="equilibrium"`), by static condensation onto the rub node's $(x, y)$ and
        Newton's method: (the state, found, the residual in clearances); `speed` (rad/s):
        the shaft speed, which a journal bearing's film at rest needs. The state is
        $(q, 0)$, or for a reduced model $(\eta, 0)$ with $\eta = T^T M q$: the
        equilibrium lies in the span of the static correction (gravity's and the rub
        node's load shapes), so the projection is exact."""
        if speed is not None:  # traced, so that each speed does not compile anew
            speed = jnp.asarray(speed, dtype=jnp.float64)
        state, ok, residual = condensed_equilibrium_solve(self, contact, speed)
        dofs = self.M.shape[0]
        if self.basis is not None:
            q = state[:dofs]
            eta = self.basis.T @ (self.M @ q)
            state = jnp.concatenate([eta, jnp.zeros_like(eta), state[2 * dofs :]])
        return state, ok, residual


def _block_diagonal(a, b):
    out = np.zeros((a.shape[0] + b.shape[0], a.shape[1] + b.shape[1]))
    out[: a.shape[0], : a.shape[1]] = a
    out[a.shape[0] :, a.shape[1] :] = b
    return out


class _Projected(eqx.Module):
    r"""The FE rotor's matrices and loads in the integrated coordinates, premultiplied by
    $M^{-1}$ and formed once per solve (`FERotor.vector_field`): the operator (state x
    (3 coordinates + 4 elements)) that maps the state $z = (q, q', \dots)$ to
    $(M^{-1}K q, M^{-1}C q', M^{-1}G q')$ and each element's node's
    $(u_x, u_x', u_y, u_y')$, which the field applies in one matrix product (under `vmap`
    over speeds one product over the batch: on the CPU a step's cost follows its kernels
    more than their arithmetic); $M^{-1} f_g$; the unbalance's coefficients of $\cos\tau$,
    $\sin\tau$ (over $n^2$); and, per element, $M^{-1}$ times the transpose of its
    node's two rows (its force's load)."""

    operator: Float[Array, "state 3*coordinates+4*elements"]
    gravity: Float[Array, " coordinates"]
    cos_load: Float[Array, " coordinates"]
    sin_load: Float[Array, " coordinates"]
    loads: tuple


class _FEField(eqx.Module):
    r"""The FE rotor's right-hand side for one contact law and speed (`FERotor.vector_field`),
    full order or reduced (`_Projected`): the linear structure plus every element's force
    at its node, with the elements' switching function.

    `law`: the analysis's contact law (an element without its own uses it)."""

    rotor: FERotor
    speed: Scalar
    projected: _Projected
    law: AbstractContact
    fast_forcing: bool = eqx.field(static=True, default=False)

    def __call__(self, tau, z, args=None):
        rotor, n, p = self.rotor, self.speed, self.projected
        size = rotor.coordinates
        products = z @ p.operator
        static, own_rates = p.gravity, []
        for k, (element, load) in enumerate(zip(rotor.elements, p.loads)):
            own = rotor.own_states(z, k)
            node = products[3 * size + 4 * k : 3 * size + 4 * k + 4]
            fx, fy, rates = element.force(element.relative(node, own), own, self.law, n)
            static = static + load[:, 0] * fx + load[:, 1] * fy
            if rates is not None:
                own_rates.append(rates)
        if self.fast_forcing:
            sin_tau, cos_tau = sincos(tau)
        else:
            sin_tau, cos_tau = jnp.sin(tau), jnp.cos(tau)
        unbalance = p.cos_load * cos_tau + p.sin_load * sin_tau
        stiffness, damping = products[:size], products[size : 2 * size]
        linear = stiffness / n**2 + damping / n + products[2 * size : 3 * size]
        v = z[size : 2 * size]
        return jnp.concatenate([v, static / n**2 - linear + unbalance, *own_rates])

    def switching(self, z):
        r"""The switching function and its $\tau$-derivative, or None where no element's
        force has a kink (`VectorField.switching`). With several kinked elements, the
        product of their functions each over its clearance, $g = \prod_i g_i/\delta_i$:
        smooth, zero exactly where one of them is (so that the step controller sees every
        element's crossing), and of order one."""
        rotor, parts = self.rotor, []
        # The field's own product, sliced: at a stage's state (a step's end) XLA then
        # computes the product once for both.
        nodes = (z @ self.projected.operator)[..., 3 * rotor.coordinates :]
        for k, element in enumerate(rotor.elements):
            own = rotor.own_states(z, k)
            part = element.switching(element.relative(nodes[4 * k : 4 * k + 4], own), self.law)
            if part is not None:
                parts.append((part, element.clearance))
        if not parts:
            return None
        if len(parts) == 1:
            return parts[0][0]
        g, dg = jnp.ones(()), jnp.zeros(())
        for (gi, dgi), scale in parts:
            g, dg = g * (gi / scale), dg * (gi / scale) + g * (dgi / scale)
        return g, dg
