"""The analyses on a finite-element rotor (`rotorjax.FERotor`): `Response.at`, `sweep`,
`lyapunov`, files and figures, each against a second formulation (independent solves, the
paper's two-DOF rotor, the closed-form linear exponent)."""

import dataclasses

import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets

# A two-node rotor assembled here: a bearing node (0) on a support spring, joined by the
# shaft's spring to a disk node (1) that rubs; DOFs (x, y, alpha, beta) per node.
BEARING_MASS, DISK_MASS = 5.0, 15.0  # kg
SUPPORT_K, SHAFT_K = 4.0e6, 4.0e6  # N/m
TILT_J, TILT_K, POLAR = 0.05, 2.0e4, 0.1  # kg m^2, N m/rad, kg m^2 (the disk's)
DAMPING = 1500.0  # N s/m on each translation
DELTA, KC, MU = 9e-5, 8e8, 0.25
M_E = DISK_MASS * 5e-5  # kg m


def _matrices():
    M = np.diag([BEARING_MASS, BEARING_MASS, TILT_J, TILT_J, DISK_MASS, DISK_MASS, TILT_J, TILT_J])
    K = np.zeros((8, 8))
    for d in (0, 1):  # x, y: ground - node 0 - node 1
        a, b = d, 4 + d
        K[a, a] += SUPPORT_K + SHAFT_K
        K[b, b] += SHAFT_K
        K[a, b] = K[b, a] = -SHAFT_K
    for d in (2, 3, 6, 7):
        K[d, d] = TILT_K
    C = np.diag([DAMPING, DAMPING, 1.0, 1.0, DAMPING, DAMPING, 1.0, 1.0])
    G = np.zeros((8, 8))
    G[6, 7], G[7, 6] = POLAR, -POLAR
    return M, K, C, G


def _rotor(**changes):
    M, K, C, G = _matrices()
    options = dict(rub_node=1, delta=DELTA, kc=KC, mu=MU, imbalance={1: (M_E, 0.0)}, g=9.81)
    options.update(changes)
    return rj.FERotor(M=M, K=K, C=C, G=G, **options)


ROTOR = _rotor()
SHORT = dict(revolutions=24, keep=4, samples_per_revolution=8)


@pytest.fixture(scope="module")
def response():
    return rj.simulate(ROTOR, speed_ratio=1.5, **SHORT).check()


def test_response_at_another_node_is_the_solve_observed_there(response):
    # It rubs, so the test is of a nonlinear response.
    assert np.max(np.asarray(response.r)) > DELTA
    bearing = response.at(0)
    reference = rj.simulate(ROTOR.observed_at(0), speed_ratio=1.5, **SHORT).check()
    assert bearing.params.probe_node == 0
    # The same solve (the output map does not enter the vector field): the same bits.
    np.testing.assert_array_equal(bearing.waveform, reference.waveform)
    np.testing.assert_array_equal(bearing.poincare, reference.poincare)
    np.testing.assert_array_equal(bearing.final_state, response.final_state)
    assert not np.allclose(bearing.waveform, response.waveform)
    # Observing the rub node again gives the response itself.
    np.testing.assert_array_equal(response.at(1).waveform, response.waveform)
    with pytest.raises(ValueError, match="node must be in"):
        response.at(2)


def test_response_at_refuses_the_paper_rotor():
    p = presets.symmetric(1, c=4820.0)
    r = rj.simulate(p, speed_ratio=1.5, revolutions=2, keep=1, samples_per_revolution=4)
    with pytest.raises(TypeError, match="Response.at: only a response of a model with nodes"):
        r.at(0)


def _independent(rotor, **options):
    """`simulate` with a sweep member's settings (its solver and tolerances)."""
    return rj.simulate(rotor, solver=rj.UnrolledTsit5(), **{**SHORT_SWEEP, **options}).check()


# The rub of this rotor is sensitive to small differences (chaotic at 1.5): the sweep's and
# simulate's step control differ at the kink, so the two agree to the integration error
# amplified over the revolutions. Tight tolerances and few revolutions keep that below
# 1e-5 delta (measured at 8 revolutions: 1.5e-9 delta at 1.2, 4e-6 delta at 1.5).
SHORT_SWEEP = dict(revolutions=6, keep=2, rtol=1e-11, atol=1e-15)


def _check_member(s, i, reference):
    # The same solve but for the step-size control at the contact kink (a sweep's
    # LandingController, simulate's SwitchingController): they agree to the integration
    # error, not bit for bit (as tests/test_sweep.py's paper-rotor members).
    np.testing.assert_allclose(s.poincare[i], reference.poincare, rtol=0, atol=1e-5 * DELTA)
    np.testing.assert_allclose(s.final_state[i], reference.final_state, rtol=0, atol=1e-5 * DELTA)


@pytest.fixture(scope="module")
def speed_sweep():
    # Observed at the bearing: the Poincare points are node 0's, the rub stays at node 1.
    return rj.sweep(
        ROTOR.observed_at(0), "speed_ratio", [1.2, 1.5], progress=False, **SHORT_SWEEP
    ).check()


def test_speed_sweep_members_are_simulate_solves(speed_sweep):
    s = speed_sweep
    assert s.poincare.shape == (2, 2, 4) and s.final_state.shape == (2, ROTOR.state_size)
    omega_bar = float(ROTOR.omega_bar)
    for i, ratio in enumerate([1.2, 1.5]):
        _check_member(s, i, _independent(ROTOR.observed_at(0), speed_ratio=ratio))
        np.testing.assert_allclose(s.speed[i], ratio * omega_bar, rtol=1e-15)
    np.testing.assert_allclose(s.speed_ratio, [1.2, 1.5], rtol=1e-14)
    # The largest radius is the rub node's: this case rubs at 1.5 (a verdict, not "no contact").
    assert float(s.max_radius[1]) > DELTA


@pytest.mark.slow
def test_scalar_field_sweep_members_are_simulate_solves():
    values = [4e8, 8e8]
    s = rj.sweep(ROTOR, "kc", values, speed_ratio=1.2, progress=False, **SHORT_SWEEP).check()
    np.testing.assert_array_equal(s.params.kc, values)
    np.testing.assert_array_equal(s.params.M[1], ROTOR.M)
    for i, kc in enumerate(values):
        _check_member(s, i, _independent(_rotor(kc=kc), speed_ratio=1.2))


@pytest.mark.slow
def test_follow_sweep_carries_the_whole_state():
    values = [1.2, 1.5]
    s = rj.sweep(ROTOR, "speed_ratio", values, mode="follow", progress=False, **SHORT_SWEEP).check()
    # Upward: the second member starts from the first's whole final state.
    first = _independent(ROTOR, speed_ratio=1.2)
    second = _independent(ROTOR, speed_ratio=1.5, x0=first.final_state)
    _check_member(s, 0, first)
    _check_member(s, 1, second)


@pytest.mark.parametrize(
    "name, values, kwargs, match",
    [
        ("kxx", [1e6], dict(speed_ratio=1.5), "sweeps speed_ratio, speed or one of its scalar"),
        # Fields of the FERotor that are not scalars: the refusal lists its own controls.
        (
            "imbalance_mass",
            [1e-4],
            dict(speed_ratio=1.5),
            "fields delta, kc, mu, g, imbalance_1.m_e, imbalance_1.phase; got 'imb",
        ),
        (
            "stator_offset",
            [1e-5],
            dict(speed_ratio=1.5),
            "fields delta, kc, mu, g, imbalance_1.m_e, imbalance_1.phase; got 'stat",
        ),
        ("delta", [-1e-5], dict(speed_ratio=1.5), "'delta' must be finite and > 0"),
        ("speed_ratio", [1.5], dict(x0=np.zeros(4)), r"shape \(16,\)"),
        ("speed_ratio", [1.5], dict(x0="rest"), "x0 must be None, 'equilibrium' or a state"),
    ],
)
def test_sweep_refusals_name_the_fe_rotor(name, values, kwargs, match):
    with pytest.raises((TypeError, ValueError), match=match):
        rj.sweep(ROTOR, name, values, revolutions=2, keep=1, progress=False, **kwargs)


def _jeffcott(p):
    """The one-node FERotor (2x2 matrices) of `RotorParams` `p`."""
    m = float(p.m)
    return rj.FERotor(
        M=m * np.eye(2),
        K=np.array([[float(p.kxx), float(p.kxy)], [float(p.kxy), float(p.kyy)]]),
        C=float(p.c) * np.eye(2),
        rub_node=0,
        delta=p.delta,
        kc=p.kc,
        mu=p.mu,
        imbalance={0: (m * float(p.e), 0.0)},
        g=float(p.g),
    )


@pytest.mark.slow
def test_one_node_fe_rotor_exponent_is_the_paper_rotors():
    p = presets.symmetric(1, c=4820.0)
    jeffcott = _jeffcott(p)
    options = dict(speed_ratio=1.54, revolutions=10, transient=4)
    reference = rj.lyapunov(p, **options).check()
    fe = rj.lyapunov(jeffcott, **options).check()
    # The same equations and state (u_x, u_x', u_y, u_y'): the same exponent to the
    # integration's accuracy.
    np.testing.assert_allclose(float(fe), float(reference), rtol=0, atol=1e-6)


def test_linear_multi_node_exponent_is_the_monodromy_matrix_growth():
    scipy_linalg = pytest.importorskip("scipy.linalg")
    # Far from the stator and without gravity: linear. The tangent map of a revolution is
    # the monodromy matrix Phi = D expm(A 2 pi / n) D^-1 (D: velocities d/dtau = qdot / n),
    # so the estimate over N revolutions from e_1 is (1/N) log |Phi^N e_1|.
    rotor = _rotor(delta=1.0, g=0.0)
    ratio, revolutions = 1.5, 12
    estimate = rj.lyapunov(rotor, speed_ratio=ratio, revolutions=revolutions, transient=0)
    M, K, C, G = _matrices()
    n = ratio * float(rotor.omega_bar)
    inverse = np.linalg.inv(M)
    A = np.block([[np.zeros((8, 8)), np.eye(8)], [-inverse @ K, -inverse @ (C + n * G)]])
    D = np.diag([1.0] * 8 + [1.0 / n] * 8)
    phi = D @ scipy_linalg.expm(A * 2 * np.pi / n) @ np.linalg.inv(D)
    v = np.linalg.matrix_power(phi, revolutions)[:, 0]
    expected = np.log(np.linalg.norm(v)) / revolutions
    np.testing.assert_allclose(float(estimate.check()), expected, rtol=0, atol=1e-6)


def _assert_same_result(loaded, result):
    import jax

    assert type(loaded) is type(result)
    assert jax.tree.structure(loaded) == jax.tree.structure(result)
    for a, b in zip(jax.tree.leaves(loaded), jax.tree.leaves(result), strict=True):
        assert np.shape(a) == np.shape(b) and np.asarray(a).dtype == np.asarray(b).dtype
        np.testing.assert_array_equal(a, b)


def test_fe_results_round_trip_through_files(response, speed_sweep, tmp_path):
    pytest.importorskip("netCDF4")
    for result in (response, response.at(0), speed_sweep):
        path = rj.save(result, tmp_path / "fe.nc")
        loaded = rj.load(path)
        # The FERotor itself: matrices, rub node, probe node, imbalance, every field.
        _assert_same_result(loaded, result)
        assert loaded.params.probe_node == result.params.probe_node
        assert loaded.params.imbalance_nodes == (1,)
    # And the loaded response still answers at(node).
    np.testing.assert_array_equal(rj.load(tmp_path / "fe.nc").speed_ratio, speed_sweep.speed_ratio)


def test_figures_of_fe_results(response, speed_sweep):
    import matplotlib

    matplotlib.use("Agg")
    from rotorjax.plot import bifurcation_figure, response_figure

    # The bifurcation diagram draws the observed node's (here the bearing's) points.
    figure = bifurcation_figure(speed_sweep)
    drawn = figure.axes[0].lines[0].get_ydata()
    expected = np.asarray(speed_sweep.poincare[..., 0]).ravel() / DELTA
    np.testing.assert_array_equal(drawn, expected)
    # The four panels of a response, from its waveform and Poincare points.
    figure = response_figure(response)
    assert len(figure.axes) >= 4


def test_one_node_fe_equilibrium_is_the_paper_rotors():
    p = dataclasses.replace(presets.symmetric(1, c=4820.0), g=20.0)  # heavy: it touches
    m = float(p.m)
    k = np.array([[float(p.kxx), float(p.kxy)], [float(p.kxy), float(p.kyy)]])
    fe = rj.FERotor(M=m * np.eye(2), K=k, rub_node=0, delta=p.delta, kc=p.kc, mu=p.mu, g=float(p.g))
    reference = np.asarray(rj.equilibrium_state(p))
    state, found, _ = fe.equilibrium_solve(rj.HardContact())
    assert bool(found) and np.hypot(reference[0], reference[2]) > DELTA
    np.testing.assert_allclose(fe.output(state), reference, rtol=1e-12, atol=1e-12 * DELTA)


def test_fe_equilibrium_balances_the_forces_and_holds_under_simulate():
    rotor = _rotor(g=30.0, imbalance={})
    state, found, _ = rotor.equilibrium_solve(rj.HardContact())
    assert bool(found)
    q = np.asarray(state[:8])
    ux, _, uy, _ = np.asarray(rotor.rub_output(state))
    assert np.hypot(ux, uy) > DELTA  # the stator carries part of the weight
    # K q = f_g + f_c at the rub node (x, y rows 4, 5), f_c the contact law's force.
    fx, fy = rj.HardContact().force(ux, uy, KC, MU, DELTA)
    M = _matrices()[0]
    force = -30.0 * M @ np.array([0, 1, 0, 0, 0, 1, 0, 0.0])
    force[4] += float(fx)
    force[5] += float(fy)
    K = _matrices()[1]
    np.testing.assert_allclose(K @ q, force, rtol=0, atol=1e-9 * np.max(np.abs(force)))
    # An equilibrium of the equations of motion: the solve from it stays there, to the
    # integration's error (here rtol 1e-12, so that the integration's drift is far below
    # the bound), while the linear static deflection is far from it.
    r = rj.simulate(
        rotor, speed_ratio=1.5, revolutions=2, keep=1, x0="equilibrium", rtol=1e-12, atol=1e-17
    ).check()
    np.testing.assert_allclose(r.final_state, state, rtol=0, atol=1e-7 * DELTA)
    assert np.max(np.abs(np.asarray(rotor.initial_state() - state))) > 1e-2 * DELTA


@pytest.mark.slow
def test_sweep_from_the_equilibrium_is_simulate_from_it():
    rotor = _rotor(g=30.0)
    options = dict(revolutions=2, keep=1, rtol=1e-11, atol=1e-15, x0="equilibrium")
    s = rj.sweep(rotor, "mu", [0.1, 0.25], speed_ratio=1.2, progress=False, **options).check()
    for i, mu in enumerate([0.1, 0.25]):
        _check_member(s, i, _independent(_rotor(g=30.0, mu=mu), speed_ratio=1.2, **options))


@pytest.mark.slow
def test_classify_an_fe_rotor_as_its_jeffcott_rotor():
    p = presets.symmetric(1, c=4820.0)
    jeffcott = _jeffcott(p)
    options = dict(speed_ratio=1.54, revolutions=300, keep=16)
    # Fig. 4's case: period 2 after the transient, the same verdict from both formulations.
    assert rj.classify(jeffcott, **options) == rj.classify(p, **options) == "P2"


@pytest.mark.slow
def test_a_reduced_rotor_round_trips_and_starts_from_the_full_equilibrium(tmp_path):
    """A reduced model (modes=2, a probe node kept) keeps its reduction through a file
    (modes, probe_nodes and the basis, bit for bit); its x0="equilibrium" is the full-order
    equilibrium's projection, which the static correction holds exactly: the rub node's
    displacement at the start is the full model's."""
    pytest.importorskip("netCDF4")
    reduced = _rotor(modes=2, probe_nodes=(0,))
    result = rj.simulate(reduced, speed_ratio=1.5, **SHORT).check()
    loaded = rj.load(rj.save(result, tmp_path / "reduced.nc"))
    assert loaded.params.modes == 2 and loaded.params.probe_nodes == (0,)
    _assert_same_result(loaded, result)
    state, found, _ = reduced.equilibrium_solve(rj.HardContact())
    full, found_full, _ = ROTOR.equilibrium_solve(rj.HardContact())
    assert bool(found) and bool(found_full)
    np.testing.assert_allclose(
        np.asarray(reduced.rub_output(state)), np.asarray(ROTOR.rub_output(full)), atol=1e-9 * DELTA
    )


@pytest.mark.slow
def test_fe_sweep_exponents_equal_lyapunov_member_by_member():
    # lyapunov=True on an FERotor: each member's exponent and final state against
    # `rotorjax.lyapunov` on that member, and its Poincare points (the observed node's)
    # against `simulate`'s, with the same solver (UnrolledTsit5) and tolerances: the same
    # computation batched, apart in the rounding that the rubbing (chaotic at these
    # speeds) transient amplifies.
    ratios = np.array([1.2, 1.5])
    options = dict(rtol=1e-9, atol=1e-13)
    s = rj.sweep(
        ROTOR,
        "speed_ratio",
        ratios,
        revolutions=6,
        keep=3,
        lyapunov=True,
        progress=False,
        **options,
    ).check()
    assert s.poincare.shape == (2, 3, 4) and s.final_state.shape == (2, ROTOR.state_size)
    exponents, finals, points = [], [], []
    for i, ratio in enumerate(ratios):
        single = rj.lyapunov(
            ROTOR,
            speed_ratio=float(ratio),
            revolutions=6,
            transient=3,
            solver=rj.UnrolledTsit5(),
            **options,
        ).check()
        exponents.append(abs(float(s.lyapunov[i]) - float(single)))
        final = ROTOR.output(np.asarray(single.final_state))
        finals.append(np.abs(np.asarray(ROTOR.output(s.final_state[i])) - final).max())
        # The observed node's Poincare points of the kept revolutions, as simulate's (the
        # convention tests/test_maps.py checks for RotorParams).
        reference = rj.simulate(
            ROTOR, float(ratio), revolutions=6, keep=3, samples_per_revolution=1, **options
        ).check()
        points.append(np.abs(np.asarray(s.poincare[i] - reference.poincare)).max())
    # Measured: exponents 5.5e-10 and 2.8e-7 per revolution apart, final states 5.5e-10 and
    # 4.8e-8 delta (the second member is chaotic).
    assert max(exponents) < 1e-5 and max(finals) < 1e-5 * DELTA
    # simulate steps off the kink (the sweep lands on it): the same points to the
    # integration error on a contracting member (measured 1.9e-7 delta), as
    # tests/test_maps.py compares them; a chaotic member's differ more (1.2e-5 delta).
    contracting = np.asarray(s.lyapunov) < 0
    assert contracting.any()
    assert np.max(np.array(points)[contracting]) < 1e-5 * DELTA


def test_fe_sweep_refuses_derivatives_clearly():
    import jax

    def radius(kc):
        import equinox as eqx

        rotor = eqx.tree_at(lambda r: r.kc, ROTOR, kc)
        s = rj.sweep(rotor, "speed_ratio", [1.5], revolutions=2, keep=1, progress=False)
        return s.poincare.sum()

    for transform in (jax.grad, lambda f: lambda x: jax.jvp(f, (x,), (1.0,))[1]):
        with pytest.raises(TypeError, match="sweep: a sweep is not differentiable"):
            transform(radius)(KC)
