"""Force elements on an FE rotor: two rubs at two seals of one rotor against the independent
integrator `tests/_fe_oracle.py` (NumPy/SciPy, physical time, every contact onset and exit
of either rub located by events), at full order and reduced; the elements' names in
parameters, sweeps and files; the one-rub shorthand as one `Rub`."""

import _fe_oracle as oracle
import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_fe import _beam_rotor_matrices

import rotorjax as rj

NODES, DISK_NODE, SEAL_NODE = 5, 1, 3
DELTAS = {DISK_NODE: 2e-5, SEAL_NODE: 1.5e-5}  # m
KC, MU = 2e7, 0.15
IMBALANCE = {DISK_NODE: (1e-4, 0.3), SEAL_NODE: (1e-4, 2.0)}
REVOLUTIONS, SAMPLES = 4, 16


def _matrices():
    """The five-node beam rotor of `test_fe`, stiffer in x at the bearings (test_fe_reduce):
    an elliptic orbit, so that contact comes and goes at both seals."""
    M, K, C, G = _beam_rotor_matrices(NODES, DISK_NODE)
    for node in (0, NODES - 1):
        K[4 * node, 4 * node] += 4e6
    return M, K, C, G


def _rubs():
    return (
        rj.Rub(DISK_NODE, DELTAS[DISK_NODE], KC, MU, name="seal_1"),
        rj.Rub(SEAL_NODE, DELTAS[SEAL_NODE], 1.5 * KC, 0.1, name="seal_2"),
    )


def _rotor(**options):
    return rj.FERotor(*_matrices(), elements=_rubs(), imbalance=IMBALANCE, **options)


def _speed():
    return 1.0 * float(_rotor().omega_bar)


@pytest.fixture(scope="module")
def reference():
    """The oracle's states at `simulate`'s sample times, and its crossings."""
    rubs = [
        dict(node=e.node, delta=float(e.delta), kc=float(e.kc), mu=float(e.mu)) for e in _rubs()
    ]
    rotor = oracle.Rotor(*_matrices(), imbalance=IMBALANCE, g=0.0, speed=_speed(), rubs=rubs)
    tau = oracle.tau_samples(REVOLUTIONS, REVOLUTIONS, SAMPLES)
    states, crossings = oracle.integrate(rotor, oracle.static_state(rotor), tau / _speed())
    return rotor, states, crossings


def _simulate(model):
    return rj.simulate(
        model,
        speed=_speed(),
        revolutions=REVOLUTIONS,
        keep=REVOLUTIONS,
        samples_per_revolution=SAMPLES,
        rtol=1e-10,
        atol=1e-15,
        max_steps=20000,
    ).check()


@pytest.mark.parametrize("modes", [None, 4 * NODES], ids=["full order", "all modes"])
def test_two_rubs_match_the_independent_integrator(reference, modes):
    rotor, states, crossings = reference
    # Both rubs touch: each seal's radius exceeds its clearance at some samples.
    for node, delta in DELTAS.items():
        columns = oracle.node_columns(rotor, states, node)
        assert np.max(np.hypot(columns[:, 0], columns[:, 2])) > delta
    assert len(crossings) >= 4
    model = _rotor(modes=modes)
    # One solve, read at each seal (`node_output`; the observed node is static, so
    # `observed_at` would compile a solve per seal).
    response = _simulate(model)
    for node, delta in DELTAS.items():
        expected = oracle.node_columns(rotor, states, node)
        got = np.asarray(model.node_output(response.states, node))
        error = np.max(np.abs(got - expected))
        assert error < 1e-6 * delta, (node, error / delta)


def test_the_reduced_basis_keeps_a_static_correction_at_every_rub_node():
    """A unit load at either seal's x or y deflects the rotor (K q = e_j) within the span of
    the reduced basis, to rounding: the static correction holds every element's node."""
    M, K, _, _ = _matrices()
    T = np.asarray(_rotor(modes=4).basis)
    for node in DELTAS:
        for direction in (0, 1):
            load = np.zeros(M.shape[0])
            load[4 * node + direction] = 1.0
            q = np.linalg.solve(K, load)
            fitted = T @ np.linalg.lstsq(T, q, rcond=None)[0]
            assert np.max(np.abs(fitted - q)) < 1e-10 * np.max(np.abs(q))


def test_elements_name_their_parameters():
    rotor = _rotor()
    names = tuple(rotor.parameters)
    assert names == (
        "seal_1.kc",
        "seal_1.mu",
        "seal_1.delta",
        "seal_2.kc",
        "seal_2.mu",
        "seal_2.delta",
        "g",
        # The unbalance's, after the elements' and gravity (`FERotor.parameters`).
        *(f"imbalance_{node}.{name}" for node in sorted(IMBALANCE) for name in ("m_e", "phase")),
    )
    assert rotor.controls == ("speed_ratio", "speed") + names
    assert float(rotor.parameter("seal_2.kc")) == 1.5 * KC
    assert rotor.parameters["seal_1.delta"].strict and rotor.parameters["seal_1.kc"].fit
    changed = rotor.with_parameters({"seal_2.kc": 1e6})
    assert float(changed.parameter("seal_2.kc")) == 1e6
    assert float(changed.parameter("seal_1.kc")) == KC
    with pytest.raises(ValueError, match="'seal_2.kc' must be finite and >= 0"):
        rotor.with_parameters({"seal_2.kc": -1.0})
    with pytest.raises(ValueError, match="'kc' is not a parameter"):
        rotor.parameter("kc")
    # The one-rub values are the one element's; with two, asked by name.
    with pytest.raises(AttributeError, match=r"2 elements .*parameter\('seal_1.kc'\)"):
        rotor.kc
    assert rotor.rub_node == DISK_NODE and float(rotor.delta) == DELTAS[DISK_NODE]


def test_the_shorthand_is_one_rub():
    M, K, C, G = _matrices()
    shorthand = rj.FERotor(M, K, C, G, rub_node=1, delta=2e-5, kc=KC, mu=MU, imbalance=IMBALANCE)
    explicit = rj.FERotor(M, K, C, G, elements=(rj.Rub(1, 2e-5, KC, MU),), imbalance=IMBALANCE)
    assert shorthand.elements[0].name == "rub_1"
    unbalance = tuple(
        f"imbalance_{node}.{name}" for node in sorted(IMBALANCE) for name in ("m_e", "phase")
    )
    assert tuple(shorthand.parameters) == ("kc", "mu", "delta", "g", *unbalance)
    assert jax.tree.structure(shorthand) == jax.tree.structure(explicit)
    same = jax.tree.map(lambda a, b: bool(jnp.all(a == b)), shorthand, explicit)
    assert all(jax.tree.leaves(same))


def test_bad_elements_are_refused_naming_them():
    M, K, C, G = _matrices()
    with pytest.raises(ValueError, match="seal is repeated"):
        rj.FERotor(M, K, elements=(rj.Rub(1, 1e-5, 1, 0, name="seal"),) * 2)
    with pytest.raises(ValueError, match="rub_1 is repeated"):
        rj.FERotor(M, K, elements=(rj.Rub(1, 1e-5, 1, 0), rj.Rub(1, 2e-5, 1, 0)))
    with pytest.raises(ValueError, match=r"acts at node 7; the node must be in \[0, 4\]"):
        rj.FERotor(M, K, elements=(rj.Rub(7, 1e-5, 1, 0),))
    with pytest.raises(ValueError, match="either elements or the one-rub shorthand"):
        rj.FERotor(M, K, elements=_rubs(), kc=1.0)
    with pytest.raises(ValueError, match="delta must be finite and > 0"):
        rj.Rub(1, 0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="name must be an identifier"):
        rj.Rub(1, 1e-5, 1.0, 0.0, name="seal 1")


def test_the_switching_function_of_two_rubs_is_zero_where_either_crosses():
    """g = (g_1/delta_1)(g_2/delta_2) of the hard laws' g_i = r_i - delta_i: its sign is the
    product of the rubs' sides, and its rate is d/dtau of g along the field (a `jax.jvp`
    of g through the whole state, against the field's product rule)."""
    model = _rotor()
    field = model.vector_field(rj.HardContact(), _speed())
    key = jax.random.PRNGKey(0)
    for k in range(6):
        z = 3e-5 * jax.random.normal(jax.random.fold_in(key, k), (model.state_size,))
        g, dg = field.switching(z)
        sides = [
            float(jnp.hypot(*model.node_output(z, node)[::2]) - delta)
            for node, delta in DELTAS.items()
        ]
        assert np.sign(float(g)) == np.sign(sides[0] * sides[1])
        np.testing.assert_allclose(
            float(g), sides[0] * sides[1] / (DELTAS[DISK_NODE] * DELTAS[SEAL_NODE]), rtol=1e-12
        )
        _, rate = jax.jvp(lambda z: field.switching(z)[0], (z,), (field(0.0, z),))
        np.testing.assert_allclose(float(dg), float(rate), rtol=1e-10)


def test_a_sweep_over_one_elements_parameter_is_each_members_simulate():
    rotor = _rotor()
    values = [1e7, 4e7]
    # Both at tight tolerances: the sweep steps otherwise (landing controller, sincos).
    options = dict(speed=_speed(), revolutions=2, keep=1, rtol=1e-11, atol=1e-16)
    swept = rj.sweep(rotor, "seal_1.kc", values, **options)
    for k, value in enumerate(values):
        alone = rj.simulate(rotor.with_parameters({"seal_1.kc": value}), **options).check()
        np.testing.assert_allclose(
            np.asarray(swept.poincare[k]), np.asarray(alone.poincare), rtol=0, atol=1e-6 * 2e-5
        )


def test_a_rotor_with_elements_round_trips_through_a_file(tmp_path):
    elements = (
        rj.Rub(DISK_NODE, DELTAS[DISK_NODE], KC, MU, name="seal_1", stator_offset=(1e-6, -2e-6)),
        rj.Rub(
            SEAL_NODE,
            DELTAS[SEAL_NODE],
            KC,
            0.1,
            contact=rj.SmoothContact(0.01),
            stator=rj.Stator(2.0, 1e7, 2e7, cx=5.0),
            name="seal_2",
        ),
    )
    rotor = rj.FERotor(*_matrices(), elements=elements, imbalance=IMBALANCE, modes=6)
    response = rj.simulate(rotor, speed=_speed(), revolutions=1, keep=1, samples_per_revolution=8)
    path = rj.save(response, tmp_path / "two_rubs.nc")
    loaded = rj.load(path)
    assert [e.name for e in loaded.params.elements] == ["seal_1", "seal_2"]
    assert loaded.params.elements[1].contact == elements[1].contact
    assert loaded.params.elements[0].contact is None
    assert jax.tree.structure(loaded.params) == jax.tree.structure(rotor)
    for a, b in zip(jax.tree.leaves(loaded.params), jax.tree.leaves(rotor)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    np.testing.assert_array_equal(np.asarray(loaded.states), np.asarray(response.states))


def test_the_equilibrium_with_two_rubs_balances_every_force():
    """x0="equilibrium" with both seals pressed by gravity: K q = f_g + sum of the hard law's
    forces at both nodes (written out here in NumPy), each rub penetrating."""
    M, K, C, G = _matrices()
    g = 9.81
    sag = np.linalg.solve(K, -g * M @ np.tile([0.0, 1.0, 0.0, 0.0], NODES))
    # Each stator centred so that the sag alone would press 0.3 clearances into it.
    elements = tuple(
        rj.Rub(
            node,
            delta,
            KC,
            MU,
            stator_offset=(sag[4 * node], sag[4 * node + 1] + 1.3 * delta),
            name=f"seal_{k}",
        )
        for k, (node, delta) in enumerate(DELTAS.items())
    )
    rotor = rj.FERotor(M, K, C, G, elements=elements, g=g)
    state, ok, _ = rotor.equilibrium_solve(rj.HardContact())
    assert bool(ok)
    q = np.asarray(state[: M.shape[0]])
    force = -g * M @ np.tile([0.0, 1.0, 0.0, 0.0], NODES)
    for element in elements:
        x = 4 * element.node
        u = q[x : x + 2] - np.asarray(element.stator_offset)
        r, delta = np.hypot(*u), float(element.delta)
        assert r > delta  # in contact (the stiff seal holds it near the clearance)
        normal = KC * (r - delta) / r
        force[x] += normal * (MU * u[1] - u[0])
        force[x + 1] += normal * (-u[1] - MU * u[0])
    np.testing.assert_allclose(K @ q, force, rtol=0, atol=1e-9 * np.max(np.abs(force)))


def test_a_rub_with_its_own_law_keeps_it_and_one_without_takes_the_analysis_law():
    M, K, C, G = _matrices()
    law = rj.SmoothContact(0.01)
    own = rj.FERotor(
        M, K, C, G, elements=(rj.Rub(DISK_NODE, 8e-6, KC, MU, contact=law),), imbalance=IMBALANCE
    )
    shorthand = rj.FERotor(
        M, K, C, G, rub_node=DISK_NODE, delta=8e-6, kc=KC, mu=MU, imbalance=IMBALANCE
    )
    options = dict(speed=_speed(), revolutions=2, keep=1)
    kept = rj.simulate(own, contact=rj.HardContact(), **options)
    given = rj.simulate(shorthand, contact=law, **options)
    hard = rj.simulate(shorthand, contact=rj.HardContact(), **options)
    assert float(np.max(np.hypot(kept.waveform[:, 0], kept.waveform[:, 2]))) > 8e-6  # touches
    np.testing.assert_array_equal(np.asarray(kept.poincare), np.asarray(given.poincare))
    assert np.max(np.abs(np.asarray(hard.poincare) - np.asarray(given.poincare))) > 0


def _stepped_seal(kc, mu):
    """The three-node beam rotor of test_fe_periodic with two seals at its disc (node 1),
    observed at the bearing node 0: `seal_1` (kc, mu) and a wider `seal_2`, both touched."""
    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)
    elements = (
        rj.Rub(1, 2e-5, kc, mu, name="seal_1"),
        rj.Rub(1, 2.1e-5, 5e5, 0.05, name="seal_2"),
    )
    return rj.FERotor(M, K, C, G, elements=elements, imbalance={1: (2e-4, 0.7)}, probe_node=0)


def test_identify_takes_an_elements_parameters_by_name():
    rotor = _stepped_seal(1e6, 0.1)
    t = np.linspace(0.0, 4 * 2 * np.pi / 250.0, 128, endpoint=False)
    orbit = rj.Orbit(t, 1e-6 * np.cos(250.0 * t), 1e-6 * np.sin(250.0 * t), 250.0)
    with pytest.raises(ValueError, match="seal_3.kc"):
        rj.identify(orbit, rotor, fit=("seal_1.kc", "seal_3.kc"), node=0, progress=False)
    with pytest.raises(ValueError, match="'kc'"):
        rj.identify(orbit, rotor, fit=("kc",), node=0, progress=False)


SEAL_RECORD_SPEED = 250.0  # rad/s


def seal_record() -> rj.Orbit:
    """The bearing probe's (node 0) record of `_stepped_seal(1e6, 0.1)`'s settled response
    at `SEAL_RECORD_SPEED`: the last 4 of 80 revolutions, 32 samples a revolution, noise-free
    (also the record of tests/test_cli_rubs.py's identify)."""
    response = rj.simulate(
        _stepped_seal(1e6, 0.1).observed_at(0),
        speed=SEAL_RECORD_SPEED,
        revolutions=80,
        keep=4,
        samples_per_revolution=32,
        rtol=1e-11,
        atol=1e-16,
    ).check()
    w = np.asarray(response.waveform)
    return rj.Orbit(np.asarray(response.t), w[:, 0], w[:, 2], SEAL_RECORD_SPEED)


@pytest.mark.slow
def test_one_seals_kc_and_mu_are_fitted_back_beside_the_other():
    """A record at the bearing probe of the settled response, fitted from kc 50 % high and
    mu twice the truth (periodic method): seal_1's kc and mu come back, seal_2 kept."""
    speed = SEAL_RECORD_SPEED
    orbit = seal_record()
    at_disc = rj.simulate(
        _stepped_seal(1e6, 0.1).observed_at(1), speed=speed, revolutions=80, keep=4
    ).check()
    assert np.max(np.hypot(at_disc.waveform[:, 0], at_disc.waveform[:, 2])) > 2.1e-5  # both
    fit = rj.identify(
        orbit,
        _stepped_seal(1.5e6, 0.2),
        fit=("seal_1.kc", "seal_1.mu"),
        node=0,
        search="guess",
        progress=False,
        rtol=1e-10,
        atol=1e-15,
    )
    assert bool(fit.success), fit.reason
    assert float(fit.params.parameter("seal_1.kc")) == pytest.approx(1e6, rel=1e-6)
    assert float(fit.params.parameter("seal_1.mu")) == pytest.approx(0.1, rel=1e-6)
    assert float(fit.params.parameter("seal_2.kc")) == 5e5


def _one_and_two_seals():
    """The three-node beam rotor with `seal_1` at its disc (node 1), alone (its parameters
    named by the one-rub shorthand, "kc") and beside a `seal_2` at node 2 whose clearance
    (1 m) the rotor never reaches ("seal_1.kc")."""
    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)
    seal_1 = rj.Rub(1, 2e-5, 1e6, 0.1, name="seal_1")
    seal_2 = rj.Rub(2, 1.0, 5e5, 0.05, name="seal_2")
    options = dict(imbalance={1: (2e-4, 0.7)}, probe_node=0)
    return (
        rj.FERotor(M, K, C, G, elements=(seal_1,), **options),
        rj.FERotor(M, K, C, G, elements=(seal_1, seal_2), **options),
    )


def _run(**options):
    from rotorjax._identify._run import Run

    settings = dict(contact=rj.SmoothContact(width=0.002), bounds={}, starts=8, polish=1)
    settings |= dict(search="global", phase0=0.0, offset0=np.zeros(2), rtol=1e-9, atol=1e-13)
    settings |= dict(solver=None, max_steps=None, max_iterations=10, ftol=1e-8, anneal=())
    settings |= dict(window_revolutions=0.5, join_weight=10.0, optimizer=None, reseeds=0)
    return Run(**(settings | options))


def test_an_elements_contact_parameters_get_the_one_rubs_search_by_their_role():
    """`fit=("seal_1.kc", "seal_1.mu")` on the two-seal rotor starts the search from the
    same candidates as `("kc", "mu")` on the one-seal rotor (its default bounds, its
    widened search, a bound given by name): the treatment comes from the parameters' roles,
    not their names. The box itself is the documented one: kc within `KC_FACTOR` of the
    guess, mu within `MU_BOUNDS`, kc over `WIDE_DECADES` decades either way when widened."""
    from rotorjax._identify import _starts

    one, two = _one_and_two_seals()
    t = np.linspace(0.0, 4 * 2 * np.pi / 250.0, 128, endpoint=False)
    orbit = rj.Orbit(t, 1e-6 * np.cos(250.0 * t), 1e-6 * np.sin(250.0 * t), 250.0)
    short, named = ("kc", "mu"), ("seal_1.kc", "seal_1.mu")
    for wide in (False, True):
        ours = _starts.steady_candidates(named, two, orbit, _run(), wide)
        theirs = _starts.steady_candidates(short, one, orbit, _run(), wide)
        np.testing.assert_array_equal(ours, theirs)
        decades = _starts.WIDE_DECADES * np.log(10) if wide else np.log(_starts.KC_FACTOR)
        low, high = np.log(np.array(_starts.MU_BOUNDS) / 0.1)
        assert np.all((ours[:, 0] >= -decades) & (ours[:, 0] <= decades))
        assert np.all((ours[:, 1] >= low) & (ours[:, 1] <= high))
        # The Halton points fill the box: some beyond the narrower default of other fields.
        assert np.max(np.abs(ours[:, 0])) > np.log(_starts.LOG_FACTOR)
        assert np.min(ours[:, 1]) < -np.log(_starts.LOG_FACTOR)
    given = _starts.steady_candidates(
        named, two, orbit, _run(bounds={"seal_1.kc": (5e5, 2e6)}), True
    )
    np.testing.assert_array_equal(
        given, _starts.steady_candidates(short, one, orbit, _run(bounds={"kc": (5e5, 2e6)}), True)
    )
    assert np.all((given[:, 0] >= np.log(0.5) - 1e-15) & (given[:, 0] <= np.log(2) + 1e-15))


def test_an_elements_contact_parameters_act_only_in_contact_and_change_units_with_the_law():
    """The free-flight test's question (`contact_only`: may the search end before the
    widened one?) has the one-rub answer for the element's names; `compare_contact_laws`'
    fallback start carries every rub's kc to a Hertzian law's units, $k_c (0.1\\delta)^{1-e}$,
    as it carries the one rub's."""
    from rotorjax._identify import _compare
    from rotorjax._identify._unknowns import contact_only

    one, two = _one_and_two_seals()
    assert contact_only(("kc", "mu"), one) and contact_only(("seal_1.kc", "seal_1.mu"), two)
    assert contact_only(("seal_2.kc",), two)
    assert not contact_only(("kc", "delta"), one)
    assert not contact_only(("seal_1.kc", "seal_1.delta"), two)
    law = rj.HertzContact()
    ours, theirs = _compare._start(two, law), _compare._start(one, law)
    assert float(ours.parameter("seal_1.kc")) == float(theirs.parameter("kc"))
    factor = (_compare.MATCH_PENETRATION * 2e-5) ** (1.0 - float(law.exponent))
    assert float(ours.parameter("seal_2.kc")) == pytest.approx(5e5 * factor, rel=1e-15)
    assert float(ours.parameter("seal_1.mu")) == 0.1


def test_a_start_beyond_any_elements_own_bound_has_diverged():
    """The divergence check watches every element's node against its own bound,
    $\\max(100\\,\\delta_i, 10\\,|u_{s,i}|)$: a start with seal_2's node at 1.2 times its bound
    (within seal_1's bound, the largest, and with seal_1's node at rest) has diverged, in
    the event the solve stops at and in `simulate`'s start check; at 0.8 times it has not."""
    from rotorjax._integrate._diffeqsolve import model_divergence_event

    rotor = _rotor()
    start = np.asarray(rotor.initial_state())
    bounds = np.asarray(rotor.divergence_bounds())
    for k, node in enumerate((DISK_NODE, SEAL_NODE)):
        static = rotor.node_output(start, node)
        assert bounds[k] == max(100 * DELTAS[node], 10 * float(np.hypot(static[0], static[2])))
    assert float(rotor.divergence_bound()) == bounds.max() > 1.2 * bounds[1]
    event = model_divergence_event(rotor)
    starts = {}
    for factor, beyond in ((1.2, True), (0.8, False)):
        x0 = start.copy()
        x0[rotor.dofs_per_node * SEAL_NODE] += factor * bounds[1]
        moved = rotor.node_output(x0, SEAL_NODE)
        assert np.hypot(moved[0], moved[2]) == pytest.approx(factor * bounds[1], rel=1e-3)
        np.testing.assert_array_equal(
            rotor.node_output(x0, DISK_NODE), rotor.node_output(start, DISK_NODE)
        )
        assert bool(rotor.beyond_bounds(x0)) is beyond
        assert bool(event.cond_fn(0.0, jnp.asarray(x0), None)) is beyond
        starts[beyond] = x0
    with pytest.warns(RuntimeWarning, match="diverged"):
        response = rj.simulate(rotor, speed=_speed(), x0=starts[True], revolutions=1, keep=1)
    assert not bool(response.success)
    values = ", ".join(f"{b:.4g}" for b in bounds)
    assert response.reason.endswith(f"here the bounds at the elements' nodes are {values} m")


def test_two_rubs_watch_their_switching_function_only_where_a_law_has_a_kink():
    """The step controller wraps the PID controller for the two rubs' hard law and leaves
    it alone for a smooth one (their product switching function is then None)."""
    from rotorjax._integrate._controller import switching_controller

    rotor = _rotor()
    pid = diffrax.PIDController(rtol=1e-9, atol=1e-13)
    x0 = rotor.initial_state()
    hard = switching_controller(pid, rotor.vector_field(rj.HardContact(), _speed()), x0)
    smooth = switching_controller(pid, rotor.vector_field(rj.SmoothContact(0.01), _speed()), x0)
    assert hard is not pid and smooth is pid


def test_the_observed_radius_says_where_the_rotor_touches_only_with_every_rub_there():
    """`observes_rub` (what the free-flight test and the contact shading ask): the two
    seals at nodes 1 and 3 watched at node 1 do not (seal_2 touches where node 1's radius
    says nothing); two seals at one node do when the primary one is the tighter, not when
    the other is; one rub does."""
    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)

    def rotor(*elements):
        return rj.FERotor(M, K, C, G, elements=elements)

    seal_1 = rj.Rub(1, 2e-5, 1e6, 0.1, name="seal_1")
    assert rotor(seal_1).observes_rub
    assert not _rotor().observes_rub
    assert rotor(seal_1, rj.Rub(1, 2.1e-5, 5e5, 0.05, name="seal_2")).observes_rub
    assert not rotor(seal_1, rj.Rub(1, 1.9e-5, 5e5, 0.05, name="seal_2")).observes_rub
    offset = rj.Rub(1, 2.1e-5, 5e5, 0.05, stator_offset=(1e-6, 0.0), name="seal_2")
    assert not rotor(seal_1, offset).observes_rub
    assert not rotor(seal_1, rj.Rub(2, 1.0, 5e5, 0.05, name="seal_2")).observes_rub


@pytest.mark.slow
def test_a_rub_that_never_touches_leaves_the_fit_of_the_other_as_the_one_rubs():
    """The global periodic fit of one noisy bearing-probe record: `("seal_1.kc",
    "seal_1.mu")` on the rotor with an untouched `seal_2` gives the fit `("kc", "mu")` gives
    on the rotor without it (same starts, `test_an_elements_contact_parameters_get_the_one_
    rubs_search_by_their_role`; the untouched rub adds no force), to the solves' accuracy."""
    one, two = _one_and_two_seals()
    speed = 250.0
    response = rj.simulate(
        one.observed_at(0),
        speed=speed,
        revolutions=60,
        keep=4,
        samples_per_revolution=32,
        rtol=1e-11,
        atol=1e-16,
    ).check()
    w = np.asarray(response.waveform)
    rng = np.random.default_rng(3)
    x, y = (w[:, k] + 0.01 * 2e-5 * rng.standard_normal(len(w)) for k in (0, 2))
    orbit = rj.Orbit(np.asarray(response.t), x, y, speed)
    options = dict(node=0, method="periodic", starts=4, polish=1, progress=False)
    options |= dict(rtol=1e-10, atol=1e-15)
    short = rj.identify(
        orbit, one.with_parameters({"kc": 1.5e6, "mu": 0.2}), ("kc", "mu"), **options
    )
    named = rj.identify(
        orbit,
        two.with_parameters({"seal_1.kc": 1.5e6, "seal_1.mu": 0.2}),
        ("seal_1.kc", "seal_1.mu"),
        **options,
    )
    assert bool(short.success) and bool(named.success), (short.reason, named.reason)
    for a, b in (("kc", "seal_1.kc"), ("mu", "seal_1.mu")):
        assert named.value(b) == pytest.approx(short.value(a), rel=1e-9)
        assert float(named.stderr[b]) == pytest.approx(float(short.stderr[a]), rel=1e-9)
    assert float(named.params.parameter("seal_2.kc")) == 5e5
