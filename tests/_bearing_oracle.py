"""An independent short journal bearing, numpy/scipy only: the film force by numerical
quadrature of the pressure field (not a closed form), and a rigid rotor integrated on it.

The pressure of the short-bearing Reynolds equation with $p = 0$ at both ends,
$p(\\theta, z) = 6\\eta G(\\theta) (z^2 - L^2/4) / h(\\theta)^3$, $h = c - x\\cos\\theta -
y\\sin\\theta$, $G = \\frac{\\omega}{2}\\partial_\\theta h + \\partial_t h$, is clipped at
zero (Gümbel) point by point and integrated over the bearing's surface: Gauss-Legendre in
$z$ (exact for the quadratic profile) and, in $\\theta$, adaptive quadrature (or
Gauss-Legendre) between the film's ends, which the oracle finds by root-finding on the
pressure itself.
"""

import numpy as np
from scipy import integrate, optimize

_Z, _W = np.polynomial.legendre.leggauss(4)
_T, _V = np.polynomial.legendre.leggauss(96)


def _pressure_over_length(theta, x, y, vx, vy, speed, length, clearance, viscosity):
    """The clipped pressure p(theta, z) integrated over z by Gauss-Legendre (N/m)."""
    half = 0.5 * length
    theta = np.asarray(theta, dtype=float)[..., None]
    h = clearance - x * np.cos(theta) - y * np.sin(theta)
    dh_dtheta = x * np.sin(theta) - y * np.cos(theta)
    dh_dt = -vx * np.cos(theta) - vy * np.sin(theta)
    g = 0.5 * speed * dh_dtheta + dh_dt
    z = half * _Z
    p = 6.0 * viscosity * g * (z * z - half * half) / h**3
    return half * np.sum(_W * np.maximum(p, 0.0), axis=-1)


def _film_ends(x, y, vx, vy, speed, length, clearance, viscosity):
    """The angles where the pressure changes sign, found on a grid and refined by Brent's
    method (sorted, in [0, 2 pi)); none where the pressure is zero everywhere."""
    half = 0.5 * length

    def signed(theta):  # the pressure at mid-length, before clipping
        h = clearance - x * np.cos(theta) - y * np.sin(theta)
        g = 0.5 * speed * (x * np.sin(theta) - y * np.cos(theta))
        g = g - vx * np.cos(theta) - vy * np.sin(theta)
        return -6.0 * viscosity * g * half * half / h**3

    grid = np.linspace(0.0, 2.0 * np.pi, 257)
    values = signed(grid)
    ends = [
        optimize.brentq(signed, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
        for k in range(len(grid) - 1)
        if values[k] * values[k + 1] < 0
    ]
    return sorted(e % (2.0 * np.pi) for e in ends)


def film_force(x, y, vx, vy, speed, diameter, length, clearance, viscosity, adaptive=True):
    """The film's force (fx, fy) (N) on the journal at (x, y) (m) moving at (vx, vy) (m/s),
    turning at `speed` (rad/s): adaptive quadrature over the circle with the film's ends
    (found numerically) as break points, or (`adaptive` False, faster) Gauss-Legendre on
    each arc between them."""
    radius = 0.5 * diameter
    args = (x, y, vx, vy, speed, length, clearance, viscosity)
    ends = _film_ends(*args)
    if adaptive:
        out = []
        for trig in (np.cos, np.sin):
            value, _ = integrate.quad(
                lambda t: _pressure_over_length(t, *args) * trig(t),
                0.0,
                2.0 * np.pi,
                points=ends or None,
                limit=400,
                epsabs=0.0,
                epsrel=1e-12,
            )
            out.append(-radius * value)
        return tuple(out)
    cuts = [0.0, *ends, 2.0 * np.pi]
    fx = fy = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        theta = 0.5 * (a + b) + 0.5 * (b - a) * _T
        p = _pressure_over_length(theta, *args) * 0.5 * (b - a) * _V
        fx -= radius * np.sum(p * np.cos(theta))
        fy -= radius * np.sum(p * np.sin(theta))
    return fx, fy


def rigid_rotor(times, state, mass, gravity, speed, bearing, unbalance=0.0):
    """A rigid journal of `mass` (kg) in one bearing (`bearing`: diameter, length,
    clearance, viscosity), under gravity along -y and the unbalance force
    `unbalance` omega^2 (cos omega t, sin omega t), integrated in time t from `state`
    (x, y, vx, vy) (m, m/s) by scipy's DOP853 at rtol 1e-11: the states at `times` (s),
    shape (len(times), 4)."""

    def rhs(t, s):
        fx, fy = film_force(s[0], s[1], s[2], s[3], speed, *bearing, adaptive=False)
        push = unbalance * speed**2
        ax = (fx + push * np.cos(speed * t)) / mass
        ay = (fy + push * np.sin(speed * t)) / mass - gravity
        return [s[2], s[3], ax, ay]

    sol = integrate.solve_ivp(
        rhs, (0.0, times[-1]), state, method="DOP853", t_eval=times, rtol=1e-11, atol=1e-16
    )
    assert sol.success, sol.message
    return sol.y.T
