r"""The force-element interface: a nonlinear force at one node of a linear structure.

An element (`AbstractElement`) acts at one node of a rotor (`FERotor`) and reads that
node's $(u_x, u_x', u_y, u_y')$ (m, primes $d/d\tau$, $\tau = n t$) and, where it has
them, its own states (a flexible stator's), which follow the structure's in the
integrated state. It gives the force $(f_x, f_y)$ (N) on the node, the rates of its own
states, its named scalar parameters with their valid ranges (`Parameter`: what a sweep
varies and `identify` fits) and, for a force with a kink, its switching function for the
step controller (`rotorjax._integrate._controller`).
"""

import abc

import equinox as eqx
import jax.numpy as jnp

from ..._custom_types import Scalar, State
from .._contact import AbstractContact
from .._entries import file_root
from .._interface import DIVERGENCE_CLEARANCES, DIVERGENCE_STATIC, Parameter


@file_root
class AbstractElement(eqx.Module):
    """A force element at one node (module docstring).

    - `node`: the node it acts at (static); `name`: its name, which prefixes its
      parameters' names in a rotor with several elements (`"seal_1.kc"`).
    """

    node: eqx.AbstractVar[int]
    name: eqx.AbstractVar[str]

    @property
    @abc.abstractmethod
    def parameters(self) -> dict[str, Parameter]:
        """The element's named scalar parameters (local name -> `Parameter`)."""

    @abc.abstractmethod
    def parameter(self, name: str) -> Scalar:
        """The leaf of the local parameter `name` (itself, so that `eqx.tree_at` can
        replace it)."""

    @property
    def state_size(self) -> int:
        """The number of the element's own states (0: none)."""
        return 0

    @property
    def clearance(self) -> Scalar | None:
        """The radial clearance (m) of an element with one, else None."""
        return None

    def divergence_bound(self, static) -> Scalar:
        r"""The deflection (m) from its centre beyond which a solve stops as diverged, given
        the node's static deflection `static` (m): $\max(100\,\delta, 10\,|w_s|)$ for an
        element with a clearance $\delta$, $10\,|w_s|$ without one."""
        clearance = self.clearance
        clearance = 0.0 if clearance is None else DIVERGENCE_CLEARANCES * clearance
        return jnp.maximum(clearance, DIVERGENCE_STATIC * static)

    def start_bound(self, static) -> Scalar:
        """The deflection (m) from its centre beyond which a given start is most likely a
        unit slip (simulate warns): a tenth of `divergence_bound`."""
        return self.divergence_bound(static) / DIVERGENCE_CLEARANCES * 10.0

    def law(self, contact: AbstractContact) -> AbstractContact:
        """The contact law the element uses when an analysis is given `contact`."""
        return contact

    def own_law(self) -> AbstractContact | None:
        """The element's own contact law, which a file stores with it; None (default): it
        takes the analysis's, or has none."""
        return None

    def file_arrays(self) -> dict:
        """The element's array entries in a file, by local name: its parameters' leaves
        (themselves, so that `eqx.tree_at` can replace them)."""
        return {local: self.parameter(local) for local in self.parameters}

    def relative(self, node_state: State, own) -> State:
        """The node's $(u_x, u_x', u_y, u_y')$ as the element's force reads it (relative to
        a stator's centre, say), from `node_state` and the element's states `own`."""
        return node_state

    @abc.abstractmethod
    def force(self, relative: State, own, contact: AbstractContact, speed: Scalar):
        """The force on the node and the rates of the element's states: `(fx, fy, rates)`,
        `rates` None for an element without states. `relative`: from `relative`;
        `contact`: the analysis's law (`law`); `speed`: $n$ (rad/s)."""

    def switching(self, relative: State, contact: AbstractContact):
        """`(g, dg/dtau)` of the element's switching function, or None for a smooth force."""
        return None

    # The static balance (`x0="equilibrium"`, `condensed_equilibrium_solve`).

    @property
    def centre(self):
        """The centre $(o_x, o_y)$ (m) that the element's static force is measured from."""
        return jnp.zeros(2)

    def compliance(self):
        """The element's own static compliance (2, 2) (m/N) in series with the node's."""
        return jnp.zeros((2, 2))

    def static_force(self, ux, uy, contact: AbstractContact, speed=None):
        """The force `(fx, fy)` (N) at rest at the displacement `(ux, uy)` from `centre`,
        the shaft turning at `speed` (rad/s; None where not given)."""
        raise TypeError(f"{type(self).__name__} has no static force (x0='equilibrium')")

    def static_support(self, speed) -> Scalar | None:
        """A stiffness (N/m) the static balance lends the structure at the element's node
        and gives back in its force (`condensed_equilibrium_solve`), for an element that may
        be the structure's only support; None (default): none."""
        return None

    def static_start(self, static):
        """Newton's start for the element's displacement `(ux, uy)` at rest from the
        structure's static deflection `static` there (default: `static` itself)."""
        return static

    def static_states(self, force):
        """The element's own states at rest under its force `force` (fx, fy)."""
        return jnp.zeros(self.state_size)
