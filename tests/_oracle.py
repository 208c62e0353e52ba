"""The independent oracle the tests (and the benchmarks) compare rotorjax with.

Written straight from the paper's equations (Eqs. (10)-(13) of Varney & Green,
"Rotor-stator contact", 2015) with NumPy and SciPy only: it imports neither rotorjax nor
JAX, so a mistake in rotorjax's model or solver cannot be copied into it, and it needs
nothing beyond what the `[test]` extra installs.

Model, in the non-dimensional time tau = n t (Eqs. (12)-(13)), with the state
x = [ux, ux', uy, uy'] and ' = d/dtau::

    ux'' = -(c/(m n)) ux' - (kxx/(m n^2)) ux - (kxy/(m n^2)) uy
           - (kc/(m n^2)) P (ux - mu uy) + e cos(tau)
    uy'' = -(c/(m n)) uy' - (kyy/(m n^2)) uy - (kxy/(m n^2)) ux
           - (kc/(m n^2)) P (uy + mu ux) + e sin(tau) - g/n^2

where r = sqrt(ux^2 + uy^2) and P = (r - delta)/r if r > delta else 0.

Parameters are a float64 array ``p = [m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n]``
(n: shaft speed in rad/s); :func:`row` builds one from any object with those attributes.

* :func:`rhs`, :func:`scipy_poincare`: the right-hand side and SciPy's ``solve_ivp``
  integrated revolution by revolution, so every Poincare point is an integration end point.
* :func:`linear_monodromy`: exp(2 pi A), the closed-form once-per-revolution map of the
  contact-free equations.
* :func:`least_period`: the least k with P[i + k] = P[i] of a Poincare sequence.
"""

import math

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

TWO_PI = 2.0 * math.pi
N_PARAMS = 11
FIELDS = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")


def row(params, n):
    """[m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n] from an object with those fields."""
    return np.array([float(getattr(params, f)) for f in FIELDS] + [float(n)])


def rhs(tau, x, p):
    """Right-hand side of Eqs. (12)-(13) as a first-order system, d x / d tau.

    ``x``: state [ux, ux', uy, uy']; ``p``: [m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n].
    """
    m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n = p
    ux, vx, uy, vy = x
    mn2 = m * n * n
    r = math.sqrt(ux * ux + uy * uy)
    contact = (r - delta) / r if r > delta else 0.0
    fc = kc / mn2 * contact
    ax = (-(c / (m * n)) * vx - (kxx / mn2) * ux - (kxy / mn2) * uy
          - fc * (ux - mu * uy) + e * math.cos(tau))  # fmt: skip
    ay = (-(c / (m * n)) * vy - (kyy / mn2) * uy - (kxy / mn2) * ux
          - fc * (uy + mu * ux) + e * math.sin(tau) - g / (n * n))  # fmt: skip
    return np.array([vx, ax, vy, ay])


def scipy_poincare(p, x0, revolutions, keep, rtol=1e-9, atol=1e-13, method="RK45"):
    """Poincare points from scipy's ``solve_ivp``, integrated revolution by revolution.

    Each revolution [2 pi k, 2 pi (k+1)] is one ``solve_ivp`` call starting from the
    previous call's final state, so the Poincare points are exact integration end points.
    The initial step of each call is the larger of the previous call's last two steps (the
    last one is usually shortened to land on the revolution boundary).

    Returns ``(poincare, nfev)``: the states at tau = 2 pi k, k = revolutions - keep, ...,
    revolutions - 1, shape (keep, 4), and the number of right-hand-side evaluations.
    """
    if not 1 <= keep <= revolutions:
        raise ValueError("need 1 <= keep <= revolutions")
    p = tuple(float(v) for v in p)
    x = np.asarray(x0, dtype=np.float64).copy()
    poincare = np.empty((keep, 4))
    nfev = 0
    first_step = None
    for k in range(revolutions):
        if k >= revolutions - keep:
            poincare[k - (revolutions - keep)] = x
        sol = solve_ivp(rhs, (TWO_PI * k, TWO_PI * (k + 1)), x, method=method,
                        rtol=rtol, atol=atol, args=(p,), first_step=first_step)  # fmt: skip
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in revolution {k}: {sol.message}")
        nfev += sol.nfev
        x = sol.y[:, -1]
        first_step = float(np.max(np.diff(sol.t[-3:])))
    return poincare, nfev


def linear_monodromy(params, n):
    """exp(2 pi A) for the contact-free Eqs. (12)-(13) in tau at speed ``n`` (rad/s): the
    closed-form once-per-revolution map of the state (the forcing does not enter it)."""
    m, c = float(params.m), float(params.c)
    kxx, kyy, kxy = float(params.kxx), float(params.kyy), float(params.kxy)
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, :] = [-kxx / (m * n**2), -c / (m * n), -kxy / (m * n**2), 0.0]
    a[3, :] = [-kxy / (m * n**2), 0.0, -kyy / (m * n**2), -c / (m * n)]
    return scipy.linalg.expm(2 * np.pi * a)


def least_period(poincare, delta, tol, max_period=24):
    """Least k <= max_period with |P[i + k] - P[i]| < tol * delta for all i and every
    component given; None when there is none."""
    pts = np.asarray(poincare) / delta
    for k in range(1, max_period + 1):
        if np.max(np.abs(pts[k:] - pts[:-k])) < tol:
            return k
    return None


def scipy_poincare_dimensional(params, n, revolutions, rtol=1e-11, atol=1e-15):
    """Eqs. (10)-(11) written out again in physical time t, from the static deflection,
    integrated by SciPy's DOP853 one revolution at a time so that each return point is an
    integration end point. Returns the states at t = 2 pi k / n, k = 0..revolutions, shape
    (revolutions + 1, 4), velocities in d/dt (rotorjax's are d/dtau = (1/n) d/dt)."""
    m, kxx, kyy, kxy, c, e, delta, mu, kc, g = (float(getattr(params, f)) for f in FIELDS)

    def field(t, s):
        ux, vx, uy, vy = s
        r = math.hypot(ux, uy)
        h = kc * (r - delta) / r if r > delta else 0.0
        ax = (m * e * n**2 * math.cos(n * t) - c * vx - kxx * ux - kxy * uy
              - h * (ux - mu * uy)) / m  # fmt: skip
        ay = (m * e * n**2 * math.sin(n * t) - m * g - c * vy - kyy * uy - kxy * ux
              - h * (uy + mu * ux)) / m  # fmt: skip
        return [vx, ax, vy, ay]

    det = kxx * kyy - kxy**2
    state = np.array([kxy * m * g / det, 0.0, -kxx * m * g / det, 0.0])
    period = 2 * math.pi / n
    points = [state]
    for k in range(revolutions):
        sol = solve_ivp(field, (k * period, (k + 1) * period), state, method="DOP853",
                        rtol=rtol, atol=atol)  # fmt: skip
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in revolution {k}: {sol.message}")
        state = sol.y[:, -1]
        points.append(state)
    return np.array(points)
