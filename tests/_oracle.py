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
  contact-free equations; :func:`linear_exponent`, log of its largest |eigenvalue|;
  :func:`linear_steady_state`, the contact-free response to the imbalance in closed form.
* :func:`least_period`: the least k with P[i + k] = P[i] of a Poincare sequence.
* :func:`integrate`: DOP853 with every contact crossing located (an imbalance phase and a
  power-law normal force as options); :func:`revolution_map` and :func:`map_jacobian`
  (central differences of it).
* :func:`orbit_record`, :func:`probe_record`: synthetic measured orbits and raw probe
  records, as rotorjax's ``synthetic_orbit`` and ``synthetic_probe_record`` make them.
"""

import math
from collections.abc import Mapping

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

TWO_PI = 2.0 * math.pi
N_PARAMS = 11
FIELDS = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")


def row(params, n):
    """[m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n] from a mapping or an object with those
    fields."""
    if isinstance(params, Mapping):
        return np.array([float(params[f]) for f in FIELDS] + [float(n)])
    return np.array([float(getattr(params, f)) for f in FIELDS] + [float(n)])


def rhs(tau, x, p, phase=0.0, exponent=1.0):
    """Right-hand side of Eqs. (12)-(13) as a first-order system, d x / d tau.

    ``x``: state [ux, ux', uy, uy']; ``p``: [m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n];
    ``phase``: the imbalance force's direction at tau = 0 (rad; forcing
    e (cos(tau + phase), sin(tau + phase))); ``exponent``: the normal force
    kc (r - delta)^exponent (1: the paper's law; kc in N/m^exponent).
    """
    m, kxx, kyy, kxy, c, e, delta, mu, kc, g, n = p
    ux, vx, uy, vy = x
    mn2 = m * n * n
    r = math.sqrt(ux * ux + uy * uy)
    contact = (r - delta) ** exponent / r if r > delta else 0.0
    fc = kc / mn2 * contact
    ax = (
        -(c / (m * n)) * vx
        - (kxx / mn2) * ux
        - (kxy / mn2) * uy
        - fc * (ux - mu * uy)
        + e * math.cos(tau + phase)
    )
    ay = (
        -(c / (m * n)) * vy
        - (kyy / mn2) * uy
        - (kxy / mn2) * ux
        - fc * (uy + mu * ux)
        + e * math.sin(tau + phase)
        - g / (n * n)
    )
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
        sol = solve_ivp(
            rhs,
            (TWO_PI * k, TWO_PI * (k + 1)),
            x,
            method=method,
            rtol=rtol,
            atol=atol,
            args=(p,),
            first_step=first_step,
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in revolution {k}: {sol.message}")
        nfev += sol.nfev
        x = sol.y[:, -1]
        first_step = float(np.max(np.diff(sol.t[-3:])))
    return poincare, nfev


def _state_matrix(params, n):
    """A of the contact-free Eqs. (12)-(13) in tau, x' = A x + forcing, at speed ``n``."""
    m, kxx, kyy, kxy, c = row(params, n)[:5]
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, :] = [-kxx / (m * n**2), -c / (m * n), -kxy / (m * n**2), 0.0]
    a[3, :] = [-kxy / (m * n**2), 0.0, -kyy / (m * n**2), -c / (m * n)]
    return a


def linear_monodromy(params, n):
    """exp(2 pi A) for the contact-free Eqs. (12)-(13) in tau at speed ``n`` (rad/s): the
    closed-form once-per-revolution map of the state (the forcing does not enter it)."""
    return scipy.linalg.expm(TWO_PI * _state_matrix(params, n))


def linear_exponent(params, n):
    """The largest Lyapunov exponent (per revolution) of the contact-free rotor: log of the
    largest |eigenvalue| of `linear_monodromy` (-pi c / (m n) for a symmetric rotor)."""
    return float(np.log(np.max(np.abs(np.linalg.eigvals(linear_monodromy(params, n))))))


def linear_steady_state(params, n, tau, phase=0.0):
    """The contact-free rotor's steady state at the times ``tau``, shape (len(tau), 4).

    The static deflection under gravity plus the response to the imbalance forcing
    e (cos(tau + phase), sin(tau + phase)) = Re(e e^{i phase} (1, -i) e^{i tau}), whose
    displacement is Re(U e^{i tau}) with (K / (m n^2) - I + i c / (m n)) U =
    e e^{i phase} (1, -i); for a symmetric rotor, ux + i uy = e e^{i(tau + phase)} /
    (k / (m n^2) - 1 + i c / (m n)) about the static deflection.
    """
    m, kxx, kyy, kxy, c, e = row(params, n)[:6]
    stiffness = np.array([[kxx, kxy], [kxy, kyy]])
    dynamic = stiffness / (m * n**2) + (1j * c / (m * n) - 1.0) * np.eye(2)
    amplitude = np.linalg.solve(dynamic, e * np.exp(1j * phase) * np.array([1.0, -1j]))
    rotation = np.exp(1j * np.asarray(tau, dtype=np.float64))[:, None]
    u = np.real(amplitude * rotation) + static_state(params)[[0, 2]]
    du = np.real(1j * amplitude * rotation)
    return np.stack([u[:, 0], du[:, 0], u[:, 1], du[:, 1]], axis=1)


def static_state(params):
    """The paper's initial state: the linear support's static deflection under gravity (the
    stator ignored), zero velocity."""
    m, kxx, kyy, kxy = row(params, 1.0)[:4]
    g = row(params, 1.0)[9]
    det = kxx * kyy - kxy**2
    return np.array([kxy * m * g / det, 0.0, -kxx * m * g / det, 0.0])


def _advance(x, start, stop, args, rtol, atol):
    """The state at tau = ``stop`` from ``x`` at ``start``: DOP853, restarted at every
    crossing of the clearance (`integrate`)."""
    delta = args[0][6]

    def gap(t, x, *args):
        return math.hypot(x[0], x[2]) - delta

    gap.terminal = True
    while start < stop:
        # Watch for the crossing out of the side the state is on, or leaving it (radial
        # velocity's sign) when it sits on the clearance.
        r, radial = math.hypot(x[0], x[2]), x[0] * x[1] + x[2] * x[3]
        outside = r > delta if abs(r - delta) > 1e-12 * delta else radial > 0
        gap.direction = -1.0 if outside else 1.0
        sol = solve_ivp(
            rhs, (start, stop), x, method="DOP853", events=gap, rtol=rtol, atol=atol, args=args
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        if sol.status == 0:
            return sol.y[:, -1]
        # The state at the crossing is the dense output's: integrate to it from the last
        # step's end instead (on Fig. 3's orbit the interpolated one was 4e-8 delta off).
        span = (float(sol.t[-2]), float(sol.t[-1]))
        last = solve_ivp(rhs, span, sol.y[:, -2], method="DOP853", rtol=rtol, atol=atol, args=args)
        start, x = float(sol.t[-1]), last.y[:, -1]
    return x


def integrate(p, x0, tau, phase=0.0, exponent=1.0, rtol=1e-12, atol=1e-17):
    """States at the increasing times ``tau`` >= 0 (shape (len(tau), 4)) from ``x0`` at
    tau = 0, by SciPy's DOP853 on `rhs`.

    Every requested time is an integration end point: DOP853's dense output is not under
    its error control (on Fig. 3's period-1 orbit it was 1.6e-7 delta off where the steps
    are long, the end points 2e-9). Every crossing of the clearance r = delta, where the
    force's slope jumps, is located (``solve_ivp``'s event) and the integration restarted
    there, so that no step straddles the kink and the result is a smooth function of
    ``x0`` and the parameters (what finite differences of it need). The transient from the
    static deflection at Fig. 3's parameters amplifies differences about 1e5-fold over
    revolutions 4 to 12 before it settles: compare records only well after it.
    """
    args = (tuple(float(v) for v in p), phase, exponent)
    x, start = np.asarray(x0, dtype=np.float64), 0.0
    states = []
    for stop in np.asarray(tau, dtype=np.float64):
        x, start = _advance(x, start, float(stop), args, rtol, atol), float(stop)
        states.append(x)
    return np.array(states).reshape(-1, 4)


def revolution_map(p, x0, rtol=1e-12, atol=1e-17):
    """The once-per-revolution map x(0) -> x(2 pi) (DOP853)."""
    return integrate(p, x0, [TWO_PI], rtol=rtol, atol=atol)[-1]


def map_jacobian(p, x0, step, rtol=1e-12, atol=1e-17):
    """Central differences of `revolution_map` at ``x0``: the 4 x 4 Jacobian, column j from
    x0 -/+ ``step[j]`` e_j."""
    columns = []
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = step[j]
        plus = revolution_map(p, x0 + dx, rtol, atol)
        minus = revolution_map(p, x0 - dx, rtol, atol)
        columns.append((plus - minus) / (2 * step[j]))
    return np.stack(columns, axis=1)


def orbit_record(
    params,
    speed,
    revolutions,
    keep,
    samples_per_revolution,
    noise=0.0,
    seed=0,
    exponent=1.0,
    rtol=1e-12,
    atol=1e-17,
):
    """A synthetic measured orbit, as `rotorjax.synthetic_orbit` makes it: from the static
    deflection, the last ``keep`` of ``revolutions`` revolutions sampled
    ``samples_per_revolution`` times each (time restarting at 0 on the first kept
    revolution), with independent Gaussian noise of standard deviation ``noise * delta``
    added to x, then y (``seed``'s generator). ``exponent``: the normal force
    kc (r - delta)^exponent (rotorjax's ``HertzContact(exponent)``; 1: the paper's).

    Returns ``(t, x, y, speed)``: times (s), displacements (m), speed (rad/s).
    """
    p = row(params, speed)
    transient = revolutions - keep
    tau = TWO_PI * (transient + np.arange(keep * samples_per_revolution) / samples_per_revolution)
    states = integrate(p, static_state(params), tau, exponent=exponent, rtol=rtol, atol=atol)
    rng = np.random.default_rng(seed)
    sigma = noise * p[6]
    x = states[:, 0] + sigma * rng.standard_normal(tau.shape)
    y = states[:, 2] + sigma * rng.standard_normal(tau.shape)
    return (tau - TWO_PI * transient) / speed, x, y, float(speed)


UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "mil": 25.4e-6}


def probe_record(
    params,
    speed,
    *,
    revolutions=300,
    keep=10,
    rate=20000.0,
    probes=None,
    units="um",
    probe_offset=(0.0, 0.0),
    imbalance_phase=0.0,
    start_fraction=0.37,
    noise=0.0,
    pulse_samples=3,
    clock=12.5,
    seed=0,
    exponent=1.0,
    rtol=1e-12,
    atol=1e-17,
):
    """A raw probe record as `rotorjax._analysis._orbit.synthetic_probe_record` writes it.

    The rotor (normal force kc (r - delta)^exponent) with the imbalance force at
    ``imbalance_phase`` at every keyphasor pulse (tau = 2 pi k), from the static deflection;
    recorded for ``keep`` revolutions from ``start_fraction`` of a revolution after the pulse that
    ends ``floor(revolutions - keep)`` revolutions, at ``rate`` Hz. Each probe (name ->
    angle in degrees from +x, counter-clockwise; default {"a": 45, "b": 135}) reads
    (x + o_x) cos(angle) + (y + o_y) sin(angle), o = ``probe_offset`` (m), plus Gaussian noise of
    standard deviation ``noise * delta``, in ``units``. The keyphasor ``kp`` is 1 on the
    samples less than ``pulse_samples / rate`` s after a pulse; the time ``t`` starts at
    ``clock`` s.

    Returns a dict of columns ``t``, the probe names, ``kp`` (for `rotorjax.Orbit.from_arrays`
    with ``probes=``, ``units=``, ``keyphasor="kp"``).
    """
    probes = {"a": 45.0, "b": 135.0} if probes is None else dict(probes)
    p = row(params, speed)
    tau0 = TWO_PI * (math.floor(revolutions - keep) + start_fraction)
    t_record = tau0 / speed + np.arange(int(keep * TWO_PI / speed * rate)) / rate
    tau = speed * t_record
    states = integrate(p, static_state(params), tau, imbalance_phase, exponent, rtol, atol)
    x, y = states[:, 0] + probe_offset[0], states[:, 2] + probe_offset[1]
    rng = np.random.default_rng(seed)
    columns = {"t": clock + t_record - t_record[0]}
    for name, angle in probes.items():
        reading = x * math.cos(math.radians(angle)) + y * math.sin(math.radians(angle))
        columns[name] = (reading + noise * p[6] * rng.standard_normal(tau.shape)) / UNITS[units]
    columns["kp"] = (np.mod(tau, TWO_PI) / speed < pulse_samples / rate).astype(np.float64)
    return columns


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
    m, kxx, kyy, kxy, c, e, delta, mu, kc, g = row(params, n)[:10]

    def field(t, s):
        ux, vx, uy, vy = s
        r = math.hypot(ux, uy)
        h = kc * (r - delta) / r if r > delta else 0.0
        ax = (
            m * e * n**2 * math.cos(n * t) - c * vx - kxx * ux - kxy * uy - h * (ux - mu * uy)
        ) / m
        ay = (
            m * e * n**2 * math.sin(n * t)
            - m * g
            - c * vy
            - kyy * uy
            - kxy * ux
            - h * (uy + mu * ux)
        ) / m
        return [vx, ax, vy, ay]

    state = static_state(params)
    period = 2 * math.pi / n
    points = [state]
    for k in range(revolutions):
        sol = solve_ivp(
            field, (k * period, (k + 1) * period), state, method="DOP853", rtol=rtol, atol=atol
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in revolution {k}: {sol.message}")
        state = sol.y[:, -1]
        points.append(state)
    return np.array(points)
