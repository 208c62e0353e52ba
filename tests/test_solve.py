import dataclasses
import math
import warnings

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets

TWO_PI = 2 * math.pi


def _linear_steady_state(p: rj.RotorParams, n: float, tau: np.ndarray) -> np.ndarray:
    """Closed form of Eqs. (1)-(2) (no contact): static deflection plus the harmonic
    imbalance response of the 2x2 system, as states [ux, ux', uy, uy'] in tau = n t."""
    m, c = float(p.m), float(p.c)
    K = np.array([[p.kxx, p.kxy], [p.kxy, p.kyy]], dtype=float)
    static = np.linalg.solve(K, [0.0, -m * float(p.g)])
    # m e n^2 (cos nt, sin nt) = Re(m e n^2 (1, -i) e^{i nt})
    force = m * float(p.e) * n**2 * np.array([1.0, -1.0j])
    amplitude = np.linalg.solve(K - m * n**2 * np.eye(2) + 1j * n * c * np.eye(2), force)
    phase = np.exp(1j * tau)
    u = static[:, None] + np.real(amplitude[:, None] * phase)
    du = np.real(1j * amplitude[:, None] * phase)  # d/dtau
    return np.stack([u[0], du[0], u[1], du[1]], axis=-1)


@pytest.mark.parametrize("kxy", [0.0, 0.3e6])
def test_no_contact_matches_closed_form_linear_response(kxy):
    # Asymmetric set 1 with the clearance opened far beyond the orbit: a linear system.
    p = presets.asymmetric(1, kxy=kxy, delta=1.0)
    response = rj.simulate(p, 1.7, revolutions=120, keep=3, samples_per_revolution=16)
    assert bool(response.success)
    expected = _linear_steady_state(p, float(response.speed), np.asarray(response.tau))
    scale = np.max(np.abs(expected), axis=0)
    np.testing.assert_allclose(np.asarray(response.waveform) / scale, expected / scale, atol=1e-8)
    np.testing.assert_allclose(
        np.asarray(response.poincare),
        expected[:: response.samples_per_revolution],
        rtol=1e-8,
        atol=1e-8 * scale.max(),
    )


def _solve_field(field, t0, t1, y0, ts):
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        diffrax.Dopri8(),
        t0,
        t1,
        None,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-12, atol=1e-16),
        max_steps=200_000,
    )
    return sol.ys


def test_tau_form_equals_dimensional_form_in_contact():
    # Fig. 4 case, a rubbing orbit: Eqs. (12)-(13) in tau against Eqs. (10)-(11) in t.
    p = presets.symmetric(1, c=4820.0)
    n = float(p.omega_bar) * 1.54
    x0 = rj.static_state(p)
    taus = jnp.linspace(0.0, TWO_PI * 15, 301)
    scaled = _solve_field(rj.VectorField(p, rj.HardContact(), n), 0.0, taus[-1], x0, taus)
    physical = _solve_field(
        rj.DimensionalVectorField(p, rj.HardContact(), n), 0.0, taus[-1] / n, x0, taus / n
    )
    assert float(jnp.max(jnp.hypot(scaled[:, 0], scaled[:, 2]))) > float(p.delta)  # it rubs
    delta = float(p.delta)
    np.testing.assert_allclose(scaled[:, 0::2] / delta, physical[:, 0::2] / delta, atol=1e-8)
    # Velocities: u' = (1/n) du/dt.
    np.testing.assert_allclose(scaled[:, 1::2] / delta, physical[:, 1::2] / n / delta, atol=1e-8)


def test_rotational_symmetry_of_symmetric_rotor_without_gravity():
    # With kxx = kyy, kxy = 0 and g = 0, Eqs. (10)-(11) are invariant under rotating the
    # plane by a and shifting tau by a: if u(tau) solves them, so does R_a u(tau - a).
    p = presets.symmetric(1, c=4381.8, g=0.0)
    n = float(p.omega_bar) * 1.54
    field = rj.VectorField(p, rj.HardContact(), n)
    a = 0.7
    R = jnp.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

    def rotate(x):
        u = R @ jnp.stack([x[..., 0], x[..., 2]])
        v = R @ jnp.stack([x[..., 1], x[..., 3]])
        return jnp.stack([u[0], v[0], u[1], v[1]], axis=-1)

    x0 = jnp.array([0.6e-4, 0.0, 0.5e-4, 0.2e-4])  # starts outside the clearance: it rubs
    taus = jnp.linspace(0.0, TWO_PI * 10, 101)
    base = _solve_field(field, 0.0, taus[-1], x0, taus)
    shifted = _solve_field(field, a, taus[-1] + a, rotate(x0), taus + a)
    expected = jax.vmap(rotate)(base)
    np.testing.assert_allclose(shifted / 9e-5, expected / 9e-5, atol=1e-8)


def test_starved_solve_reports_failure_not_data():
    p = presets.symmetric(1, c=4820.0)
    with pytest.warns(RuntimeWarning, match="max_steps"):
        response = rj.simulate(p, 1.54, revolutions=20, keep=4, max_steps=50)
    assert not bool(response.success)
    assert "max_steps" in response.reason
    assert np.all(np.isnan(np.asarray(response.poincare)))
    assert np.all(np.isnan(np.asarray(response.waveform)))
    with pytest.raises(RuntimeError, match="max_steps"):
        response.check()


def test_successful_solve_is_quiet_and_consistent():
    p = presets.symmetric(1, c=4820.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = rj.simulate(p, 1.54, revolutions=30, keep=4, samples_per_revolution=8)
    assert bool(r.success) and r.reason == "success"
    assert r.poincare.shape == (4, 4) and r.waveform.shape == (32, 4) and r.tau.shape == (32,)
    np.testing.assert_array_equal(r.poincare, r.waveform[::8])
    np.testing.assert_allclose(r.tau[::8] / TWO_PI, np.arange(26, 30), rtol=1e-15)
    # speed and speed_ratio are the same thing.
    r2 = rj.simulate(
        p, speed=float(p.omega_bar) * 1.54, revolutions=30, keep=4, samples_per_revolution=8
    )
    np.testing.assert_allclose(r2.poincare, r.poincare, rtol=1e-13, atol=1e-20)
    # The kept leg starts from where the transient leg ended: one leg or two, same orbit.
    # (At rtol 1e-9 the two step sequences differ by ~1e-6 delta, so compare tightly solved.)
    tight = dict(revolutions=30, samples_per_revolution=8, rtol=1e-12, atol=1e-17)
    r3 = rj.simulate(p, 1.54, keep=30, **tight)
    r4 = rj.simulate(p, 1.54, keep=4, **tight)
    np.testing.assert_allclose(r3.poincare[-4:] / 9e-5, r4.poincare / 9e-5, atol=1e-8)


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(revolutions=0, keep=1), "revolutions must be an integer >= 1"),
        (dict(revolutions=10, keep=11), "keep must be an integer in"),
        (dict(revolutions=10, keep=2, rtol=0.0), "rtol must be in"),
        (dict(revolutions=10, keep=2, atol=-1.0), "atol must be in"),
        (dict(revolutions=10, keep=2, x0=[1.0, 2.0]), "shape"),
        (dict(revolutions=10, keep=2, x0="centre"), "x0 must be"),
        (dict(revolutions=10.0, keep=2), "revolutions must be an integer"),
    ],
)
def test_bad_arguments(kwargs, needle):
    p = presets.symmetric(1, c=4820.0)
    with pytest.raises((ValueError, TypeError), match=needle):
        rj.simulate(p, 1.54, **kwargs)


def test_speed_arguments():
    p = presets.symmetric(1, c=4820.0)
    with pytest.raises(TypeError, match="exactly one"):
        rj.simulate(p, revolutions=2, keep=1)
    with pytest.raises(TypeError, match="exactly one"):
        rj.simulate(p, 1.5, speed=500.0, revolutions=2, keep=1)
    with pytest.raises(ValueError, match="speed_ratio must be finite and > 0"):
        rj.simulate(p, -1.5, revolutions=2, keep=1)


def test_equilibrium_with_contact_matches_closed_form():
    # Without friction, gravity presses the rotor straight down into the stator:
    # k uy + kc (uy + delta) = -m g for |uy| > delta.
    p = presets.symmetric(1, c=4820.0, delta=2e-5, mu=0.0)
    x = rj.equilibrium_state(p)
    k, kc, m, g, delta = 2e6, float(p.kc), 15.0, 9.81, 2e-5
    assert float(x[0]) == pytest.approx(0.0, abs=1e-18)
    assert float(x[2]) == pytest.approx(-(m * g + kc * delta) / (k + kc), rel=1e-12)
    # With friction the point moves sideways; check the force balance of Eqs. (10)-(11).
    p = dataclasses.replace(p, mu=0.25)
    x = np.asarray(rj.equilibrium_state(p))
    ux, uy = x[0], x[2]
    r = math.hypot(ux, uy)
    assert r > delta and abs(ux) > 0
    fx = k * ux + kc * (r - delta) / r * (ux - 0.25 * uy)
    fy = k * uy + kc * (r - delta) / r * (uy + 0.25 * ux) + m * g
    assert abs(fx) < 1e-9 * m * g and abs(fy) < 1e-9 * m * g
    # And simulate(x0="equilibrium") starts there.
    r_eq = rj.simulate(p, 1.54, revolutions=1, keep=1, samples_per_revolution=4, x0="equilibrium")
    np.testing.assert_allclose(r_eq.waveform[0], x, rtol=1e-14)


def test_equilibrium_not_found_is_reported():
    # No support, no stator stiffness: nothing holds the rotor up.
    with pytest.warns(UserWarning, match="positive definite"):
        p = presets.symmetric(3, kxx=0.0, kyy=0.0, kc=0.0)
    with pytest.raises(RuntimeError, match="no static equilibrium"):
        rj.equilibrium_state(p)


def test_default_initial_state_is_static_deflection():
    p = presets.symmetric(1, c=4820.0)
    r = rj.simulate(p, 1.54, revolutions=1, keep=1, samples_per_revolution=4)
    np.testing.assert_allclose(r.waveform[0], [0.0, 0.0, -15 * 9.81 / 2e6, 0.0], rtol=1e-14)


def _poincare_loss(kc, mu, contact, revolutions=12):
    p = presets.symmetric(1, c=4820.0)
    p = dataclasses.replace(p, kc=kc, mu=mu)
    r = rj.simulate(
        p,
        1.54,
        revolutions=revolutions,
        keep=3,
        samples_per_revolution=1,
        contact=contact,
        rtol=1e-11,
        atol=1e-16,
    )
    return jnp.sum(r.poincare[:, 0::2] / p.delta)


def test_gradients_through_simulate_match_finite_differences():
    contact = rj.SmoothContact(width=0.05)
    kc, mu = 8e8, 0.25
    grad = jax.jit(jax.grad(_poincare_loss, argnums=(0, 1)), static_argnums=2)(kc, mu, contact)
    assert all(np.isfinite(float(g)) for g in grad)
    f = jax.jit(_poincare_loss, static_argnums=2)
    for i, (x, h) in enumerate(((kc, kc * 1e-4), (mu, 1e-5))):
        args_plus = [kc, mu]
        args_minus = [kc, mu]
        args_plus[i] = x + h
        args_minus[i] = x - h
        fd = (float(f(*args_plus, contact)) - float(f(*args_minus, contact))) / (2 * h)
        assert float(grad[i]) == pytest.approx(fd, rel=1e-4), (i, float(grad[i]), fd)
        assert abs(fd) > 0  # the loss really depends on the parameter


@pytest.mark.slow
def test_hard_contact_gradients_finite():
    grad = jax.grad(_poincare_loss, argnums=(0, 1))(8e8, 0.25, rj.HardContact(), revolutions=6)
    assert all(np.isfinite(float(g)) and float(g) != 0.0 for g in grad)


@pytest.mark.slow
def test_smooth_contact_converges_to_hard_contact():
    # Period-2 case of Fig. 4: the attractor's Poincare points under SmoothContact(w)
    # approach those of HardContact as w -> 0, roughly linearly in w.
    p = presets.symmetric(1, c=4820.0)
    hard = rj.simulate(p, 1.54, revolutions=200, keep=2, samples_per_revolution=1)
    errors = []
    for w in (0.04, 0.01, 0.0025):
        smooth = rj.simulate(
            p,
            1.54,
            revolutions=200,
            keep=2,
            samples_per_revolution=1,
            contact=rj.SmoothContact(width=w),
        )
        errors.append(float(jnp.max(jnp.abs(smooth.poincare - hard.poincare)) / p.delta))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-2
    assert errors[0] / errors[2] > 4  # at least ~first-order convergence over a 16x range
