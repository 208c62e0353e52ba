"""Lyapunov exponents against the linear system's closed form, finite differences of the
once-per-revolution map, Floquet theory at a period-1 orbit, and the trace identity."""

import diffrax
import jax
import numpy as np
import pytest
from _oracle import linear_monodromy, map_jacobian, row

import rotorjax
from rotorjax import presets

SPEED_RATIO = 1.54
# Shared by the tests below, so that each lyapunov configuration compiles once.
REVOLUTIONS = 100


def _on_attractor(params):
    """A state on the attractor (after 300 revolutions from the static deflection)."""
    response = rotorjax.simulate(
        params, SPEED_RATIO, revolutions=300, keep=1, samples_per_revolution=1
    )
    return np.asarray(response.final_state)


def _map(params, speed_ratio, rtol=1e-9, atol=1e-13):
    """The once-per-revolution map x(0) -> x(2 pi), through `simulate` (forward mode)."""

    def step(x):
        response = rotorjax.simulate(
            params,
            speed_ratio,
            revolutions=1,
            keep=1,
            samples_per_revolution=1,
            x0=x,
            rtol=rtol,
            atol=atol,
            adjoint=diffrax.ForwardMode(),
        )
        return response.final_state

    return jax.jit(step)


def _linear_monodromy(params, speed_ratio):
    return linear_monodromy(params, float(params.speed(speed_ratio)))


# Clearance of 1 m: the rotor (deflection ~ 1e-4 m) never touches the stator.
LINEAR = {
    "symmetric": presets.symmetric(1, c=4820.0, delta=1.0),
    "asymmetric": presets.asymmetric(2, kxy=2.0e5, delta=1.0),
}


@pytest.mark.parametrize("name", list(LINEAR))
def test_tangent_map_of_linear_rotor_is_its_monodromy_matrix(name):
    params = LINEAR[name]
    x0 = np.array([1e-5, 2e-6, -3e-5, 1e-6])
    jacobian = jax.jacfwd(_map(params, SPEED_RATIO))(x0)
    exact = _linear_monodromy(params, SPEED_RATIO)
    # Measured: 2.8e-10 (symmetric), 3.0e-10 (asymmetric) of the largest entry; bound 2e-9.
    assert np.allclose(jacobian, exact, rtol=0, atol=2e-9 * np.abs(exact).max())


@pytest.mark.parametrize("name", list(LINEAR))
def test_exponents_of_damped_linear_rotor(name):
    """The exponents of the linear map are log |eigenvalue| of its monodromy matrix. For the
    symmetric (underdamped) rotor every eigenvalue has modulus exp(-pi c / (m n)), so all
    four are -2 pi zeta omega_n / n per revolution; the asymmetric set's cross-coupling
    makes one mode overdamped, splitting them, while their sum stays -4 pi c / (m n)."""
    params = LINEAR[name]
    eigenvalues, vectors = np.linalg.eig(_linear_monodromy(params, SPEED_RATIO))
    exact = np.sort(np.log(np.abs(eigenvalues)))[::-1]
    zeta_rate = -2 * np.pi * float(params.zeta) / SPEED_RATIO
    if name == "symmetric":
        assert np.allclose(exact, zeta_rate, rtol=1e-9)
    revolutions = REVOLUTIONS
    # For a finite average the norm of M^N v can differ from |rho|^N by at most the
    # condition number of the eigenvector basis.
    bound = 2 * np.log(np.linalg.cond(vectors)) / revolutions
    largest = float(rotorjax.lyapunov(params, SPEED_RATIO, revolutions=revolutions, transient=0))
    assert largest < 0
    assert abs(largest - exact[0]) < bound
    result = rotorjax.lyapunov_spectrum(params, SPEED_RATIO, revolutions=revolutions, transient=0)
    spectrum = np.asarray(result.check())
    assert result.success and result.reason == "success" and spectrum.shape == (4,)
    np.testing.assert_array_equal(spectrum, np.asarray(result.exponents))
    assert np.all(np.abs(spectrum - exact) < bound)
    assert np.sum(spectrum) == pytest.approx(4 * zeta_rate, rel=1e-8)


def test_exponent_of_heavily_damped_slow_rotor_does_not_underflow():
    """zeta = 0.9 at n = 0.05 omega_n: the vector shrinks by about e^-113 a revolution, so
    it must be renormalised every revolution (ten revolutions unrenormalised would
    underflow past e^-708 and fail); the exponent is log of the largest |eigenvalue| of
    the closed-form monodromy matrix."""
    params = presets.symmetric(1, zeta=0.9, delta=1.0)
    ratio = 0.05
    eigenvalues, vectors = np.linalg.eig(_linear_monodromy(params, ratio))
    exact = float(np.max(np.log(np.abs(eigenvalues))))
    assert exact < -50
    revolutions = 30
    result = rotorjax.lyapunov(
        params, ratio, revolutions=revolutions, transient=0, tolerance_revolutions=0
    ).check()
    # As for the linear rotors above: a finite average is off by at most the condition
    # number of the eigenvector basis.
    bound = 2 * np.log(np.linalg.cond(vectors)) / revolutions
    assert abs(float(result) - exact) < bound


def test_tangent_map_matches_finite_differences_in_contact():
    """At a point of the chaotic attractor of Fig. 10 (the revolution includes contacts),
    the JVP through the solve agrees with central differences of the map."""
    params = presets.symmetric(1, c=4309.5)
    x0 = _on_attractor(params)
    rotation = _map(params, SPEED_RATIO, rtol=1e-12, atol=1e-16)
    jacobian = np.asarray(jax.jacfwd(rotation)(x0))
    # Contact shapes the map: it is far from the non-contacting rotor's.
    linear = _linear_monodromy(params, SPEED_RATIO)
    assert np.abs(jacobian - linear).max() > 0.1 * np.abs(linear).max()
    h = 1e-4 * float(params.delta)
    columns = [(rotation(x0 + h * e) - rotation(x0 - h * e)) / (2 * h) for e in np.eye(4)]
    finite = np.stack([np.asarray(col) for col in columns], axis=1)
    assert np.allclose(jacobian, finite, rtol=0, atol=1e-4 * np.abs(jacobian).max())


@pytest.mark.slow
def test_exponent_of_period1_case_is_its_floquet_multiplier():
    """Fig. 3 (PS1, c = 3943.6) from its period-1 point (`periodic_orbit`): a clearly
    negative exponent, against the Jacobian of the oracle's once-per-revolution map
    (central differences of SciPy's DOP853), which every revolution applies there."""
    params = presets.symmetric(1, c=3943.6)
    orbit = rotorjax.periodic_orbit(params, SPEED_RATIO, period=1).check()
    fixed_point = np.asarray(orbit.state)
    delta = float(params.delta)
    n = float(params.speed(SPEED_RATIO))
    jacobian = map_jacobian(row(params, n), fixed_point, [1e-5 * delta] * 4)
    multipliers = np.linalg.eigvals(jacobian)
    # Measured 3.2e-8 from the shooting's multipliers (the differences' truncation and
    # the tolerances); bound 3e-7.
    shooting = np.sort(np.abs(np.asarray(orbit.multipliers)))
    np.testing.assert_allclose(np.sort(np.abs(multipliers)), shooting, rtol=0, atol=3e-7)
    estimate = rotorjax.lyapunov(
        params, SPEED_RATIO, revolutions=REVOLUTIONS, transient=0, x0=fixed_point
    )
    largest = float(estimate)
    assert largest < -0.3
    # The estimate is the growth of the first basis vector e1 over the window, exactly
    # log|J^W e1| / W: measured 4.1e-8 apart; bound 5e-7. It tends to the Floquet exponent
    # log max|eig J| as W grows: they are 0.0095 apart at W = 100, within the bound
    # log cond(V) / W = 0.027 (V: J's eigenvectors).
    window = np.linalg.matrix_power(jacobian, REVOLUTIONS) @ np.eye(4)[:, 0]
    assert largest == pytest.approx(np.log(np.linalg.norm(window)) / REVOLUTIONS, abs=5e-7)
    floquet = np.log(np.max(np.abs(multipliers)))
    condition = np.linalg.cond(np.linalg.eig(jacobian)[1])
    assert abs(largest - floquet) <= np.log(condition) / REVOLUTIONS
    # The one vector against the first of the spectrum's four (QR keeps the first column
    # the normalised image of the first vector), on an orbit that amplifies nothing: the
    # same growth to rounding.
    spectrum = rotorjax.lyapunov_spectrum(
        params, SPEED_RATIO, revolutions=REVOLUTIONS, transient=0, x0=fixed_point
    )
    assert largest == pytest.approx(float(spectrum.exponents[0]), rel=1e-8)


@pytest.mark.slow
def test_exponents_of_chaotic_case():
    """Fig. 10 (PS1, c = 4309.5): positive largest exponent; the four sum to
    -4 pi c / (m n) (the divergence of Eqs. 12-13, contact included)."""
    params = presets.symmetric(1, c=4309.5)
    x0 = _on_attractor(params)
    spectrum = np.asarray(
        rotorjax.lyapunov_spectrum(
            params, SPEED_RATIO, revolutions=REVOLUTIONS, transient=0, x0=x0
        ).check()
    )
    trace = -4 * np.pi * float(params.c) / (float(params.m) * float(params.speed(SPEED_RATIO)))
    assert spectrum[0] > 0.05
    assert np.all(spectrum[1:] < 0)
    assert np.sum(spectrum) == pytest.approx(trace, rel=1e-6)
    result = rotorjax.lyapunov(params, SPEED_RATIO, revolutions=REVOLUTIONS, transient=0, x0=x0)
    # `lyapunov` carries its one vector through solves of 10 revolutions, the spectrum
    # through one solve per revolution: their step sequences differ at the integration
    # error, which the chaotic orbit amplifies, so the two estimates agree within the
    # estimate's own uncertainty, not to the last digits (measured 5.7e-6 apart, stderr
    # 0.036; at the period-1 orbit below, where nothing is amplified, 3e-11 relative).
    assert float(result) == pytest.approx(spectrum[0], abs=float(result.stderr))


def test_lyapunov_rejects_bad_input():
    params = presets.symmetric(1, c=4820.0)
    with pytest.raises(ValueError, match="revolutions"):
        rotorjax.lyapunov(params, SPEED_RATIO, revolutions=0)
    with pytest.raises(ValueError, match="transient"):
        rotorjax.lyapunov(params, SPEED_RATIO, revolutions=10, transient=-1)
    with pytest.raises(TypeError, match="exactly one"):
        rotorjax.lyapunov(params, revolutions=10)
    with pytest.raises(ValueError, match="speed_ratio"):
        rotorjax.lyapunov(params, -1.0, revolutions=10)


def test_exponent_and_stderr_of_symmetric_linear_rotor():
    """`float()` is the exponent, which for the non-contacting symmetric rotor is
    -c/(2m) * 2 pi/n per revolution; `stderr` is the batch-means standard error of the
    per-revolution log growths, here recomputed from the closed-form monodromy matrix
    (iterated in NumPy from the same initial tangent vector e1), not from the integrator."""
    params = LINEAR["symmetric"]
    n = float(params.speed(SPEED_RATIO))
    result = rotorjax.lyapunov(params, SPEED_RATIO, revolutions=REVOLUTIONS, transient=0)
    assert result.check() is result and result.reason == "success"
    assert float(result) == float(result.exponent)
    exact = -float(params.c) / (2 * float(params.m)) * 2 * np.pi / n
    eigenvectors = np.linalg.eig(_linear_monodromy(params, SPEED_RATIO))[1]
    # Finite window: |M^N v| differs from |rho|^N by at most cond(eigenvectors) (1.9 here):
    # bound 2 log(cond)/N = 0.013; measured 0.0039.
    assert abs(float(result) - exact) < 2 * np.log(np.linalg.cond(eigenvectors)) / REVOLUTIONS
    monodromy = _linear_monodromy(params, SPEED_RATIO)
    v, growth = np.eye(4)[:, 0], []
    for _ in range(REVOLUTIONS):
        w = monodromy @ v
        growth.append(np.log(np.linalg.norm(w)))
        v = w / np.linalg.norm(w)
    growth = np.array(growth)
    batch_means = [b.mean() for b in np.array_split(growth, 10)]
    stderr = np.std(batch_means, ddof=1) / np.sqrt(10)
    # The growths fluctuate with the oscillators' phase, so the stderr is far from zero
    # (0.0136), and the integrated tangent reproduces it: measured 8e-9 relative, bound 1e-6.
    assert stderr > 0.01
    assert float(result.stderr) == pytest.approx(stderr, rel=1e-6)
    assert float(result) == pytest.approx(growth.mean(), abs=1e-8)  # measured 4e-10


@pytest.mark.slow
def test_lyapunov_reports_failed_solve():
    # About 60 steps a revolution are needed: a budget of 5 per revolution fails.
    params = LINEAR["symmetric"]
    for function in (rotorjax.lyapunov, rotorjax.lyapunov_spectrum):
        with pytest.warns(RuntimeWarning, match="max_steps"):
            result = function(params, SPEED_RATIO, revolutions=3, transient=1, max_steps=5)
        assert not bool(result.success) and int(result.result) == 1
        assert "max_steps" in result.reason
        spectrum = function is rotorjax.lyapunov_spectrum
        assert np.all(np.isnan(np.asarray(result) if spectrum else float(result)))
        assert np.all(np.isnan(np.asarray(result.final_state)))
        with pytest.raises(RuntimeError, match="failed: the transient"):
            result.check()
    with pytest.warns(RuntimeWarning):
        result = rotorjax.lyapunov(params, SPEED_RATIO, revolutions=3, transient=0, max_steps=5)
    assert int(result.result) == 2 and "tangent propagation" in result.reason
    assert np.isnan(float(result)) and np.isnan(float(result.stderr))


@pytest.mark.slow
def test_tolerance_error_bounds_the_change_at_tighter_tolerance():
    """On the Fig. 3 period-1 orbit (stable, so runs at two tolerances stay on the same
    orbit): the difference of two separate runs at rtol 1e-9 and 1e-11 over the same
    window lies within the reported tolerance error (x3, plus 1e-4 for the runs' own
    finite-window difference); for the linear rotor the error is at round-off level."""
    params = presets.symmetric(1, c=3943.6)
    x0 = _on_attractor(params)
    window = 30
    default = rotorjax.lyapunov(
        params, SPEED_RATIO, revolutions=window, transient=0, x0=x0, tolerance_revolutions=window
    ).check()
    tight = rotorjax.lyapunov(
        params,
        SPEED_RATIO,
        revolutions=window,
        transient=0,
        x0=x0,
        tolerance_revolutions=0,
        rtol=1e-11,
        atol=1e-15,
    ).check()
    assert np.isnan(float(tight.tolerance_error))
    error = float(default.tolerance_error)
    assert np.isfinite(error)
    assert abs(float(default) - float(tight)) <= 3 * error + 1e-4
    assert default.uncertainty >= max(error, float(default.stderr))
    linear = rotorjax.lyapunov(
        LINEAR["symmetric"], SPEED_RATIO, revolutions=20, transient=0, tolerance_revolutions=20
    ).check()
    assert float(linear.tolerance_error) < 1e-6
