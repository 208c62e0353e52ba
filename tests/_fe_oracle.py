"""An independent full-order integrator of a finite-element rotor with a rub at one node.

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
  (s_x, s_x_dot, s_y, s_y_dot) follows (q, q_dot) in the oracle's state.

Every crossing of the clearance r = delta, where the force's slope jumps, is located by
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


class Rotor:
    """The matrices and the rub of an FE rotor, and its right-hand side in physical time.

    ``imbalance``: {node: (m_e (kg m), phase (rad))}; ``speed``: n (rad/s)."""

    def __init__(
        self,
        M,
        K,
        C,
        G,
        *,
        rub_node,
        delta,
        kc,
        mu,
        imbalance,
        g,
        speed,
        offset=(0, 0),
        stator=None,
    ):
        self.M, self.K = np.asarray(M, float), np.asarray(K, float)
        dofs = self.M.shape[0]
        self.C = np.zeros((dofs, dofs)) if C is None else np.asarray(C, float)
        self.G = np.zeros((dofs, dofs)) if G is None else np.asarray(G, float)
        self.per_node = 2 if dofs == 2 else 4
        self.rub = (self.per_node * rub_node, self.per_node * rub_node + 1)
        self.delta, self.kc, self.mu = float(delta), float(kc), float(mu)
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
        self.offset = np.asarray(offset, float)
        # stator: None (rigid) or dict(mass=, kx=, ky=, cx=, cy=).
        self.stator = None if stator is None else {k: float(v) for k, v in stator.items()}

    def relative(self, z):
        """The rub node's displacement and velocity relative to the stator's centre:
        (u_x, u_y, v_x, v_y), m and m/s."""
        d = self.dofs
        u = np.array([z[self.rub[0]], z[self.rub[1]]]) - self.offset
        v = np.array([z[d + self.rub[0]], z[d + self.rub[1]]])
        if self.stator is not None:
            s = z[2 * d :]
            u = u - np.array([s[0], s[2]])
            v = v - np.array([s[1], s[3]])
        return u[0], u[1], v[0], v[1]

    def contact(self, z):
        """The contact force's (F_x, F_y) (N) on the rotor at the rub node."""
        ux, uy, _, _ = self.relative(z)
        r = math.hypot(ux, uy)
        if r <= self.delta:
            return 0.0, 0.0
        s = self.kc * (r - self.delta) / r
        return s * (self.mu * uy - ux), s * (-uy - self.mu * ux)

    def rhs(self, t, z):
        """d(q, q_dot)/dt."""
        q, v = z[: self.dofs], z[self.dofs : 2 * self.dofs]
        force = self.weight - self.K @ q - self.damping @ v
        force += self.n**2 * (self.a * math.cos(self.n * t) + self.b * math.sin(self.n * t))
        fx, fy = self.contact(z)
        force[self.rub[0]] += fx
        force[self.rub[1]] += fy
        rates = [v, self.inverse_mass @ force]
        if self.stator is not None:
            st, (sx, vx, sy, vy) = self.stator, z[2 * self.dofs :]
            ax = (-fx - st["kx"] * sx - st["cx"] * vx) / st["mass"]
            ay = (-fy - st["ky"] * sy - st["cy"] * vy) / st["mass"]
            rates.append(np.array([vx, ax, vy, ay]))
        return np.concatenate(rates)

    def gap(self, t, z):
        """r - delta at the rub node, relative to the stator's centre (m): the event."""
        ux, uy, _, _ = self.relative(z)
        return math.hypot(ux, uy) - self.delta


def static_state(rotor: Rotor):
    """K q = f_g, zero velocity: the default start (the stator ignored)."""
    q = np.linalg.solve(rotor.K, rotor.weight)
    return np.concatenate([q, np.zeros_like(q), np.zeros(0 if rotor.stator is None else 4)])


def _advance(rotor: Rotor, z, start, stop, rtol, atol, method, crossings):
    """The state at t = ``stop`` from ``z`` at ``start``, restarted at every crossing of the
    clearance (appended to ``crossings``)."""
    while start < stop:
        r = rotor.gap(start, z) + rotor.delta
        ux, uy, vx, vy = rotor.relative(z)
        radial = ux * vx + uy * vy
        # Watch for the crossing out of the side the state is on, or leaving it (the radial
        # velocity's sign) when it sits on the clearance.
        outside = r > rotor.delta if abs(r - rotor.delta) > 1e-8 * rotor.delta else radial > 0

        def event(t, y):
            return rotor.gap(t, y)

        event.terminal = True
        event.direction = -1.0 if outside else 1.0
        sol = solve_ivp(
            rotor.rhs, (start, stop), z, method=method, events=event, rtol=rtol, atol=atol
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
        if rotor.stator is not None:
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
    s = np.asarray(states)[:, 2 * rotor.dofs :]
    return np.stack([s[:, 0], s[:, 1] / rotor.n, s[:, 2], s[:, 3] / rotor.n], axis=-1)


def tau_samples(revolutions, keep, samples_per_revolution):
    """rotorjax's sample times in tau (`simulate`'s kept leg): ``samples_per_revolution`` a
    revolution over the last ``keep`` of ``revolutions``."""
    skip = revolutions - keep
    return TWO_PI * (skip + np.arange(keep * samples_per_revolution) / samples_per_revolution)
