"""Periodic orbits by harmonic balance (`harmonic_balance`) and Hill stability, against
references that do not balance harmonics: the closed-form linear unbalance response and
monodromy (tests/_oracle.py), shooting (`periodic_orbit`) with the same contact law on the
paper's orbits and on a finite-element rotor, and central differences of the residual."""

import jax.numpy as jnp
import numpy as np
import pytest
from _oracle import linear_monodromy, linear_steady_state
from test_fe import _beam_rotor_matrices, _unbalance_response
from test_fe_periodic import G, M_E, PHASE, SPEED, TOLERANCES, _beam_rotor, _matched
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


def test_sub_harmonic_balance_of_a_linear_orbit_is_its_repetition(linear):
    """period=2 (harmonics of tau / 2) off the stator: the P1 response again, its odd
    harmonics zero, and the multipliers of the two-revolution map, the squares of the
    closed-form monodromy's."""
    delta = float(linear.delta)
    n = float(linear.speed(LINEAR_RATIO))
    orbit = rj.harmonic_balance(
        linear, LINEAR_RATIO, period=2, harmonics=4, x0=np.zeros(4), newton_tol=1e-13
    ).check()
    assert orbit.poincare.shape == (2, 4)
    odd = np.asarray(orbit.coefficients)[[1, 3, 5, 7]]  # a_1, a_3, b_1, b_3
    assert np.abs(odd).max() / delta < 1e-12
    tau = np.linspace(0.0, 4 * np.pi, 33)
    assert _distance(orbit.waveform(tau), linear_steady_state(linear, n, tau), delta) < 1e-10
    twice = np.linalg.eigvals(linear_monodromy(linear, n)) ** 2
    assert _matched(orbit.multipliers, twice) < 1e-10


@pytest.fixture(scope="module")
def smooth_fig3(fig3):
    """Fig. 3's rubbing P1 with a wide smooth law, whose harmonics decay fast."""
    law = rj.SmoothContact(width=0.5)
    return law, rj.harmonic_balance(fig3, RATIO, harmonics=20, contact=law, settle=60).check()


def test_smooth_orbit_returns_after_one_revolution(fig3, smooth_fig3):
    """One revolution of `simulate` from the balanced orbit's state returns to it, to the
    truncation error; and det M = exp(trace of the linearised field over a revolution),
    the trace -2 c / (m n) whatever the contact does (Coulomb friction of fixed direction
    adds none): the product of Hill's multipliers, exp(2 pi sum lambda)."""
    law, orbit = smooth_fig3
    delta = float(fig3.delta)
    assert float(orbit.max_radius) > 1.0 - law.width  # in the law's contact zone
    assert float(orbit.residual) < 1e-10
    back = rj.simulate(
        fig3, RATIO, revolutions=1, keep=1, x0=orbit.state, contact=law, rtol=1e-11, atol=1e-17
    )
    assert _distance(back.final_state, orbit.state, delta) < float(orbit.truncation_error)
    np.testing.assert_allclose(
        orbit.waveform(2 * np.pi * np.arange(3)), np.tile(orbit.state, (3, 1)), rtol=0, atol=1e-15
    )
    n = float(fig3.speed(RATIO))
    expected = np.exp(-2 * 2 * np.pi * float(fig3.c) / (float(fig3.m) * n))
    np.testing.assert_allclose(np.prod(np.asarray(orbit.multipliers)).real, expected, rtol=1e-6)
    assert bool(orbit.stable)


@pytest.mark.slow
@pytest.mark.parametrize(
    "width, harmonics, tight",
    [(0.5, (10, 20, 40), 40), (0.2, (20, 40, 80), 80)],
    ids=["stable", "unstable"],
)
def test_smooth_law_orbits_converge_to_shooting(fig3, width, harmonics, tight):
    """Fig. 3's P1 with a smooth law (stable at width 0.5, a period-doubling unstable one
    at 0.2): the difference to shooting's orbit falls with H and stays within the
    truncation error estimate (plus shooting's own accuracy, 1e-9 delta); Hill's
    multipliers give shooting's verdict and, at the largest H, its multipliers to 1e-6."""
    law = rj.SmoothContact(width=width)
    delta = float(fig3.delta)
    reference = rj.periodic_orbit(fig3, RATIO, contact=law, newton_tol=1e-10).check()
    differences = []
    for h in harmonics:
        orbit = rj.harmonic_balance(fig3, RATIO, harmonics=h, contact=law, x0=reference.state)
        orbit.check()
        difference = _distance(orbit.state, reference.state, delta)
        assert difference < float(orbit.truncation_error) + 1e-9, h
        assert abs(float(orbit.max_radius) - float(reference.max_radius)) < (
            float(orbit.truncation_error) + 1e-9
        )
        differences.append(difference)
        if h == tight:
            assert _matched(orbit.multipliers, reference.multipliers) < 1e-6
            assert bool(orbit.stable) == bool(reference.stable)
    assert differences[1] < 0.1 * differences[0]
    assert differences[2] < differences[1] or differences[2] < 1e-9


def test_non_contacting_fe_rotor_is_the_linear_unbalance_response(tmp_path):
    """An FERotor off the stator (whole state (q, q'), 24 of them), from the linear
    start: a_0 the static deflection, a_1, b_1 the closed-form unbalance response Q
    (q = Re(Q e^{i tau})), and the multipliers exp(2 pi lambda_i / n) of the first-order
    system's eigenvalues."""
    rotor = _beam_rotor(delta=1e-2, g=G)
    orbit = rj.harmonic_balance(rotor, speed=SPEED, harmonics=1, settle=0).check()
    M, K, C, Gyro = (np.asarray(a) for a in (rotor.M, rotor.K, rotor.C, rotor.G))
    dofs = M.shape[0]
    assert orbit.coefficients.shape == (3, 2 * dofs)
    Q = _unbalance_response(M, K, C, Gyro, SPEED, 1, M_E, PHASE)
    e_y = np.zeros(dofs)
    e_y[1::4] = 1.0
    static = np.linalg.solve(K, -G * M @ e_y)
    zero = np.zeros(dofs)
    expected = np.stack(
        [
            np.concatenate([static, zero]),
            np.concatenate([Q.real, -Q.imag]),
            np.concatenate([-Q.imag, -Q.real]),
        ]
    )
    amplitude = np.max(np.abs(Q))
    assert np.max(np.abs(np.asarray(orbit.coefficients) - expected)) < 1e-10 * amplitude
    inverse = np.linalg.inv(M)
    A = np.block(
        [[np.zeros((dofs, dofs)), np.eye(dofs)], [-inverse @ K, -inverse @ (C + SPEED * Gyro)]]
    )
    assert _matched(orbit.multipliers, np.exp(2 * np.pi * np.linalg.eigvals(A) / SPEED)) < 1e-9
    round_trip(orbit, tmp_path, "fe_harmonic.nc")  # the whole state's width, from the file


@pytest.mark.slow
def test_hard_law_orbit_converges_slowly(fig3):
    """Fig. 3's P1 with the hard law, whose kink makes the field's harmonics decay as
    h^-2: the orbit still approaches shooting's as H doubles, within the truncation error,
    and Hill's verdict is shooting's; but far more slowly than with a smooth law
    (docs/harmonic_balance.md)."""
    delta = float(fig3.delta)
    reference = rj.periodic_orbit(fig3, RATIO, newton_tol=1e-10).check()
    differences = []
    for harmonics in (40, 80):
        orbit = rj.harmonic_balance(fig3, RATIO, harmonics=harmonics, x0=reference.state)
        orbit.check()
        difference = _distance(orbit.state, reference.state, delta)
        assert difference < float(orbit.truncation_error)
        assert bool(orbit.stable) == bool(reference.stable)
        differences.append(difference)
    assert differences[1] < differences[0]


@pytest.mark.slow
def test_fig4_p2_stable_p1_unstable_as_shooting_finds(fig4):
    """Fig. 4 with the hard law: the period-2 orbit (harmonics of tau / 2) is stable and the
    P1 orbit it doubled from unstable, as shooting finds them; both within the truncation
    error of shooting's states. The hard law's kink makes the verdict need H >= 40."""
    delta = float(fig4.delta)
    for period, harmonics, stable in ((2, 80, True), (1, 40, False)):
        reference = rj.periodic_orbit(fig4, RATIO, period=period, newton_tol=1e-10).check()
        assert bool(reference.stable) is stable
        orbit = rj.harmonic_balance(
            fig4, RATIO, period=period, harmonics=harmonics, x0=reference.state
        ).check()
        assert bool(orbit.stable) is stable
        assert _distance(orbit.state, reference.state, delta) < float(orbit.truncation_error)
        assert _distance(orbit.poincare, reference.poincare, delta) < float(orbit.truncation_error)
        if period == 2:  # two distinct Poincaré points: a genuine period-2 orbit
            points = np.asarray(orbit.poincare)[:, [0, 2]] / delta
            assert np.abs(points[0] - points[1]).max() > 0.1
        else:  # the leading multiplier below -1, shooting's too: a period doubling
            assert np.asarray(reference.multipliers)[0].real < -1.0
            assert np.asarray(orbit.multipliers)[0].real < -1.0


def _offset_fe_rotor(modes=None) -> rj.FERotor:
    """The three-node beam rotor of tests/test_fe_periodic.py with its stator offset by
    delta / 3: one contact a revolution, not a full annular rub."""
    M, K, C, Gyro = _beam_rotor_matrices(nodes=3, disk_node=1)
    delta = 3e-5
    return rj.FERotor(
        M,
        K,
        C,
        Gyro,
        rub_node=1,
        delta=delta,
        kc=1e6,
        mu=0.1,
        imbalance={1: (M_E, PHASE)},
        probe_node=0,
        stator_offset=(delta / 3, 0.0),
        modes=modes,
    )


@pytest.mark.slow
def test_rubbing_fe_rotor_orbit_converges_to_shooting():
    """An FERotor reduced to 4 modes (and the static correction at its rub node) rubbing
    once a revolution (a smooth law): the balanced orbit of its modal coordinates
    approaches shooting's as H grows, within the truncation error; Hill's multipliers are
    shooting's. (The full-order rotor balances through the same code: the fast tests'
    contact-free FE case.)"""
    rotor = _offset_fe_rotor(4)
    delta = 3e-5
    law = rj.SmoothContact(width=0.5)
    reference = rj.periodic_orbit(rotor, speed=SPEED, settle=60, contact=law, **TOLERANCES)
    reference.check()
    assert float(reference.max_radius) > 1.0 - law.width  # in the law's contact zone
    differences = []
    for harmonics in (5, 10):
        orbit = rj.harmonic_balance(
            rotor, speed=SPEED, harmonics=harmonics, contact=law, x0=reference.state
        ).check()
        assert orbit.coefficients.shape == (2 * harmonics + 1, rotor.state_size)
        difference = _distance(orbit.state, reference.state, delta)
        assert difference < float(orbit.truncation_error) + 1e-8
        differences.append(difference)
    assert differences[1] < 0.5 * differences[0]
    assert _matched(orbit.multipliers, reference.multipliers) < 1e-6
    assert bool(orbit.stable) == bool(reference.stable)


def test_a_model_defined_outside_the_package_balances_through_the_interface():
    """tests/test_third_model.py's two discs, each with its own Rub (no contact: kc = 0),
    a model rotorjax never saw: the orbit is the closed-form response of the linear
    structure and the multipliers e^{2 pi lambda / n} (each twice: x and y)."""
    from test_third_model import RUB_1, RUB_2, _columns, _eigenvalues, _two_discs
    from test_third_model import _unbalance_response as _two_disc_response

    model = _two_discs(rub_1=(RUB_1[0], 0.0, 0.1), rub_2=(RUB_2[0], 0.0, 0.1), g=0.0)
    speed = 1.5 * float(model.omega_bar)
    orbit = rj.harmonic_balance(model, speed=speed, harmonics=2, settle=0).check()
    U = _two_disc_response(model, speed)
    tau = np.linspace(0.0, 2 * np.pi, 9)
    want = np.concatenate([_columns(U[0], tau), _columns(U[1], tau)], axis=-1)
    np.testing.assert_allclose(orbit.waveform(tau), want, rtol=0, atol=1e-10 * abs(U).max())
    expected = np.exp(2 * np.pi * _eigenvalues(model) / speed)
    assert _matched(orbit.multipliers, np.concatenate([expected, expected])) < 1e-9
