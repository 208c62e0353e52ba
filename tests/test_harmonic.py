"""Periodic orbits by harmonic balance (`harmonic_balance`) and Hill stability, against
references that do not balance harmonics: the closed-form linear unbalance response and
monodromy (tests/_oracle.py), shooting (`periodic_orbit`) with the same contact law on the
paper's orbits and on a finite-element rotor, and central differences of the residual."""

import jax.numpy as jnp
import numpy as np
import pytest
from _oracle import linear_monodromy, linear_steady_state
from test_fe_periodic import SPEED, TOLERANCES, _beam_rotor, _matched
from test_io import round_trip

import rotorjax as rj
from rotorjax._analysis._harmonic import BalanceSetup, _linearised_balance, default_samples
from rotorjax._model._rigid import as_model

RATIO = 1.54  # n / omega_n of Figs. 3-6
LINEAR_RATIO = 1.3


@pytest.fixture(scope="module")
def linear():
    """A large clearance: the orbit never touches the stator, the field is affine."""
    return rj.presets.asymmetric(2, delta=1e-2)


@pytest.fixture(scope="module")
def fig3():
    return rj.presets.symmetric(1, c=3943.6)


@pytest.fixture(scope="module")
def fig4():
    return rj.presets.symmetric(1, c=4820.0)


def _distance(a, b, delta) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / delta


@pytest.mark.parametrize("harmonics", [1, 2, 3])
def test_linear_orbit_is_the_closed_form_unbalance_response(linear, harmonics):
    """Off the stator the orbit is the static deflection plus the linear unbalance response
    (one harmonic, exactly representable for every H >= 1), and Hill's exponents are the
    constant state matrix's eigenvalues: the multipliers are those of the closed-form
    monodromy exp(2 pi A)."""
    delta = float(linear.delta)
    n = float(linear.speed(LINEAR_RATIO))
    # From the zero state: the guess (one simulated revolution) is off the orbit.
    orbit = rj.harmonic_balance(
        linear, LINEAR_RATIO, harmonics=harmonics, x0=np.zeros(4), newton_tol=1e-13
    ).check()
    assert int(orbit.num_newton_steps) >= 1
    assert orbit.coefficients.shape == (2 * harmonics + 1, 4)
    tau = np.linspace(0.0, 2 * np.pi, 25)
    expected = linear_steady_state(linear, n, tau)
    assert _distance(orbit.waveform(tau), expected, delta) < 1e-10
    assert _distance(orbit.state, expected[0], delta) < 1e-10
    assert _distance(orbit.poincare[0], expected[0], delta) < 1e-10
    assert float(orbit.max_radius) < 1.0
    assert float(orbit.truncation_error) < 1e-12  # no harmonic beyond the first
    monodromy = np.linalg.eigvals(linear_monodromy(linear, n))
    assert _matched(orbit.multipliers, monodromy) < 1e-10
    np.testing.assert_allclose(
        np.exp(2 * np.pi * np.asarray(orbit.exponents)), orbit.multipliers, rtol=1e-12
    )
    moduli = np.abs(np.asarray(orbit.multipliers))
    assert np.all(np.diff(moduli) <= 1e-12) and bool(orbit.stable)
    assert float(orbit.speed_ratio) == pytest.approx(LINEAR_RATIO, rel=1e-14)


def test_linear_start_is_the_linear_response(linear):
    """settle=0: the response linearised about the zero state, the linear unbalance
    response itself where that is clear of contact (Newton has nothing left to do)."""
    n = float(linear.speed(LINEAR_RATIO))
    orbit = rj.harmonic_balance(linear, LINEAR_RATIO, harmonics=2, settle=0).check()
    assert int(orbit.num_newton_steps) == 0
    tau = np.linspace(0.0, 2 * np.pi, 9)
    expected = linear_steady_state(linear, n, tau)
    assert _distance(orbit.waveform(tau), expected, float(linear.delta)) < 1e-10


def test_harmonic_orbit_file_round_trip(linear, tmp_path):
    orbit = rj.harmonic_balance(linear, LINEAR_RATIO, harmonics=2, settle=0).check()
    loaded, _ = round_trip(orbit, tmp_path, "harmonic.nc")
    assert loaded.harmonics == 2 and loaded.period == 1
    assert loaded.samples == default_samples(2)
    # A failed orbit (NaN data) round-trips too.
    failed = rj.harmonic_balance(
        linear, LINEAR_RATIO, harmonics=2, x0=np.zeros(4), max_newton_steps=0
    )
    assert not bool(failed.success)
    round_trip(failed, tmp_path, "failed.nc")


def test_bad_input_is_refused_naming_the_argument(fig3):
    with pytest.raises(ValueError, match=r"harmonics must be an integer >= 1, got 0"):
        rj.harmonic_balance(fig3, RATIO, harmonics=0)
    with pytest.raises(ValueError, match=r"samples must be an integer >= 7, got 6"):
        rj.harmonic_balance(fig3, RATIO, harmonics=3, samples=6)
    with pytest.raises(ValueError, match=r"period must be an integer >= 1, got 0"):
        rj.harmonic_balance(fig3, RATIO, period=0)
    with pytest.raises(ValueError, match=r"x0 must be a finite state .* of shape \(4,\)"):
        rj.harmonic_balance(fig3, RATIO, x0=[0.0, 0.0])
    with pytest.raises(ValueError, match="newton_tol"):
        rj.harmonic_balance(fig3, RATIO, newton_tol=2.0)
    with pytest.raises(TypeError, match="contact must be a contact law"):
        rj.harmonic_balance(fig3, RATIO, contact="hard")
    with pytest.raises(TypeError, match="exactly one"):
        rj.harmonic_balance(fig3)
    with pytest.raises(TypeError, match="params must be RotorParams or an FERotor"):
        rj.harmonic_balance({"m": 1.0}, RATIO)
    rotor = _beam_rotor(delta=1e-4)
    with pytest.raises(ValueError, match=r"x0 must be a finite state \(q, q'\) of shape \(24,\)"):
        rj.harmonic_balance(rotor, speed=SPEED, x0=np.zeros(4))


def test_failed_solve_is_reported(fig3):
    """No Newton step allowed from a guess off the orbit: failed, data NaN, check raises."""
    orbit = rj.harmonic_balance(
        fig3, RATIO, harmonics=4, x0=np.zeros(4), contact=rj.SmoothContact(0.5), max_newton_steps=0
    )
    assert not bool(orbit.success) and not bool(orbit.stable)
    assert float(orbit.residual) > 1e-10
    for field in ("coefficients", "state", "poincare", "multipliers", "exponents"):
        assert np.all(np.isnan(np.asarray(getattr(orbit, field)))), field
    assert "harmonic balance residual" in orbit.reason
    with pytest.raises(RuntimeError, match="no harmonic balance orbit found"):
        orbit.check()


def test_newton_jacobian_matches_central_differences(fig3):
    """The forward-mode Jacobian through the AFT against central differences of the
    residual, at a point in contact with a smooth law (where both are defined)."""
    model = as_model(fig3)
    harmonics = 3
    setup = BalanceSetup(
        model,
        jnp.asarray(float(fig3.speed(RATIO))),
        rj.SmoothContact(0.5),
        None,
        1,
        harmonics,
        default_samples(harmonics),
    )
    rng = np.random.default_rng(0)
    z = 0.3 * rng.standard_normal((2 * harmonics + 1, 4))
    z[1, 0] = z[4, 2] = 1.1  # a whirl beyond the clearance: the contact acts
    r, jacobian, _, step, ok = setup.linearise(z)
    assert ok
    eps = 1e-6
    columns = []
    for k in range(z.size):
        e = np.zeros(z.size)
        e[k] = eps
        e = e.reshape(z.shape)
        plus = setup.linearise(z + e)[0]
        minus = setup.linearise(z - e)[0]
        columns.append(((plus - minus) / (2 * eps)).ravel())
    fd = np.stack(columns, axis=1)
    assert np.abs(fd).max() > 1.0  # the contact's stiffness is in it
    np.testing.assert_allclose(jacobian, fd, rtol=0, atol=1e-7 * np.abs(fd).max())
    np.testing.assert_allclose(jacobian @ step.ravel(), -r.ravel(), rtol=0, atol=1e-10)
    # The kernel's derivative in a control value: the clearance, by central differences.
    value = float(fig3.delta)
    args = (model, setup.speed, "delta", setup.contact, 1, harmonics, setup.samples)
    _, _, jac_value, _, _ = _linearised_balance(jnp.asarray(z), jnp.asarray(value), *args)
    h = 1e-6 * value
    plus = _linearised_balance(jnp.asarray(z), jnp.asarray(value + h), *args)[0]
    minus = _linearised_balance(jnp.asarray(z), jnp.asarray(value - h), *args)[0]
    fd_value = (np.asarray(plus) - np.asarray(minus)) / (2 * h)
    np.testing.assert_allclose(jac_value, fd_value, rtol=0, atol=1e-6 * np.abs(fd_value).max())
