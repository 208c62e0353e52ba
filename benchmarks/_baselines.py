"""Compiled-loop baselines for the Varney & Green (2015) rub model (benchmarks only).

The benchmark scripts compare rotorjax against the integrators in this module and
against the SciPy reference of `tests/_oracle.py` (re-exported here as `rhs` and
`scipy_poincare`). They are written straight from the paper's equations (Eqs. (10)-(13)
of Varney & Green, "Rotor-stator contact", 2015) and import neither rotorjax nor JAX, so
a mistake in rotorjax's model or solver cannot be copied into them. Needs numba (the
`[bench]` extra).

Model, in the non-dimensional time tau = n t (Eqs. (12)-(13)), with the state
x = [ux, ux', uy, uy'] and ' = d/dtau::

    ux'' = -(c/(m n)) ux' - (kxx/(m n^2)) ux - (kxy/(m n^2)) uy
           - (kc/(m n^2)) P (ux - mu uy) + e cos(tau)
    uy'' = -(c/(m n)) uy' - (kyy/(m n^2)) uy - (kxy/(m n^2)) ux
           - (kc/(m n^2)) P (uy + mu ux) + e sin(tau) - g/n^2

where r = sqrt(ux^2 + uy^2) and P = (r - delta)/r if r > delta else 0.

Parameters are a float64 array ``p = [m, kxx, kyy, kxy, c, e, delta, mu, kc,
g, n]`` (n: shaft speed in rad/s); a batch is a (B, 11) array of such rows.

Integrators:

* :func:`scipy_poincare` (from `tests/_oracle.py`) -- scipy's ``solve_ivp`` (RK45
  or DOP853), one call per revolution so that every Poincare time tau = 2 pi k is
  an integration endpoint, not an interpolated point.
* :func:`numba_dopri5_poincare` / :func:`numba_dopri5_sweep` -- a hand-written
  Dormand-Prince 5(4) integrator (the tableau, FSAL, error norm, PI step-size
  control and initial-step heuristic of Hairer's DOPRI5), compiled with numba
  and run on one core, one parameter set after another: the "compiled loop"
  baseline.
* :func:`numba_dopri5_fe_sweep` -- the same integrator for a reduced finite-element rotor
  with a rub at one node (:class:`ReducedRotor`: its projected M, K, C, G, loads and the
  rub node's rows), over speeds (benchmarks/fe.py)::

      eta'' = M^-1 [(f_g + R^T f_c(R eta) - K eta) / n^2 - (C / n + G) eta'
                    + a cos(tau) + b sin(tau)]

  with the contact force f_c of the paper's Eqs. (3)-(9) at the rub node's (u_x, u_y) = R eta.

All return the states at tau = 2 pi k for k = revolutions - keep, ..., revolutions - 1
(``keep`` rows, oldest first) after integrating from tau = 0 to
tau = 2 pi revolutions.

``python benchmarks/_baselines.py`` runs a self-check on the period-2 case of
the paper's Fig. 4.
"""

import math
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np

# The SciPy reference lives with the tests (benchmarks may import tests, never the reverse).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _oracle import N_PARAMS, TWO_PI, rhs, scipy_poincare  # noqa: E402,F401


# ----------------------------------------------------------------------------
# numba Dormand-Prince 5(4)
# ----------------------------------------------------------------------------

# Dormand & Prince (1980) tableau, as in Hairer's DOPRI5 and MATLAB's ode45.
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = (19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0)
A61, A62, A63, A64, A65 = (
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
)
# 5th-order weights (also row 7 of the tableau: FSAL).
B1, B3, B4, B5, B6 = (35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0)
# Error weights: 5th-order minus embedded 4th-order weights.
E1, E3, E4, E5, E6, E7 = (
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
)

# Hairer's DOPRI5 step-size controller constants.
SAFETY = 0.9
FAC_MIN = 0.2  # smallest allowed h_new / h
FAC_MAX = 10.0  # largest allowed h_new / h
BETA = 0.04  # PI (Lund stabilisation) exponent
EXPO1 = 0.2 - 0.75 * BETA
MAX_STEPS = 100_000_000


@numba.njit(cache=False, fastmath=False)
def _coefficients(p):
    """Per-parameter-set constants of the tau-form equations."""
    m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n = (
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
        p[9],
        p[10],
    )
    mn2 = m * n * n
    return (c / (m * n), kxx / mn2, kyy / mn2, kxy / mn2, kc / mn2, e, delta, mu, g / (n * n))


@numba.njit(cache=False, fastmath=False)
def _f(tau, x, cf, out):
    """Eqs. (12)-(13) with the contact law inline; writes d x / d tau to ``out``."""
    damp, wxx, wyy, wxy, wc, e, delta, mu, grav = cf
    ux, vx, uy, vy = x[0], x[1], x[2], x[3]
    r = math.sqrt(ux * ux + uy * uy)
    fc = wc * (r - delta) / r if r > delta else 0.0
    out[0] = vx
    out[1] = -damp * vx - wxx * ux - wxy * uy - fc * (ux - mu * uy) + e * math.cos(tau)
    out[2] = vy
    out[3] = -damp * vy - wyy * uy - wxy * ux - fc * (uy + mu * ux) + e * math.sin(tau) - grav


@numba.njit(cache=False, fastmath=False)
def _initial_step(tau, y, f0, cf, rtol, atol, hmax, y1, f1):
    """Hairer's DOPRI5 starting-step heuristic (HINIT, order 5)."""
    dnf = 0.0
    dny = 0.0
    for i in range(4):
        sk = atol + rtol * abs(y[i])
        dnf += (f0[i] / sk) ** 2
        dny += (y[i] / sk) ** 2
    if dnf <= 1e-10 or dny <= 1e-10:
        h = 1e-6
    else:
        h = 0.01 * math.sqrt(dny / dnf)
    h = min(h, hmax)
    for i in range(4):
        y1[i] = y[i] + h * f0[i]
    _f(tau + h, y1, cf, f1)
    der2 = 0.0
    for i in range(4):
        sk = atol + rtol * abs(y[i])
        der2 += ((f1[i] - f0[i]) / sk) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(der2, math.sqrt(dnf))
    if der12 <= 1e-15:
        h1 = max(1e-6, h * 1e-3)
    else:
        h1 = (0.01 / der12) ** 0.2
    return min(100.0 * h, h1, hmax)


@numba.njit(cache=False, fastmath=False)
def _dopri5_core(p, x0, revolutions, keep, rtol, atol, out):
    """Integrate one parameter set; fill ``out`` (keep, 4); return step counts.

    Steps are clipped so that every tau = 2 pi k is a step endpoint (as Hairer
    clips the final step: when tau + 1.01 h would reach the boundary); the
    controller then proceeds from the clipped step as from any other.
    """
    cf = _coefficients(p)
    y = x0.copy()
    ytmp = np.empty(4)
    ynew = np.empty(4)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    k5 = np.empty(4)
    k6 = np.empty(4)
    k7 = np.empty(4)

    first_kept = revolutions - keep
    if first_kept == 0:
        out[0, :] = y
    tau = 0.0
    _f(tau, y, cf, k1)
    h = _initial_step(tau, y, k1, cf, rtol, atol, TWO_PI, ytmp, k2)
    facold = 1e-4
    rejected_last = False
    n_acc = 0
    n_rej = 0
    rev = 1  # index of the next boundary tau = 2 pi rev
    t_next = TWO_PI * rev
    while rev <= revolutions:
        if n_acc + n_rej >= MAX_STEPS:
            raise RuntimeError("dopri5: too many steps")
        clipped = tau + 1.01 * h >= t_next
        if clipped:
            h = t_next - tau

        for i in range(4):
            ytmp[i] = y[i] + h * A21 * k1[i]
        _f(tau + C2 * h, ytmp, cf, k2)
        for i in range(4):
            ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        _f(tau + C3 * h, ytmp, cf, k3)
        for i in range(4):
            ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        _f(tau + C4 * h, ytmp, cf, k4)
        for i in range(4):
            ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        _f(tau + C5 * h, ytmp, cf, k5)
        for i in range(4):
            ytmp[i] = y[i] + h * (
                A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
            )
        _f(tau + h, ytmp, cf, k6)
        for i in range(4):
            ynew[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        t_end = t_next if clipped else tau + h
        _f(t_end, ynew, cf, k7)

        err = 0.0
        for i in range(4):
            ei = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            sk = atol + rtol * max(abs(y[i]), abs(ynew[i]))
            err += (ei / sk) ** 2
        err = math.sqrt(err / 4.0)

        fac11 = err**EXPO1
        if err <= 1.0:
            # Accepted: PI controller (Hairer's DOPRI5).
            fac = fac11 / facold**BETA
            fac = max(1.0 / FAC_MAX, min(1.0 / FAC_MIN, fac / SAFETY))
            h_new = h / fac
            if rejected_last:
                h_new = min(h_new, h)
            facold = max(err, 1e-4)
            n_acc += 1
            rejected_last = False
            tau = t_end
            for i in range(4):
                y[i] = ynew[i]
                k1[i] = k7[i]
            if clipped:
                if first_kept <= rev < revolutions:
                    out[rev - first_kept, :] = y
                rev += 1
                t_next = TWO_PI * rev
        else:
            h_new = h / min(1.0 / FAC_MIN, fac11 / SAFETY)
            n_rej += 1
            rejected_last = True
        h = min(h_new, TWO_PI)
    return n_acc, n_rej


@numba.njit(cache=False, fastmath=False)
def _dopri5_sweep_loop(P, X0, revolutions, keep, rtol, atol, out, n_acc, n_rej):
    """Sequential loop over parameter rows (one thread)."""
    for b in range(P.shape[0]):
        n_acc[b], n_rej[b] = _dopri5_core(P[b], X0[b], revolutions, keep, rtol, atol, out[b])


def numba_dopri5_poincare(p, x0, revolutions, keep, rtol=1e-9, atol=1e-13):
    """Poincare points from the numba Dormand-Prince 5(4) integrator.

    Hand-written from the Dormand-Prince (1980) tableau with FSAL; error norm
    RMS_i err_i / (atol + rtol max(|y_i|, |ynew_i|)); Hairer's PI step-size
    control (beta = 0.04, safety 0.9, h_new / h in [0.2, 10]) and Hairer's
    starting-step heuristic. Steps are clipped to end exactly on every
    tau = 2 pi k. The first call compiles (a few seconds); time later calls.

    Parameters
    ----------
    p : array_like, shape (11,)
        Parameter row, see the module docstring.
    x0 : array_like, shape (4,)
        State at tau = 0.
    revolutions : int
        Number of revolutions to integrate.
    keep : int
        Number of Poincare points to return (1 <= keep <= revolutions).
    rtol, atol : float
        Tolerances.

    Returns
    -------
    poincare : numpy.ndarray, shape (keep, 4)
        States at tau = 2 pi k, k = revolutions - keep, ..., revolutions - 1.
    n_accepted : int
        Accepted steps (revolution-boundary steps included).
    n_rejected : int
        Rejected steps.
    """
    poincare, n_acc, n_rej = numba_dopri5_sweep(
        np.asarray(p, dtype=np.float64)[None, :],
        np.asarray(x0, dtype=np.float64)[None, :],
        revolutions,
        keep,
        rtol,
        atol,
    )
    return poincare[0], int(n_acc[0]), int(n_rej[0])


def numba_dopri5_sweep(P, X0, revolutions, keep, rtol=1e-9, atol=1e-13):
    """Run :func:`numba_dopri5_poincare` over the rows of ``P``, one after another.

    A plain compiled loop on a single thread (no ``parallel=True``).

    Parameters
    ----------
    P : array_like, shape (B, 11)
        Parameter rows.
    X0 : array_like, shape (B, 4) or (4,)
        Initial states (a single state is used for every row).
    revolutions, keep, rtol, atol
        As in :func:`numba_dopri5_poincare`.

    Returns
    -------
    poincare : numpy.ndarray, shape (B, keep, 4)
    n_accepted : numpy.ndarray of int64, shape (B,)
    n_rejected : numpy.ndarray of int64, shape (B,)
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != N_PARAMS:
        raise ValueError(f"P must have shape (B, {N_PARAMS})")
    X0 = np.ascontiguousarray(np.broadcast_to(np.asarray(X0, dtype=np.float64), (P.shape[0], 4)))
    if not 1 <= keep <= revolutions:
        raise ValueError("need 1 <= keep <= revolutions")
    out = np.empty((P.shape[0], keep, 4))
    n_acc = np.zeros(P.shape[0], dtype=np.int64)
    n_rej = np.zeros(P.shape[0], dtype=np.int64)
    _dopri5_sweep_loop(
        P, X0, int(revolutions), int(keep), float(rtol), float(atol), out, n_acc, n_rej
    )
    return out, n_acc, n_rej


# ----------------------------------------------------------------------------
# numba Dormand-Prince 5(4) of a reduced finite-element rotor
# ----------------------------------------------------------------------------


class ReducedRotor(NamedTuple):
    r"""A finite-element rotor in reduced coordinates $q = T\eta$ with a rub at one node,
    for :func:`numba_dopri5_fe_sweep`: every matrix and load already projected, $T^T a T$
    and $T^T f$ (r coordinates).

    - ``mass``, ``stiffness``, ``damping``, ``gyroscopic``: (r, r) (``gyroscopic`` is
      multiplied by the speed n);
    - ``gravity``: (r,) the weight (N), ``cos_load``, ``sin_load``: (r,) the unbalance force
      over n^2, the coefficients of cos(tau) and sin(tau) (kg m);
    - ``rub_rows``: (2, r), the rub node's (u_x, u_y) from eta;
    - ``delta``, ``kc``, ``mu``: the rub, Eqs. (3)-(9) of the paper (``HardContact()`` with
      Coulomb friction).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    gyroscopic: np.ndarray
    gravity: np.ndarray
    cos_load: np.ndarray
    sin_load: np.ndarray
    rub_rows: np.ndarray
    delta: float
    kc: float
    mu: float


@numba.njit(cache=False, fastmath=False)
def _fe_f(tau, z, cf, out):
    r"""The reduced rotor in tau = n t, z = (eta, eta'), writes dz/dtau to ``out``::

        eta'' = -A z + (M^-1 (f_g + R^T f_c)) / n^2 + M^-1 (a cos tau + b sin tau)

    with A = M^-1 [K / n^2, C / n + G] (``cf``: per speed, from ``_fe_coefficients``)."""
    operator, static, load, cos_load, sin_load, rows, delta, kc, mu = cf
    r = rows.shape[1]
    ux = 0.0
    uy = 0.0
    for j in range(r):
        ux += rows[0, j] * z[j]
        uy += rows[1, j] * z[j]
    radius = math.sqrt(ux * ux + uy * uy)
    fn = kc * (radius - delta) / radius if radius > delta else 0.0
    fx = fn * (mu * uy - ux)
    fy = fn * (-uy - mu * ux)
    c, s = math.cos(tau), math.sin(tau)
    for i in range(r):
        out[i] = z[r + i]
        acc = static[i] + load[i, 0] * fx + load[i, 1] * fy + cos_load[i] * c + sin_load[i] * s
        for j in range(2 * r):
            acc -= operator[i, j] * z[j]
        out[r + i] = acc


def _fe_coefficients(rotor: ReducedRotor, speed: float):
    """``_fe_f``'s constants at shaft speed ``speed`` (rad/s): M^-1 applied once, in NumPy."""
    n = float(speed)
    solve = np.linalg.solve
    operator = solve(
        rotor.mass, np.hstack([rotor.stiffness / n**2, rotor.damping / n + rotor.gyroscopic])
    )
    return (
        np.ascontiguousarray(operator),
        solve(rotor.mass, rotor.gravity) / n**2,
        np.ascontiguousarray(solve(rotor.mass, rotor.rub_rows.T) / n**2),
        solve(rotor.mass, rotor.cos_load),
        solve(rotor.mass, rotor.sin_load),
        np.ascontiguousarray(rotor.rub_rows, dtype=np.float64),
        float(rotor.delta),
        float(rotor.kc),
        float(rotor.mu),
    )


# The two-DOF integrator above keeps its fixed state size of 4, with which numba unrolls
# its loops; this one, of any size, is measurably slower on that model.
def _dopri5(f):
    """The Dormand-Prince 5(4) integrator of :func:`numba_dopri5_poincare` for the
    right-hand side ``f(tau, x, cf, out)`` (numba-compiled), of any state size:
    ``core(cf, x0, revolutions, keep, rtol, atol, out)`` fills ``out`` (keep, size) and
    returns (accepted, rejected) steps."""

    @numba.njit(cache=False, fastmath=False)
    def initial_step(tau, y, f0, cf, rtol, atol, hmax, y1, f1):
        size = y.size
        dnf = 0.0
        dny = 0.0
        for i in range(size):
            sk = atol + rtol * abs(y[i])
            dnf += (f0[i] / sk) ** 2
            dny += (y[i] / sk) ** 2
        if dnf <= 1e-10 or dny <= 1e-10:
            h = 1e-6
        else:
            h = 0.01 * math.sqrt(dny / dnf)
        h = min(h, hmax)
        for i in range(size):
            y1[i] = y[i] + h * f0[i]
        f(tau + h, y1, cf, f1)
        der2 = 0.0
        for i in range(size):
            sk = atol + rtol * abs(y[i])
            der2 += ((f1[i] - f0[i]) / sk) ** 2
        der2 = math.sqrt(der2) / h
        der12 = max(der2, math.sqrt(dnf))
        if der12 <= 1e-15:
            h1 = max(1e-6, h * 1e-3)
        else:
            h1 = (0.01 / der12) ** 0.2
        return min(100.0 * h, h1, hmax)

    @numba.njit(cache=False, fastmath=False)
    def core(cf, x0, revolutions, keep, rtol, atol, out):
        size = x0.size
        y = x0.copy()
        ytmp = np.empty(size)
        ynew = np.empty(size)
        k1 = np.empty(size)
        k2 = np.empty(size)
        k3 = np.empty(size)
        k4 = np.empty(size)
        k5 = np.empty(size)
        k6 = np.empty(size)
        k7 = np.empty(size)

        first_kept = revolutions - keep
        if first_kept == 0:
            out[0, :] = y
        tau = 0.0
        f(tau, y, cf, k1)
        h = initial_step(tau, y, k1, cf, rtol, atol, TWO_PI, ytmp, k2)
        facold = 1e-4
        rejected_last = False
        n_acc = 0
        n_rej = 0
        rev = 1
        t_next = TWO_PI * rev
        while rev <= revolutions:
            if n_acc + n_rej >= MAX_STEPS:
                raise RuntimeError("dopri5: too many steps")
            clipped = tau + 1.01 * h >= t_next
            if clipped:
                h = t_next - tau
            for i in range(size):
                ytmp[i] = y[i] + h * A21 * k1[i]
            f(tau + C2 * h, ytmp, cf, k2)
            for i in range(size):
                ytmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
            f(tau + C3 * h, ytmp, cf, k3)
            for i in range(size):
                ytmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
            f(tau + C4 * h, ytmp, cf, k4)
            for i in range(size):
                ytmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            f(tau + C5 * h, ytmp, cf, k5)
            for i in range(size):
                ytmp[i] = y[i] + h * (
                    A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]
                )
            f(tau + h, ytmp, cf, k6)
            for i in range(size):
                ynew[i] = y[i] + h * (
                    B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]
                )
            t_end = t_next if clipped else tau + h
            f(t_end, ynew, cf, k7)

            err = 0.0
            for i in range(size):
                ei = h * (
                    E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]
                )
                sk = atol + rtol * max(abs(y[i]), abs(ynew[i]))
                err += (ei / sk) ** 2
            err = math.sqrt(err / size)

            fac11 = err**EXPO1
            if err <= 1.0:
                fac = fac11 / facold**BETA
                fac = max(1.0 / FAC_MAX, min(1.0 / FAC_MIN, fac / SAFETY))
                h_new = h / fac
                if rejected_last:
                    h_new = min(h_new, h)
                facold = max(err, 1e-4)
                n_acc += 1
                rejected_last = False
                tau = t_end
                for i in range(size):
                    y[i] = ynew[i]
                    k1[i] = k7[i]
                if clipped:
                    if first_kept <= rev < revolutions:
                        out[rev - first_kept, :] = y
                    rev += 1
                    t_next = TWO_PI * rev
            else:
                h_new = h / min(1.0 / FAC_MIN, fac11 / SAFETY)
                n_rej += 1
                rejected_last = True
            h = min(h_new, TWO_PI)
        return n_acc, n_rej

    return core


_fe_core = _dopri5(_fe_f)


@numba.njit(cache=False, fastmath=False)
def _fe_sweep_loop(
    operators,
    statics,
    loads,
    cos_loads,
    sin_loads,
    rows,
    scalars,
    X0,
    revolutions,
    keep,
    rtol,
    atol,
    out,
    n_acc,
    n_rej,
):
    """Sequential loop over speeds (one thread)."""
    for b in range(X0.shape[0]):
        cf = (
            operators[b],
            statics[b],
            loads[b],
            cos_loads[b],
            sin_loads[b],
            rows,
            scalars[0],
            scalars[1],
            scalars[2],
        )
        n_acc[b], n_rej[b] = _fe_core(cf, X0[b], revolutions, keep, rtol, atol, out[b])


def numba_dopri5_fe_sweep(rotor, speeds, X0, revolutions, keep, rtol=1e-9, atol=1e-13):
    """Poincare points of a reduced FE rotor with a rub (`ReducedRotor`) at each of
    ``speeds``, one speed after another on one core, from the Dormand-Prince 5(4) integrator
    of :func:`numba_dopri5_poincare` (the same tableau, error norm, PI control, starting
    step and clipping to every tau = 2 pi k) applied to `_fe_f`. The first call compiles
    (seconds); time later calls. The per-speed constants (M^-1 applied to the operator and
    loads, NumPy) are formed inside the call, as a solve forms them.

    Parameters
    ----------
    rotor : ReducedRotor
    speeds : array_like, shape (B,)
        Shaft speeds n (rad/s), > 0.
    X0 : array_like, shape (B, 2 r) or (2 r,)
        States (eta, eta') at tau = 0, eta' = d eta / d tau.
    revolutions, keep, rtol, atol
        As in :func:`numba_dopri5_poincare`.

    Returns
    -------
    poincare : numpy.ndarray, shape (B, keep, 2 r)
        States at tau = 2 pi k, k = revolutions - keep, ..., revolutions - 1.
    n_accepted, n_rejected : numpy.ndarray of int64, shape (B,)
    """
    speeds = np.asarray(speeds, dtype=np.float64).reshape(-1)
    if speeds.size == 0 or not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError("speeds must be a non-empty array of finite speeds > 0 (rad/s)")
    size = 2 * rotor.mass.shape[0]
    X0 = np.asarray(X0, dtype=np.float64)
    if X0.shape not in ((size,), (speeds.size, size)):
        raise ValueError(f"X0 must have shape ({size},) or ({speeds.size}, {size}), got {X0.shape}")
    # A copy: a broadcast view is read-only, which numba would compile for separately.
    X0 = np.array(np.broadcast_to(X0, (speeds.size, size)), order="C")
    if not 1 <= keep <= revolutions:
        raise ValueError("need 1 <= keep <= revolutions")
    per_speed = [_fe_coefficients(rotor, n) for n in speeds]
    stacked = [np.ascontiguousarray(np.stack([c[i] for c in per_speed])) for i in range(5)]
    scalars = np.array([rotor.delta, rotor.kc, rotor.mu], dtype=np.float64)
    rows = per_speed[0][5]
    out = np.empty((speeds.size, keep, size))
    n_acc = np.zeros(speeds.size, dtype=np.int64)
    n_rej = np.zeros(speeds.size, dtype=np.int64)
    _fe_sweep_loop(
        *stacked,
        rows,
        scalars,
        X0,
        int(revolutions),
        int(keep),
        float(rtol),
        float(atol),
        out,
        n_acc,
        n_rej,
    )
    return out, n_acc, n_rej


# ----------------------------------------------------------------------------
# Self-check
# ----------------------------------------------------------------------------


def _self_check():
    """Period-2 case of the paper's Fig. 4 (symmetric parameter set 1)."""
    m, k = 15.0, 2e6
    # Table A1 lists kc/k = 20; kc = 400 k (omega_c / omega_n = 20) is used here.
    p = np.array([m, k, k, 0.0, 4820.0, 5e-5, 9e-5, 0.25, 400.0 * k, 9.81, 1.54 * math.sqrt(k / m)])
    delta = p[6]
    x0 = np.array([0.0, 0.0, -m * p[9] / k, 0.0])
    revolutions, keep = 300, 8
    np.set_printoptions(precision=6, suppress=True, linewidth=110)

    numba_dopri5_poincare(p, x0, 2, 1)  # compile
    t0 = time.perf_counter()
    pn, n_acc, n_rej = numba_dopri5_poincare(p, x0, revolutions, keep)
    t_nb = time.perf_counter() - t0
    print(
        f"numba DOPRI5, {revolutions} rev: {t_nb * 1e3:.1f} ms, "
        f"{n_acc / revolutions:.1f} accepted + {n_rej / revolutions:.2f} rejected "
        f"steps/rev"
    )
    print("  Poincare [ux, ux', uy, uy'] / delta:")
    print(pn / delta)

    ref = {}
    for method in ("RK45", "DOP853"):
        t0 = time.perf_counter()
        ps, nfev = scipy_poincare(p, x0, revolutions, keep, method=method)
        t_sp = time.perf_counter() - t0
        ref[method] = ps
        print(
            f"scipy {method}, {revolutions} rev: {t_sp:.2f} s, "
            f"{nfev / revolutions:.1f} rhs evals/rev"
        )
        print(ps / delta)
        print(f"  max |numba - scipy {method}| / delta = {np.max(np.abs(pn - ps)) / delta:.2e}")
    print(
        f"max |RK45 - DOP853| / delta = {np.max(np.abs(ref['RK45'] - ref['DOP853'])) / delta:.2e}"
    )

    # Period 2: points two revolutions apart agree, neighbours do not.
    pos = pn[:, [0, 2]] / delta
    same = np.max(np.abs(pos[2:] - pos[:-2]))
    apart = np.min(np.linalg.norm(pos[1:] - pos[:-1], axis=1))
    period2 = same < 1e-6 and apart > 1e-3
    print(
        f"period-2 check: max |x_k+2 - x_k|/delta = {same:.1e}, "
        f"min |x_k+1 - x_k|/delta = {apart:.3f} -> "
        f"{'period 2' if period2 else 'NOT period 2'}"
    )

    t0 = time.perf_counter()
    _, n_acc, n_rej = numba_dopri5_poincare(p, x0, 1500, 1)
    t_long = time.perf_counter() - t0
    print(f"numba DOPRI5, 1500 rev: {t_long:.3f} s ({n_acc} accepted, {n_rej} rejected steps)")


if __name__ == "__main__":
    _self_check()
