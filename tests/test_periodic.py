"""Periodic orbits by shooting: against long simulations, the paper's figure cases, a
closed-form monodromy and finite differences."""

import diffrax
import jax
import numpy as np
import pytest
from _oracle import integrate, linear_monodromy, row, static_state

import rotorjax as rj

RATIO = 1.54  # n / omega_n of Figs. 3-6


@pytest.fixture(scope="module")
def fig3():
    return rj.presets.symmetric(1, c=3943.6)


@pytest.fixture(scope="module")
def fig4():
    return rj.presets.symmetric(1, c=4820.0)


@pytest.mark.slow
def test_fig3_p1_matches_long_simulation(fig3):
    orbit = rj.periodic_orbit(fig3, RATIO, period=1).check()
    # An independent route to the same orbit: integrate long enough for the transient to
    # die out (|multiplier| 0.54 per revolution), at tolerances tight enough that the
    # simulation's own revolution-to-revolution scatter is ~1e-8 delta.
    delta = float(fig3.delta)
    response = rj.simulate(
        fig3, RATIO, revolutions=300, keep=3, rtol=1e-11, atol=1e-4 * 1e-11 * delta
    )
    settled = np.asarray(response.poincare) / delta
    assert np.ptp(settled, axis=0).max() < 2e-8  # the reference itself scatters this much
    np.testing.assert_allclose(np.asarray(orbit.state) / delta, settled.mean(0), rtol=0, atol=1e-8)
    assert float(orbit.residual) < 1e-8
    assert np.all(np.abs(np.asarray(orbit.multipliers)) < 1.0)
    assert bool(orbit.stable)
    # det M = exp(trace of the linearised field over a period): contact adds no trace, so
    # det M = exp(-2 * 2 pi c / (m n)) whatever the orbit.
    # Measured 5.0e-11 relative (the tangent solve's error); bound 1e-9.
    n = float(fig3.speed(RATIO))
    expected = np.exp(-2 * 2 * np.pi * float(fig3.c) / (float(fig3.m) * n))
    np.testing.assert_allclose(np.linalg.det(np.asarray(orbit.monodromy)), expected, rtol=1e-9)
    assert float(orbit.max_radius) > 1.0  # Fig. 3 rubs
    # The oracle's long integration (SciPy's DOP853, every contact located; 60
    # revolutions from the static deflection): measured 2.4e-9 delta from the fixed point,
    # the same at revolutions 44 to 100; bound 1e-8 delta.
    oracle = integrate(row(fig3, n), static_state(fig3), [2 * np.pi * 60])[-1]
    np.testing.assert_allclose(np.asarray(orbit.state) / delta, oracle / delta, rtol=0, atol=1e-8)


@pytest.mark.slow
def test_fig4_p2_stable_p1_unstable(fig4):
    p2 = rj.periodic_orbit(fig4, RATIO, period=2).check()
    assert bool(p2.stable)
    delta = float(fig4.delta)
    points = np.asarray(p2.poincare)[:, [0, 2]] / delta
    # Two distinct Poincaré points: a genuine period-2 orbit, the same one a simulation
    # settles on.
    assert np.abs(points[0] - points[1]).max() > 0.1
    response = rj.simulate(fig4, RATIO, revolutions=300, keep=2, rtol=1e-11, atol=1e-17)
    sim = np.asarray(response.poincare)[:, [0, 2]] / delta
    match = min(np.abs(sim - points).max(), np.abs(sim - points[::-1]).max())
    assert match < 1e-7

    p1 = rj.periodic_orbit(fig4, RATIO, period=1).check()
    mu = np.asarray(p1.multipliers)
    assert not bool(p1.stable)
    leading = mu[np.argmax(np.abs(mu))]
    assert abs(leading.imag) < 1e-12 and leading.real < -1.0
    # The P1 orbit sits between the two points of the P2 orbit it doubled into.
    z = np.asarray(p1.state)[[0, 2]] / delta
    assert np.all(z >= points.min(axis=0) - 0.05) and np.all(z <= points.max(axis=0) + 0.05)


@pytest.mark.slow
def test_monodromy_closed_form_without_contact():
    # A large clearance: the orbit never touches the stator and the map is affine.
    params = rj.presets.asymmetric(2, delta=1e-2)
    orbit = rj.periodic_orbit(params, 1.3).check()
    assert float(orbit.max_radius) < 1.0
    n = float(params.speed(1.3))
    # Measured: 1.2e-12 (entries up to 0.68); bound 1e-11, a factor 8 above.
    np.testing.assert_allclose(
        np.asarray(orbit.monodromy), linear_monodromy(params, n), rtol=0, atol=1e-11
    )


def _symplectic_defect(params, orbit, ratio):
    """max|W^T J W - J| for the monodromy with the uniform damping taken out: with
    $\\delta x = e^{-a\\tau} w$, $2a = c/(m n)$, the variational equations become
    $w'' + (K(\\tau) - a^2) w = 0$, Hamiltonian when the contact's stiffness matrix
    $K(\\tau)$ is symmetric (no friction)."""
    n = float(params.speed(ratio))
    a = float(params.c) / (2.0 * float(params.m) * n)
    t = np.eye(4)
    t[1, 0] = t[3, 2] = a  # (dx, dx') -> (w, w') up to the factor e^{a tau}
    w = t @ np.asarray(orbit.monodromy) @ np.linalg.inv(t) * np.exp(2 * np.pi * a)
    j = np.kron(np.eye(2), np.array([[0.0, 1.0], [-1.0, 0.0]]))
    return np.abs(w.T @ j @ w - j).max()


def test_monodromy_symplectic_without_friction():
    """An orbit in contact: without friction the contact force has a potential, so the
    damping-free monodromy is symplectic (multipliers in pairs mu, exp(-4 pi a)/mu); with
    friction it is not. Also why, at mu = 0.25, a stable orbit with one short contact per
    revolution has all four |multipliers| close to exp(-2 pi a): an elliptic symplectic
    part, perturbed by friction."""
    frictionless = rj.presets.symmetric(1, zeta=0.55, mu=0.0)
    orbit = rj.periodic_orbit(frictionless, RATIO).check()
    assert float(orbit.max_radius) > 1.04
    assert _symplectic_defect(frictionless, orbit, RATIO) < 1e-8
    mu = np.abs(np.asarray(orbit.multipliers))
    a = float(frictionless.c) / (2.0 * float(frictionless.m) * float(frictionless.speed(RATIO)))
    np.testing.assert_allclose(mu[0] * mu[3], np.exp(-4 * np.pi * a), rtol=1e-8)
    np.testing.assert_allclose(mu[1] * mu[2], np.exp(-4 * np.pi * a), rtol=1e-8)

    rubbing = rj.presets.symmetric(1, zeta=0.55)
    orbit = rj.periodic_orbit(rubbing, RATIO).check()
    assert _symplectic_defect(rubbing, orbit, RATIO) > 0.1


@pytest.mark.slow
def test_monodromy_matches_finite_differences():
    # A smooth point: the C^2 contact law, on an orbit in contact.
    params = rj.presets.symmetric(1, c=3943.6)
    contact = rj.SmoothContact(width=0.05)
    orbit = rj.periodic_orbit(params, RATIO, contact=contact).check()
    assert float(orbit.max_radius) > 1.0
    delta = float(params.delta)
    z = np.asarray(orbit.state) / delta

    def step(z):  # the once-per-revolution map in units of delta
        response = rj.simulate(
            params,
            RATIO,
            revolutions=1,
            keep=1,
            samples_per_revolution=1,
            x0=z * delta,
            contact=contact,
            rtol=1e-12,
            atol=1e-18,
            max_steps=20000,
            adjoint=diffrax.ForwardMode(),
        )
        return response.final_state / delta

    step = jax.jit(step)
    eps = 1e-5
    fd = np.stack(
        [
            (np.asarray(step(z + eps * e)) - np.asarray(step(z - eps * e))) / (2 * eps)
            for e in np.eye(4)
        ],
        axis=1,
    )
    ad = np.asarray(jax.jit(jax.jacfwd(step))(z))
    np.testing.assert_allclose(ad, fd, rtol=0, atol=1e-5 * np.abs(fd).max())


@pytest.mark.slow
def test_unstable_orbit_is_not_what_simulation_finds(fig4):
    """The shooting solution is a fixed point of the map even where it is unstable: one
    revolution from it returns to it, whereas the simulation leaves."""
    p1 = rj.periodic_orbit(fig4, RATIO, period=1).check()
    one = rj.simulate(fig4, RATIO, revolutions=1, keep=1, x0=p1.state, rtol=1e-11, atol=1e-17)
    delta = float(fig4.delta)
    np.testing.assert_allclose(
        np.asarray(one.final_state) / delta, np.asarray(p1.state) / delta, atol=1e-7
    )


def test_bad_input(fig3):
    with pytest.raises(ValueError, match="period"):
        rj.periodic_orbit(fig3, RATIO, period=0)
    with pytest.raises(ValueError, match="x0"):
        rj.periodic_orbit(fig3, RATIO, x0=[0.0, 0.0])
    with pytest.raises(ValueError, match="rtol"):
        rj.periodic_orbit(fig3, RATIO, rtol=2.0)
    with pytest.raises(TypeError, match="exactly one"):
        rj.periodic_orbit(fig3)


def test_failure_is_reported(fig3):
    # Far too few Newton iterations from a poor guess: reported as failed, data NaN.
    orbit = rj.periodic_orbit(fig3, RATIO, x0=[0.0, 0.0, 0.0, 0.0], max_newton_steps=1)
    assert not bool(orbit.success)
    assert np.all(np.isnan(np.asarray(orbit.state)))
    with pytest.raises(RuntimeError, match="no periodic orbit"):
        orbit.check()
    assert int(orbit.result) == 1 and "Newton's method" in orbit.reason


def test_failed_integration_is_reported(fig3):
    # A step budget of 20 per revolution (the map needs a few hundred): code 2, data NaN.
    orbit = rj.periodic_orbit(fig3, RATIO, x0=[0.0, 0.0, 0.0, 0.0], max_steps=20)
    assert not bool(orbit.success) and int(orbit.result) == 2
    assert "integration of the map failed" in orbit.reason
    assert np.all(np.isnan(np.asarray(orbit.multipliers)))
    with pytest.raises(RuntimeError, match="integration of the map failed"):
        orbit.check()


def test_contact_episodes_of_synthetic_radii():
    """Counted from extrema refined between samples: a shallow episode whose peak falls
    between samples, a permanent rub, and separate episodes are each counted."""
    from rotorjax._analysis._periodic import contact_episodes

    tau = np.arange(256) * 2 * np.pi / 256
    peak = 2 * np.pi * 100.5 / 256  # midway between two samples
    # Peaks at 1 + 5e-8 between samples 100 and 101, which both lie inside the clearance.
    shallow = 1.0 + 5e-8 - 1.5e-3 + 1.5e-3 * np.cos(tau - peak)
    assert np.all(shallow < 1.0)
    assert contact_episodes(shallow) == 1
    assert contact_episodes(shallow - 1e-7) == 0
    assert contact_episodes(1.0001 + 1e-13 * np.sin(7 * tau)) == 1  # full annular rub
    assert contact_episodes(1.05 + 0.1 * np.cos(2 * tau)) == 2
    assert contact_episodes(1.0 + 0.5 * np.cos(tau) + 0.49 * np.cos(2 * tau)) == 1
