"""An independent full-order integrator of a finite-element rotor with rubs at its nodes.

Written from the equations of motion in physical time t (s), with NumPy and SciPy only: it
imports neither rotorjax nor JAX (as `tests/_oracle.py` for the two-DOF rotor), and it
integrates the untransformed system, not rotorjax's scaled form in tau = n t::

    M q'' + (C + n G) q' + K q = f_g + f_u(t) + f_c(q, q')

- q: the DOFs, 4 a node in the order (x, y, alpha, beta) (or (x, y) for a one-node rotor given
  2x2 matrices), node k's x at row dofs_per_node * k;
- f_g = -g M e_y, e_y one at every y DOF (the weight along -y);
- f_u: m_e n^2 (cos(n t + phase), sin(n t + phase)) at each unbalanced node's x, y;
- f_c: the paper's contact law (Eqs. (3)-(9) of Varney & Green 2015, rotorjax's
  ``HardContact()`` with Coulomb friction) at the rub node's (u_x, u_y), r = |u|:

      F_N = kc (r - delta) if r > delta else 0,
      F_x = (F_N / r) (mu u_y - u_x),   F_y = (F_N / r) (-u_y - mu u_x)

  (the friction opposes the counter-clockwise surface velocity of a shaft turning at n > 0);
- the stator: its centre at rest is offset by o = (o_x, o_y) (m), and a flexible stator is a
  mass m_s on springs k_sx, k_sy and dampers c_sx, c_sy to the ground, without gravity,

      m_s s'' + c_s s' + k_s s = -f_c   (per direction),

  so that the law above acts on u = (rub node's x, y) - s - o; the stator's state
  (s_x, s_x_dot, s_y, s_y_dot) follows (q, q_dot) in the oracle's state;
- several rubs (``rubs=``): each its own node, law parameters and stator, their forces
  summed, each flexible stator's four states after (q, q_dot) in the order of the rubs.

Every crossing of a clearance r = delta, where the force's slope jumps, is located by
``solve_ivp``'s event and the integration restarted there; every requested time is an
integration end point (DOP853, rtol 1e-12 by default).

:func:`integrate` returns whole states (q, q_dot) in physical time; :func:`node_columns`
gives a node's (u_x, u_x', u_y, u_y') with the primes d/dtau = (1/n) d/dt (rotorjax's
`output` columns); :func:`static_state` is the default start, K q = f_g at rest.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

TWO_PI = 2.0 * math.pi


class _Rub:
    """One rub: its node's x, y rows, clearance, stiffness, friction, stator centre and
    flexible stator (None or dict(mass=, kx=, ky=, cx=, cy=)) with the first index of its
    four states in the oracle's state (set by ``Rotor``)."""

    def __init__(self, per_node, node, delta, kc, mu, offset=(0, 0), stator=None):
        self.rows = (per_node * node, per_node * node + 1)
        self.delta, self.kc, self.mu = float(delta), float(kc), float(mu)
        self.offset = np.asarray(offset, float)
        self.stator = None if stator is None else {k: float(v) for k, v in stator.items()}
        self.at = None


class Rotor:
    """The matrices and the rubs of an FE rotor, and its right-hand side in physical time.

    One rub: ``rub_node``, ``delta``, ``kc``, ``mu``, ``offset``, ``stator``; several:
    ``rubs``, a list of dict(node=, delta=, kc=, mu=, offset=, stator=) (each flexible
    stator's four states follow (q, q_dot) in the order of the list).
    ``imbalance``: {node: (m_e (kg m), phase (rad))}; ``speed``: n (rad/s)."""

    def __init__(
        self,
        M,
        K,
        C,
        G,
        *,
        rub_node=None,
        delta=None,
        kc=None,
        mu=None,
        imbalance,
        g,
        speed,
        offset=(0, 0),
        stator=None,
        rubs=None,
    ):
        self.M, self.K = np.asarray(M, float), np.asarray(K, float)
        dofs = self.M.shape[0]
        self.C = np.zeros((dofs, dofs)) if C is None else np.asarray(C, float)
        self.G = np.zeros((dofs, dofs)) if G is None else np.asarray(G, float)
        self.per_node = 2 if dofs == 2 else 4
        if rubs is None:
            rubs = [dict(node=rub_node, delta=delta, kc=kc, mu=mu, offset=offset, stator=stator)]
        self.rubs = [_Rub(self.per_node, **rub) for rub in rubs]
        at = 2 * dofs
        for rub in self.rubs:
            if rub.stator is not None:
                rub.at, at = at, at + 4
        self.size = at
        # The first rub's, as the one-rub oracle's attributes.
        first = self.rubs[0]
        self.rub, self.delta, self.kc, self.mu = first.rows, first.delta, first.kc, first.mu
        self.offset, self.stator = first.offset, first.stator
        self.n = float(speed)
        e_y = np.zeros(dofs)
        e_y[1 :: self.per_node] = 1.0
        self.weight = -float(g) * self.M @ e_y
        # Unbalance: n^2 (a cos(n t) + b sin(n t)).
        self.a, self.b = np.zeros(dofs), np.zeros(dofs)
        for node, (m_e, phase) in imbalance.items():
            x, y = self.per_node * node, self.per_node * node + 1
            self.a[x] += m_e * math.cos(phase)
            self.a[y] += m_e * math.sin(phase)
            self.b[x] -= m_e * math.sin(phase)
            self.b[y] += m_e * math.cos(phase)
        self.inverse_mass = np.linalg.inv(self.M)
        self.damping = self.C + self.n * self.G
        self.dofs = dofs

    def relative(self, z, k=0):
        """Rub ``k``'s node's displacement and velocity relative to its stator's centre:
        (u_x, u_y, v_x, v_y), m and m/s."""
        d, rub = self.dofs, self.rubs[k]
        u = np.array([z[rub.rows[0]], z[rub.rows[1]]]) - rub.offset
        v = np.array([z[d + rub.rows[0]], z[d + rub.rows[1]]])
        if rub.stator is not None:
            s = z[rub.at : rub.at + 4]
            u = u - np.array([s[0], s[2]])
            v = v - np.array([s[1], s[3]])
        return u[0], u[1], v[0], v[1]

    def contact(self, z, k=0):
        """Rub ``k``'s contact force (F_x, F_y) (N) on the rotor at its node."""
        rub = self.rubs[k]
        ux, uy, _, _ = self.relative(z, k)
        r = math.hypot(ux, uy)
        if r <= rub.delta:
            return 0.0, 0.0
        s = rub.kc * (r - rub.delta) / r
        return s * (rub.mu * uy - ux), s * (-uy - rub.mu * ux)

    def rhs(self, t, z):
        """d(q, q_dot, stators)/dt."""
        q, v = z[: self.dofs], z[self.dofs : 2 * self.dofs]
        force = self.weight - self.K @ q - self.damping @ v
        force += self.n**2 * (self.a * math.cos(self.n * t) + self.b * math.sin(self.n * t))
        stators = []
        for k, rub in enumerate(self.rubs):
            fx, fy = self.contact(z, k)
            force[rub.rows[0]] += fx
            force[rub.rows[1]] += fy
            if rub.stator is not None:
                st, (sx, vx, sy, vy) = rub.stator, z[rub.at : rub.at + 4]
                ax = (-fx - st["kx"] * sx - st["cx"] * vx) / st["mass"]
                ay = (-fy - st["ky"] * sy - st["cy"] * vy) / st["mass"]
                stators.append(np.array([vx, ax, vy, ay]))
        return np.concatenate([v, self.inverse_mass @ force, *stators])

    def gap(self, t, z, k=0):
        """r - delta at rub ``k``'s node, relative to its stator's centre (m): the event."""
        ux, uy, _, _ = self.relative(z, k)
        return math.hypot(ux, uy) - self.rubs[k].delta


def static_state(rotor: Rotor):
    """K q = f_g, zero velocity: the default start (the stator ignored)."""
    q = np.linalg.solve(rotor.K, rotor.weight)
    return np.concatenate([q, np.zeros_like(q), np.zeros(rotor.size - 2 * rotor.dofs)])


def _advance(rotor: Rotor, z, start, stop, rtol, atol, method, crossings):
    """The state at t = ``stop`` from ``z`` at ``start``, restarted at every crossing of a
    rub's clearance (appended to ``crossings``)."""
    while start < stop:
        events = []
        for k, rub in enumerate(rotor.rubs):
            r = rotor.gap(start, z, k) + rub.delta
            ux, uy, vx, vy = rotor.relative(z, k)
            radial = ux * vx + uy * vy
            # Watch for the crossing out of the side the state is on, or leaving it (the
            # radial velocity's sign) when it sits on the clearance.
            outside = r > rub.delta if abs(r - rub.delta) > 1e-8 * rub.delta else radial > 0

            def event(t, y, k=k):
                return rotor.gap(t, y, k)

            event.terminal = True
            event.direction = -1.0 if outside else 1.0
            events.append(event)
        sol = solve_ivp(
            rotor.rhs, (start, stop), z, method=method, events=events, rtol=rtol, atol=atol
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        if sol.status == 0:
            return sol.y[:, -1]
        # The state at the crossing from a solve that ends there, not the dense output's.
        span = (float(sol.t[-2]), float(sol.t[-1]))
        last = solve_ivp(rotor.rhs, span, sol.y[:, -2], method=method, rtol=rtol, atol=atol)
        start, z = float(sol.t[-1]), last.y[:, -1]
        crossings.append(start)
    return z


def integrate(rotor: Rotor, z0, t, rtol=1e-12, atol=None, method="DOP853"):
    """Whole states (q, q_dot) at the increasing times ``t`` >= 0 (s), shape (len(t), 2 dofs),
    from ``z0`` at t = 0; and the times of the clearance crossings.

    ``atol``: per component (default 1e-9 delta on displacements and rotations alike, and n
    times it on velocities, so that the error control matches a tolerance in tau = n t).
    """
    if atol is None:
        atol = np.concatenate([np.full(rotor.dofs, 1e-9), np.full(rotor.dofs, rotor.n * 1e-9)])
        for rub in rotor.rubs:
            if rub.stator is not None:
                atol = np.concatenate([atol, [1e-9, rotor.n * 1e-9, 1e-9, rotor.n * 1e-9]])
        atol = atol * rotor.delta
    z, start = np.asarray(z0, dtype=np.float64), 0.0
    states, crossings = [], []
    for stop in np.asarray(t, dtype=np.float64):
        z = _advance(rotor, z, start, float(stop), rtol, atol, method, crossings)
        start = float(stop)
        states.append(z)
    return np.array(states), np.array(crossings)


def node_columns(rotor: Rotor, states, node):
    """Node ``node``'s (u_x, u_x', u_y, u_y') of whole states, primes d/dtau = (1/n) d/dt."""
    x, y = rotor.per_node * node, rotor.per_node * node + 1
    d = rotor.dofs
    s = np.asarray(states)
    return np.stack([s[:, x], s[:, d + x] / rotor.n, s[:, y], s[:, d + y] / rotor.n], axis=-1)


def stator_columns(rotor: Rotor, states):
    """The stator's (s_x, s_x', s_y, s_y') of whole states, primes d/dtau = (1/n) d/dt."""
    s = np.asarray(states)[:, 2 * rotor.dofs : 2 * rotor.dofs + 4]
    return np.stack([s[:, 0], s[:, 1] / rotor.n, s[:, 2], s[:, 3] / rotor.n], axis=-1)


def tau_samples(revolutions, keep, samples_per_revolution):
    """rotorjax's sample times in tau (`simulate`'s kept leg): ``samples_per_revolution`` a
    revolution over the last ``keep`` of ``revolutions``."""
    skip = revolutions - keep
    return TWO_PI * (skip + np.arange(keep * samples_per_revolution) / samples_per_revolution)
