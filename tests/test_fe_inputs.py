"""An FE rotor's inputs without surprises (issue #34): derivatives with respect to an
imbalance given to the constructor, refusals under jit, non-finite or unphysical inputs
named by their FE field, modal analysis of one-node and free-free rotors, and analyses that
hold only for the two-DOF rotor refusing an FERotor by name.

The derivatives are checked against closed forms of the linear (no contact) one-node rotor,
isotropic in x and y and started at rest without gravity: its response is linear in the
unbalance mass m_e (d/dm_e = response / m_e) and a phase phi rotates it by phi
(d/dphi (x, y) = (-y, x)); and, with rub, against central differences."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
import rotorjax.plot

M = np.diag([10.0, 10.0, 0.1, 0.1])
K = np.diag([1e6, 1e6, 1e4, 1e4])
RUB = dict(rub_node=0, delta=1e-4, kc=1e7, mu=0.1)
SPEED = 250.0  # rad/s, below the translational natural frequency sqrt(1e6 / 10) = 316
M_E, PHASE = 1e-3, 0.3  # kg m, rad


def _rotor(**overrides):
    return rj.FERotor(M, K, 1e-4 * K, **{**RUB, "imbalance": {0: (M_E, 0.0)}, **overrides})


def _end(values, adjoint, delta):
    """The final state (q, q') after one revolution from rest, of the rotor whose imbalance
    (m_e, phase) = `values` is given to the constructor (the mass and phase are leaves)."""
    rotor = rj.FERotor(
        M, K, 1e-4 * K, **{**RUB, "delta": delta}, imbalance={0: (values[0], values[1])}
    )
    response = rj.simulate(
        rotor,
        speed=SPEED,
        revolutions=1,
        keep=1,
        samples_per_revolution=1,
        rtol=1e-11,
        atol=1e-16,
        adjoint=adjoint,
    )
    return response.final_state


def _closed_form_jacobian(end, m_e):
    """d end / d(m_e, phase) of the linear isotropic rotor (module docstring): end / m_e,
    and the rotation's derivative, (x, y) -> (-y, x) in q and in q'."""
    x, y = end[[0, 4]], end[[1, 5]]
    rotation = np.zeros(8)
    rotation[[0, 4]], rotation[[1, 5]] = -y, x
    return np.stack([end / m_e, rotation], axis=1)


LINEAR = 1.0  # m: a clearance the orbit never reaches


@pytest.fixture(scope="module")
def linear_end():
    values = jnp.array([M_E, PHASE])
    end = np.asarray(_end(values, diffrax.ForwardMode(), LINEAR))
    assert np.max(np.abs(end[:2])) > 1e-6  # it moves: micrometres, far inside the clearance
    return values, end


def test_forward_derivatives_in_imbalance_mass_and_phase_are_the_closed_form(linear_end):
    values, end = linear_end
    forward = jax.jacfwd(lambda v: _end(v, diffrax.ForwardMode(), LINEAR))(values)
    expected = _closed_form_jacobian(end, M_E)
    np.testing.assert_allclose(forward, expected, rtol=1e-8, atol=1e-12 * np.max(np.abs(end)))


@pytest.mark.slow  # reverse mode's compilation (the forward test above checks the same)
def test_reverse_derivatives_in_imbalance_mass_and_phase_are_the_closed_form(linear_end):
    values, end = linear_end
    weights = jnp.asarray(np.random.default_rng(0).standard_normal(8))
    reverse = jax.grad(lambda v: weights @ _end(v, diffrax.RecursiveCheckpointAdjoint(), LINEAR))(
        values
    )
    expected = np.asarray(weights) @ _closed_form_jacobian(end, M_E)
    np.testing.assert_allclose(reverse, expected, rtol=1e-6)


@pytest.mark.slow  # two compilations of a rubbing FE solve
def test_derivatives_in_imbalance_with_rub_match_central_differences():
    """A clearance of 50 um, which the orbit crosses: both modes against central
    differences of the solve."""
    delta, values = 5e-5, jnp.array([M_E, PHASE])
    weights = jnp.asarray(np.random.default_rng(1).standard_normal(8))

    def end(v, adjoint):
        return weights @ _end(v, adjoint, delta) / delta

    forward = jax.jacfwd(lambda v: end(v, diffrax.ForwardMode()))(values)
    reverse = jax.grad(lambda v: end(v, diffrax.RecursiveCheckpointAdjoint()))(values)
    h = np.array([1e-4 * M_E, 1e-4])
    central = np.array(
        [
            (
                end(values + h[i] * e, diffrax.ForwardMode())
                - end(values - h[i] * e, diffrax.ForwardMode())
            )
            / (2 * h[i])
            for i, e in enumerate(np.eye(2))
        ]
    )
    np.testing.assert_allclose(forward, central, rtol=1e-4)
    np.testing.assert_allclose(reverse, central, rtol=1e-4)
    # The rub matters: the response is not linear in m_e (measured: 9.4 % off). The stator
    # is a centred circle, so the rotor with rub is still isotropic and a phase still
    # rotates the response: d/dphi is the rotation's derivative, with rub too.
    state = np.asarray(_end(values, diffrax.ForwardMode(), delta))
    linear = np.asarray(weights) @ _closed_form_jacobian(state, M_E) / delta
    assert abs(linear[0] / forward[0] - 1) > 0.05, (linear, forward)
    np.testing.assert_allclose(forward[1], linear[1], rtol=1e-8)
    np.testing.assert_allclose(reverse[1], linear[1], rtol=1e-6)


def test_identify_under_jit_is_a_type_error():
    t = np.arange(256) * (2 * np.pi / 300 / 64)
    orbit = rj.Orbit(t=t, x=1e-5 * np.cos(300 * t), y=1e-5 * np.sin(300 * t), speed=300.0)
    with pytest.raises(TypeError, match="identify: a fit is not jittable or differentiable"):
        jax.jit(lambda rotor: rj.identify(orbit, rotor, progress=False).params)(_rotor())


def _circle_orbit():
    t = np.arange(256) * (2 * np.pi / 300 / 64)  # 4 revolutions at 300 rad/s
    return rj.Orbit(t=t, x=1e-5 * np.cos(300 * t), y=1e-5 * np.sin(300 * t), speed=300.0)


def test_identify_refuses_node_for_a_guess_without_nodes_and_an_empty_fit():
    orbit = _circle_orbit()
    with pytest.raises(TypeError, match="guess must be RotorParams or an FERotor, got dict"):
        rj.identify(orbit, {"kc": 1e6}, node=0, progress=False)
    params = rj.presets.symmetric(1, c=3943.6)
    with pytest.raises(ValueError, match="node is for an FERotor guess.*give node=None"):
        rj.identify(orbit, params, node=0, progress=False)
    with pytest.raises(
        ValueError, match=r"fit must name at least one of \('m', 'kxx'.*'kc'.*got \(\)"
    ):
        rj.identify(orbit, params, fit=(), progress=False)
    with pytest.raises(ValueError, match=r"fit must name at least one of \('kc', 'mu', 'delta'"):
        rj.identify(orbit, _rotor(), fit=(), progress=False)


@pytest.mark.parametrize("phase", [np.nan, np.inf])
def test_a_non_finite_imbalance_phase_is_refused_naming_imbalance(phase):
    with pytest.raises(ValueError, match=r"imbalance\[0\] phase \(rad\) must be finite") as error:
        _rotor(imbalance={0: (M_E, phase)})
    assert error.value.name == "imbalance"


def test_a_negative_imbalance_mass_is_named_by_imbalance():
    with pytest.raises(ValueError, match=r"imbalance\[0\] m_e .* >= 0") as error:
        _rotor(imbalance={0: (-1e-4, 0.0)})
    assert error.value.name == "imbalance"


UNSUPPORTED = {
    "free-free (singular)": (np.diag([1e6, 1e6, 0.0, 1e4]), "0 1/s\\^2"),
    "indefinite": (np.diag([1e6, -1e6, 1e4, 1e4]), "-1e\\+05 1/s\\^2"),
}


@pytest.mark.parametrize("stiffness, value", UNSUPPORTED.values(), ids=UNSUPPORTED.keys())
def test_a_k_that_is_not_positive_definite_is_refused_for_a_speed_ratio(stiffness, value):
    """The rotor is built (its modal analysis takes it); simulate, sweep and lyapunov at a
    speed ratio (omega_bar undefined) refuse it before any work, naming K, why, and the
    eigenvalue."""
    rotor = rj.FERotor(M, stiffness, **RUB, imbalance={0: (M_E, 0.0)})
    words = f"K must be positive definite .*rigid-body mode.* is {value}.*omega_bar"
    calls = [
        ("simulate", lambda: rj.simulate(rotor, 1.2, revolutions=2, keep=1)),
        ("sweep", lambda: rj.sweep(rotor, "speed_ratio", [1.0, 2.0], revolutions=2, keep=1)),
        (
            "sweep",
            lambda: rj.sweep(rotor, "kc", [1e6, 1e7], speed_ratio=1.0, revolutions=2, keep=1),
        ),
        ("lyapunov", lambda: rj.lyapunov(rotor, 1.2, revolutions=2, transient=1)),
    ]
    for caller, call in calls:
        with pytest.raises(ValueError, match=f"{caller}: {words}") as error:
            call()
        assert error.value.name == "K"


def test_an_indefinite_k_has_no_default_start():
    """At a speed in rad/s (no omega_bar needed) the default start, the static deflection,
    is refused for an indefinite K, which solves K q = f_g to an unstable point (before:
    simulated from it, diverged); with x0 given the rotor is integrated."""
    stiffness, value = UNSUPPORTED["indefinite"]
    rotor = rj.FERotor(M, stiffness, **RUB, imbalance={0: (M_E, 0.0)})
    words = f"simulate: K must be positive definite .* is {value}.*static deflection"
    with pytest.raises(ValueError, match=words) as error:
        rj.simulate(rotor, speed=SPEED, revolutions=2, keep=1)
    assert error.value.name == "K"


def test_a_failed_fe_solve_names_the_fe_fields_not_the_two_dof_ones(linear_end):
    """A traced-style invalid value (delta < 0 set past the constructor, as jit or grad
    would carry it): the Response's reason is the FERotor's ranges. Same settings as
    `linear_end`'s solve, so no new compilation."""
    import equinox as eqx

    rotor = eqx.tree_at(
        lambda r: r.delta, _rotor(delta=LINEAR), jnp.asarray(-1.0, dtype=jnp.float64)
    )
    with pytest.warns(RuntimeWarning, match="the solve failed"):
        response = rj.simulate(
            rotor,
            speed=SPEED,
            revolutions=1,
            keep=1,
            samples_per_revolution=1,
            rtol=1e-11,
            atol=1e-16,
            adjoint=diffrax.ForwardMode(),
        )
    assert not bool(response.success)
    assert "an FERotor's delta must be > 0" in response.reason, response.reason
    assert "here delta = -1.0" in response.reason
    assert "m and delta must be > 0; kxx" not in response.reason


def test_a_traced_negative_g_of_an_fe_rotor_fails_its_solve_naming_g(linear_end):
    """Every named parameter's range (`FERotor.parameters`) is checked inside the solve: g
    < 0 set past the constructor (which refuses it) fails as invalid inputs, naming g."""
    import equinox as eqx

    rotor = eqx.tree_at(lambda r: r.g, _rotor(delta=LINEAR), jnp.asarray(-1.0, dtype=jnp.float64))
    with pytest.warns(RuntimeWarning, match="the solve failed"):
        response = rj.simulate(
            rotor,
            speed=SPEED,
            revolutions=1,
            keep=1,
            samples_per_revolution=1,
            rtol=1e-11,
            atol=1e-16,
            adjoint=diffrax.ForwardMode(),
        )
    assert not bool(response.success)
    assert "here g = -1.0" in response.reason, response.reason


BAD_SCALARS = [
    (name, value)
    for name in ("delta", "kc", "mu", "g", "stator_offset")
    for value in (None, 1 + 1j, "1e-4")
]


@pytest.mark.parametrize("name, value", BAD_SCALARS)
def test_none_complex_or_text_for_a_scalar_is_refused_naming_it(name, value):
    with pytest.raises(ValueError, match=f"FERotor: {name} must be .*real") as error:
        _rotor(**{name: value})
    assert error.value.name == name


MATRICES = {
    "an empty M": (dict(M=np.zeros((0, 0)), K=np.zeros((0, 0))), "M", "at least \\(2, 2\\)"),
    "a complex K": (dict(K=K + 1j * np.eye(4)), "K", "a real matrix"),
    "a G not skew": (dict(G=np.eye(4)), "G", "G must be skew-symmetric"),
}


@pytest.mark.parametrize("arrays, name, words", MATRICES.values(), ids=MATRICES.keys())
def test_a_bad_matrix_is_refused_naming_it(arrays, name, words):
    given = {"M": M, "K": K, **arrays}
    with pytest.raises(ValueError, match=words) as error:
        rj.FERotor(given.pop("M"), given.pop("K"), **given, **RUB)
    assert error.value.name == name


def test_a_skew_gyroscopic_matrix_is_taken():
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = 0.2, -0.2
    np.testing.assert_array_equal(rj.FERotor(M, K, G=G, **RUB).G, G)


def test_a_one_node_translational_rotor_has_the_jeffcott_frequencies():
    """2x2 matrices, (x, y) only: omega = sqrt(k / m) in each direction, each a critical
    speed (G = 0), and the figures draw them."""
    m, kxx, kyy = 10.0, 1e6, 2e6
    rotor = rj.FERotor(m * np.eye(2), np.diag([kxx, kyy]), **RUB)
    expected = np.sqrt(np.array([kxx, kyy]) / m)
    np.testing.assert_allclose(rotor.natural_frequencies(0.0), expected, rtol=1e-12)
    np.testing.assert_allclose(rotor.critical_speeds([1.0, 1000.0]), expected, rtol=1e-10)
    figure = rj.plot.campbell(rotor, [1.0, 1000.0])
    critical = [line for line in figure.axes[0].lines if line.get_label() == "critical speeds"]
    np.testing.assert_allclose(critical[0].get_xdata(), expected, rtol=1e-10)
    assert len(rj.plot.mode_shape_figure(rotor, 0.0, modes=None).axes) == 2


def _free_free_beam(elements: int):
    """A uniform beam of `elements` Euler-Bernoulli elements in both planes, without
    supports (tests/test_fe_modal.py's pinned beam without its pins)."""
    from test_fe_modal import DIAMETER, E, RHO, SPAN, _hermite_element

    area, EI = np.pi * DIAMETER**2 / 4, E * np.pi * DIAMETER**4 / 64
    k, m = _hermite_element(SPAN / elements, EI, RHO * area)
    n = 4 * (elements + 1)
    Mb, Kb = np.zeros((n, n)), np.zeros((n, n))
    sign = np.array([1.0, -1.0, 1.0, -1.0])
    for e in range(elements):
        a, b = 4 * e, 4 * (e + 1)
        xz, yz = [a, a + 3, b, b + 3], [a + 1, a + 2, b + 1, b + 2]
        Mb[np.ix_(xz, xz)] += m
        Kb[np.ix_(xz, xz)] += k
        Mb[np.ix_(yz, yz)] += sign[:, None] * m * sign[None, :]
        Kb[np.ix_(yz, yz)] += sign[:, None] * k * sign[None, :]
    return Mb, Kb, np.sqrt(EI / (RHO * area)), SPAN


def test_a_free_free_beam_has_its_flexible_modes_and_no_simulation():
    """omega_i = (beta_i L)^2 / L^2 sqrt(EI / rho A), beta_i L = 4.730, 7.853, 10.996 (the
    roots of cos(bL) cosh(bL) = 1), each twice; the four rigid-body modes are left out.
    A simulation refuses the rotor, naming K."""
    Mb, Kb, wave, span = _free_free_beam(8)
    rotor = rj.FERotor(Mb, Kb, **RUB)
    beta_l = np.array([4.730040745, 7.853204624, 10.99560784])
    exact = np.repeat(beta_l**2 / span**2 * wave, 2)
    frequencies = rotor.natural_frequencies(0.0)
    # Measured (8 elements): 8.1e-5, 5.8e-4 and 2.1e-3 relative, the cubic element's h^4
    # error (16 elements: 5.2e-6, 3.9e-5, 1.5e-4).
    np.testing.assert_allclose(frequencies[:6], exact, rtol=5e-3)
    assert rotor.mode_shapes(0.0, 6).shapes.shape == (6, 9, 4)
    critical = rotor.critical_speeds(np.linspace(10.0, 1.1 * exact[0], 8))
    np.testing.assert_allclose(critical, frequencies[0], rtol=1e-10)
    with pytest.raises(ValueError, match="K must be positive definite"):
        rj.simulate(rotor, 0.5, revolutions=2, keep=1)


def test_a_rotor_without_oscillating_modes_has_none_and_its_figures_say_so():
    """K = 0: every mode rigid-body. No natural frequency and no critical speed; the
    figures, with nothing to draw, refuse."""
    rotor = rj.FERotor(M, np.zeros((4, 4)), **RUB)
    assert rotor.natural_frequencies(0.0).size == 0
    assert rotor.mode_shapes(0.0).shapes.shape == (0, 1, 4)
    assert rotor.critical_speeds([1.0, 1000.0]).size == 0
    with pytest.raises(ValueError, match="campbell: the rotor has no oscillating mode"):
        rj.plot.campbell(rotor, [1.0, 1000.0])
    with pytest.raises(ValueError, match="mode_shape_figure: the rotor has no oscillating mode"):
        rj.plot.mode_shape_figure(rotor, 0.0, modes=None)


def test_two_dof_only_analyses_refuse_an_fe_rotor_naming_what_they_take():
    rotor = _rotor()
    with pytest.raises(TypeError, match="gravity_threshold: params must be RotorParams"):
        rj.gravity_threshold(rotor, ratio=0.1)
    with pytest.raises(TypeError, match="basins: params must be RotorParams.*FERotor's state"):
        rj.basins(rotor, speed=SPEED, ux=[0.0, 1e-5], uy=[0.0], revolutions=4, keep=2)


def test_what_identify_asks_of_a_model_the_model_answers():
    """`identify` asks the model, never its type (`tests/test_model_interface.py`): the
    two-DOF rotor has one node, observes its rub, has the nuisances and the equation-error
    start, and its forcing turned by a phase is the unturned one a phase later; an FERotor
    has its nodes (None: the rub node), no nuisance, refuses a concrete turn of its own
    imbalance, and its stator's centre is its `stator_offset`. The linear unknown kxy's
    scale is sqrt(kxx kyy), also where the model is traced."""
    from rotorjax._model._rigid import as_model

    two_dof = as_model(rj.presets.symmetric(1, c=3943.6))
    assert two_dof.nodes == 1 and two_dof.observed_at(None) is two_dof and two_dof.observes_rub
    with pytest.raises(ValueError, match="has one node"):
        two_dof.observed_at(1)
    assert two_dof.nuisances == ("imbalance_phase", "probe_offset")
    assert two_dof.has_equation_error_estimate
    speed, x = 300.0, jnp.array([1e-5, -2e-5, 3e-5, 4e-5])
    turned = two_dof.with_imbalance_phase(0.3).vector_field(rj.HardContact(), speed)
    unturned = two_dof.vector_field(rj.HardContact(), speed)
    np.testing.assert_allclose(turned(1.0, x), unturned(1.3, x), rtol=1e-13)
    kxx, kyy = float(two_dof.parameter("kxx")), float(two_dof.parameter("kyy"))
    assert two_dof.parameters["kxy"].scale == pytest.approx(np.sqrt(kxx * kyy), rel=1e-15)
    traced = jax.jit(lambda model: model.parameters["kxy"].scale)(two_dof)
    assert float(traced) == pytest.approx(np.sqrt(kxx * kyy), rel=1e-15)

    beam = np.kron(np.array([[2.0, -1.0], [-1.0, 2.0]]), K)  # two nodes coupled by a spring
    rotor = rj.FERotor(
        np.kron(np.eye(2), M),
        beam,
        1e-4 * beam,
        **{**RUB, "rub_node": 1},
        stator_offset=(1e-6, -2e-6),
    )
    assert rotor.nodes == 2 and rotor.observed_at(None).probe_node == 1
    assert rotor.observed_at(None).observes_rub and not rotor.observed_at(0).observes_rub
    assert rotor.nuisances == () and not rotor.has_equation_error_estimate
    assert rotor.with_imbalance_phase(0.0) is rotor
    with pytest.raises(ValueError, match="imbalance_phase must be 0"):
        rotor.with_imbalance_phase(0.3)
    np.testing.assert_array_equal(np.asarray(rotor.stator_centre, dtype=float), [1e-6, -2e-6])
    # What fit= may name is the model's: gravity is a parameter an FERotor does not fit.
    assert not rotor.parameters["g"].fit
    with pytest.raises(ValueError, match=r"for an FERotor its fields.*got 'g'"):
        rj.identify(_circle_orbit(), rotor, fit=("kc", "g"), progress=False)
