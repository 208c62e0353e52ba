"""Several probe pairs at once, and the unbalance, in `identify` (issue #35 item 5).

A record of an FE rotor with an XY probe pair at each bearing is a sequence of `Orbit`s, each
at its `node`, on one clock: read from one CSV (`Orbit.from_csv(..., probes={node: ...})`),
checked against the model before any work, and fitted together (the residual holds every
pair's samples). An unbalance is two named parameters of the FE rotor,
`"imbalance_<node>.m_e"` and `"imbalance_<node>.phase"`, that `identify` fits by name.

Checked against: each pair read alone by the one-pair reader; the one-pair problems of the
same model (the two-pair residual and Jacobian are theirs, interleaved); central differences
(the unbalance's derivatives); and, in the slow fits, records of the independent oracle
(`tests/_fe_oracle.py`, physical time, SciPy) whose kc, mu and unbalance the intervals hold.
"""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_fe import _beam_rotor_matrices
from test_fe_periodic import M_E, PHASE, SPEED

import rotorjax as rj

DELTA = 2e-5  # m
# The stator's centre off the rotor's: a partial rub, one contact a revolution (a full
# annular rub's circular orbit shows one force and nothing of the unbalance's split from it).
OFFSET = (0.3 * DELTA, 0.0)
KC, MU = 1e6, 0.1
BEARINGS = (0, 2)  # the three-node beam rotor's bearing nodes; its disc and rub at node 1
NOISE = 0.01  # probe noise, in delta
TOLERANCES = dict(rtol=1e-10, atol=1e-15)
UNBALANCE = ("imbalance_1.m_e", "imbalance_1.phase")


def _rotor(kc=KC, mu=MU, m_e=M_E, phase=PHASE) -> rj.FERotor:
    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)
    return rj.FERotor(
        M,
        K,
        C,
        G,
        rub_node=1,
        delta=DELTA,
        kc=kc,
        mu=mu,
        imbalance={1: (m_e, phase)},
        stator_offset=OFFSET,
    )


def _sine_pair(node, samples=96, speed=SPEED, phase=0.0) -> rj.Orbit:
    """A probe pair of a circular orbit (no solve): three revolutions, 32 samples each."""
    t = np.arange(samples) * (2 * np.pi / speed) / 32
    x = 0.5 * DELTA * np.cos(speed * t + phase)
    y = 0.5 * DELTA * np.sin(speed * t + phase)
    return rj.Orbit(t, x, y, speed, node=node)


def test_a_csv_with_a_probe_pair_at_each_node_reads_one_orbit_a_node(tmp_path):
    """`probes={node: (x, y), node: {column: angle, ...}}`: one `Orbit` a node, in the order
    given, each with its `node`, and each the orbit the one-pair reader gives of its columns."""
    a, b = _sine_pair(0), _sine_pair(2, phase=0.4)
    angle = np.radians(45.0)
    columns = {
        "t": np.asarray(a.t),
        "ax": np.asarray(a.x) * 1e6,
        "ay": np.asarray(a.y) * 1e6,
        # Pair b at 45 and 135 degrees: each probe reads the displacement along its angle.
        "b1": (np.asarray(b.x) * np.cos(angle) + np.asarray(b.y) * np.sin(angle)) * 1e6,
        "b2": (-np.asarray(b.x) * np.sin(angle) + np.asarray(b.y) * np.cos(angle)) * 1e6,
    }
    path = tmp_path / "bearings.csv"
    table = np.stack(list(columns.values()), axis=1)
    header = "# two bearings\n" + ",".join(columns)
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.17g")
    probes = {0: ("ax", "ay"), 2: {"b1": 45, "b2": 135}}
    pairs = rj.Orbit.from_csv(path, probes=probes, units="um", speed=SPEED)
    assert isinstance(pairs, tuple) and [p.node for p in pairs] == [0, 2]
    alone = [
        rj.Orbit.from_csv(path, probes={"ax": 0, "ay": 90}, units="um", speed=SPEED),
        rj.Orbit.from_csv(path, probes={"b1": 45, "b2": 135}, units="um", speed=SPEED),
    ]
    for pair, single, truth in zip(pairs, alone, (a, b), strict=True):
        assert single.node is None
        np.testing.assert_array_equal(np.asarray(pair.x), np.asarray(single.x))
        np.testing.assert_array_equal(np.asarray(pair.y), np.asarray(single.y))
        np.testing.assert_allclose(np.asarray(pair.x), np.asarray(truth.x), atol=1e-12 * DELTA)
        np.testing.assert_allclose(np.asarray(pair.y), np.asarray(truth.y), atol=1e-12 * DELTA)
    from_arrays = rj.Orbit.from_arrays(columns, probes=probes, units="um", speed=SPEED)
    for pair, other in zip(pairs, from_arrays, strict=True):
        assert pair.node == other.node
        np.testing.assert_array_equal(np.asarray(pair.x), np.asarray(other.x))


@pytest.mark.parametrize(
    "probes, match",
    [
        ({0: ("ax",)}, r"probes\[0\] must be \(x_column, y_column\)"),
        ({-1: ("ax", "ay")}, r"probes' keys are column names .* or nodes .* got -1"),
        ({0: ("ax", "zz")}, "data has no column 'zz'"),
    ],
)
def test_a_bad_probe_pair_mapping_is_refused(probes, match):
    a = _sine_pair(0)
    columns = {"t": np.asarray(a.t), "ax": np.asarray(a.x), "ay": np.asarray(a.y)}
    with pytest.raises(ValueError, match=match):
        rj.Orbit.from_arrays(columns, probes=probes, speed=SPEED)


def test_an_orbit_node_must_be_a_whole_number():
    a = _sine_pair(0)
    with pytest.raises(ValueError, match=r"Orbit: node must be None or an integer >= 0, got -2"):
        rj.Orbit(a.t, a.x, a.y, SPEED, node=-2)


@pytest.mark.parametrize(
    "record, kwargs, match",
    [
        (
            lambda: [_sine_pair(0), _sine_pair(7)],
            {},
            r"orbit\[1\]\.node must be in \[0, 2\].* got 7",
        ),
        (lambda: [_sine_pair(0), _sine_pair(0)], {}, r"orbit\[0\] and orbit\[1\] .* at node 0"),
        (
            lambda: [_sine_pair(0), _sine_pair(2, samples=80)],
            {},
            r"orbit\[1\] has 80 samples, orbit\[0\] 96: .* one clock",
        ),
        (
            lambda: [_sine_pair(0), _sine_pair(2, speed=1.01 * SPEED)],
            {},
            r"orbit\[1\]\.t differs from orbit\[0\]\.t",
        ),
        (
            lambda: [
                _sine_pair(0),
                rj.Orbit(_sine_pair(2).t, _sine_pair(2).x, _sine_pair(2).y, 2 * SPEED, node=2),
            ],
            {},
            r"orbit\[1\]\.speed = .* one speed",
        ),
        (lambda: [_sine_pair(0), _sine_pair(2)], {"node": 1}, r"orbit\[0\]\.node is 0 but node=1"),
        (lambda: [], {}, "at least one probe pair"),
        (lambda: [_sine_pair(0), "x"], {}, r"orbit\[1\] must be a rotorjax.Orbit"),
    ],
)
def test_a_record_of_probe_pairs_is_refused_naming_the_argument(record, kwargs, match):
    """Before any work: a pair at a node the rotor lacks (with the valid range), two pairs at
    one node, pairs on different clocks or speeds, a node given twice and differently."""
    error = TypeError if "must be a rotorjax" in match else ValueError
    with pytest.raises(error, match=match):
        rj.identify(record(), _rotor(), progress=False, **kwargs)


def test_two_probe_pairs_of_a_one_node_rotor_are_refused():
    p = rj.presets.symmetric(1, c=4820.0)
    speed = 1.54 * float(p.omega_bar)
    pairs = [_sine_pair(None, speed=speed), _sine_pair(None, speed=speed)]
    with pytest.raises(
        ValueError, match=r"orbit\[0\] and orbit\[1\] are both probe pairs at its one node"
    ):
        rj.identify(pairs, p, progress=False)
    with pytest.raises(ValueError, match=r"orbit\.node must be in \[0, 0\]"):
        rj.identify(_sine_pair(1, speed=speed), p, progress=False)


@pytest.fixture(scope="module")
def transient_pairs():
    """Three revolutions from rest at both bearings (rotorjax's solve: only the data of a
    residual, which any record would do), one clock."""
    rotor = _rotor()
    response = rj.simulate(rotor, speed=SPEED, revolutions=3, keep=3, samples_per_revolution=32)
    states = np.asarray(response.check().states)
    t = np.asarray(response.t)
    pairs = []
    for node in BEARINGS:
        w = np.asarray(rotor.node_output(states, node))
        pairs.append(rj.Orbit(t, w[:, 0], w[:, 2], SPEED, node=node))
    return pairs


@pytest.mark.slow
def test_two_pairs_shooting_residual_and_jacobian_are_each_pairs(transient_pairs):
    """`multiple_shooting` of a two-pair record: at the same unknowns, its data rows and their
    Jacobian are the one-pair problems' (each pair's at its node), interleaved sample by
    sample (x, y of pair 0, then of pair 1). (Slow: three problems compiled; the fast
    sibling below checks the one-pair list.)"""
    a, b = transient_pairs
    guess = _rotor(kc=1.5 * KC, mu=2 * MU)
    options = dict(window_revolutions=1.0, **TOLERANCES)
    both = rj.multiple_shooting([a, b], guess, **options)
    x = np.asarray(both.x0) + np.random.default_rng(1).normal(0, 1e-3, both.x0.shape)
    contact = rj.SmoothContact(width=0.05)
    r2, j2, ok = (np.asarray(v) for v in both.residual_and_jacobian(x, contact))
    assert ok
    windows, points = both.problem.taus.shape
    n2 = windows * points * 4
    data2 = r2[:n2].reshape(windows, points, 2, 2)
    jac2 = j2[:n2].reshape(windows, points, 2, 2, -1)
    ones = [rj.multiple_shooting(pair, guess, **options) for pair in (a, b)]
    for k, one in enumerate(ones):
        r1, j1, ok1 = (np.asarray(v) for v in one.residual_and_jacobian(x, contact))
        assert ok1 and j1.shape[1] == j2.shape[1]
        n1 = windows * points * 2
        np.testing.assert_allclose(
            data2[:, :, k], r1[:n1].reshape(windows, points, 2), rtol=0, atol=1e-12
        )
        scale = np.max(np.abs(j1[:n1]))
        np.testing.assert_allclose(
            jac2[:, :, k], j1[:n1].reshape(windows, points, 2, -1), rtol=0, atol=1e-10 * scale
        )


def test_one_probe_pair_in_a_list_is_that_pairs_record(transient_pairs):
    """One pair given as a list is the pair itself: the same start, residual and Jacobian,
    exactly."""
    a, _ = transient_pairs
    guess = _rotor(kc=1.5 * KC, mu=2 * MU)
    options = dict(window_revolutions=1.0, **TOLERANCES)
    one = rj.multiple_shooting(a, guess, **options)
    listed = rj.multiple_shooting([a], guess, **options)
    assert np.array_equal(np.asarray(listed.x0), np.asarray(one.x0))
    x = np.asarray(one.x0) + np.random.default_rng(1).normal(0, 1e-3, one.x0.shape)
    contact = rj.SmoothContact(width=0.05)
    for mine, theirs in zip(
        listed.residual_and_jacobian(x, contact),
        one.residual_and_jacobian(x, contact),
        strict=True,
    ):
        assert np.array_equal(np.asarray(mine), np.asarray(theirs))


def test_the_unbalance_is_two_named_parameters():
    rotor = _rotor()
    parameters = rotor.parameters
    assert parameters[UNBALANCE[0]].log and parameters[UNBALANCE[0]].range == ">= 0"
    assert not parameters[UNBALANCE[1]].log and parameters[UNBALANCE[1]].range == "any real"
    assert float(rotor.parameter(UNBALANCE[0])) == M_E
    assert float(rotor.parameter(UNBALANCE[1])) == PHASE
    moved = rotor.with_parameters({UNBALANCE[0]: 3e-4, UNBALANCE[1]: -0.2, "kc": 2e6})
    assert np.array_equal(np.asarray(moved.imbalance_mass), [3e-4])
    assert np.array_equal(np.asarray(moved.imbalance_phase), [-0.2])
    assert float(moved.parameter("kc")) == 2e6
    with pytest.raises(ValueError, match=r"'imbalance_1.m_e' must be finite and >= 0 kg m"):
        rotor.with_parameters({UNBALANCE[0]: -1e-4})
    with pytest.raises(ValueError, match=r"'imbalance_2.m_e' is not a parameter"):
        rotor.with_parameters({"imbalance_2.m_e": 1e-4})


def test_unbalance_derivatives_forward_and_reverse():
    """The bearing's $(u_x, u_x', u_y, u_y')$ after two revolutions from rest (rubbing), in
    the unbalance's m_e and phase set through `with_parameters`: `jax.jvp` (forward mode,
    `diffrax.ForwardMode`) and `jax.jacrev` (reverse mode, one `jax.grad` a component) of the
    state against central differences."""
    rotor = _rotor()
    adjoint = diffrax.RecursiveCheckpointAdjoint()

    def end(values, adjoint=adjoint):
        model = rotor.with_parameters({UNBALANCE[0]: values[0], UNBALANCE[1]: values[1]})
        response = rj.simulate(
            model.observed_at(0),
            speed=SPEED,
            revolutions=2,
            keep=1,
            samples_per_revolution=4,
            adjoint=adjoint,
            **TOLERANCES,
        )
        return model.node_output(response.final_state, 0) / DELTA

    values = jnp.array([M_E, PHASE])
    reverse = np.asarray(jax.jacrev(end)(values))
    for k, step in enumerate((1e-4 * M_E, 1e-4)):
        e = jnp.zeros(2).at[k].set(step)
        fd = np.asarray(end(values + e) - end(values - e)) / (2 * step)
        scale = float(np.max(np.abs(fd)))
        assert scale > 0
        _, forward = jax.jvp(lambda v: end(v, diffrax.ForwardMode()), (values,), (e / step,))
        np.testing.assert_allclose(np.asarray(forward), fd, rtol=0, atol=1e-5 * scale)
        np.testing.assert_allclose(reverse[:, k], fd, rtol=0, atol=1e-5 * scale)


# --- fits on the independent oracle's records (slow: each fit is minutes) ---

SETTLE, KEEP = 30, 4  # revolutions from rest to the settled partial rub; revolutions kept


def _oracle_rotor():
    """The independent oracle's (`tests/_fe_oracle.py`) rotor of `_rotor()`'s truth: the
    three-node beam rotor, its rub at the disc with the offset stator, the unbalance."""
    import _fe_oracle

    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)
    return _fe_oracle.Rotor(
        M,
        K,
        C,
        G,
        rub_node=1,
        delta=DELTA,
        kc=KC,
        mu=MU,
        imbalance={1: (M_E, PHASE)},
        g=0.0,
        speed=SPEED,
        offset=OFFSET,
    )


@pytest.fixture(scope="module")
def oracle_pairs():
    """The oracle's (`tests/_fe_oracle.py`) settled partial rub at both bearings, 32 samples a
    revolution over the last `KEEP` of `SETTLE` revolutions, keyphasor-aligned (its unbalance
    force m_e n^2 (cos(n t + phase), sin(n t + phase)), t = 0 a pulse): exact and with noise
    of `NOISE` delta, by noise."""
    import _fe_oracle

    oracle = _oracle_rotor()
    times = 2 * np.pi / SPEED * ((SETTLE - KEEP) + np.arange(KEEP * 32) / 32)
    states, _ = _fe_oracle.integrate(oracle, _fe_oracle.static_state(oracle), times, rtol=1e-10)
    rng = np.random.default_rng(0)
    records = {}
    for noise in (0.0, NOISE):
        pairs = []
        for node in BEARINGS:
            c = _fe_oracle.node_columns(oracle, states, node)
            x, y = (c[:, k] + noise * DELTA * rng.standard_normal(times.size) for k in (0, 2))
            pairs.append(rj.Orbit(times, x, y, SPEED, node=node))
        records[noise] = pairs
    return records


PERIODIC = dict(method="periodic", search="guess", polish=1, progress=False, **TOLERANCES)


@pytest.mark.slow
def test_two_probe_pairs_recover_kc_mu_with_an_interval_no_wider(oracle_pairs):
    """From kc 50 % high and mu twice the truth: the one-pair and the two-pair fits of the
    oracle's record each hold kc and mu in their 95 % intervals, and the two pairs' intervals
    are no wider than the one pair's."""
    guess = _rotor(kc=1.5 * KC, mu=2 * MU)
    noisy = oracle_pairs[NOISE]
    one = rj.identify(noisy[0], guess, **PERIODIC)
    two = rj.identify(noisy, guess, **PERIODIC)
    for fit in (one, two):
        assert bool(fit.success), fit.reason
        assert fit.method == "periodic"
    assert np.asarray(two.model).shape == (KEEP * 32, 4)
    for name, value in (("kc", KC), ("mu", MU)):
        for fit in (one, two):
            low, high = fit.interval(name)
            assert low < value < high, (name, low, high)
        width = np.diff(two.interval(name))[0]
        assert width <= np.diff(one.interval(name))[0], name


@pytest.mark.slow
def test_an_unbalance_fit_recovers_the_oracles_magnitude_and_phase(oracle_pairs):
    """kc, mu and the disc's unbalance (m_e 30 % high, its phase 0.2 rad off) fitted together
    to the two-pair oracle record: the exact record gives all four back to 1e-4 (the oracle's
    and rotorjax's integrations agree), and the 95 % intervals of the noisy one hold them."""
    guess = _rotor(kc=1.5 * KC, mu=2 * MU, m_e=1.3 * M_E, phase=PHASE - 0.2)
    truth = (("kc", KC), ("mu", MU), (UNBALANCE[0], M_E), (UNBALANCE[1], PHASE))
    exact, noisy = (
        rj.identify(oracle_pairs[noise], guess, ("kc", "mu", *UNBALANCE), **PERIODIC)
        for noise in (0.0, NOISE)
    )
    for fit in (exact, noisy):
        assert bool(fit.success), fit.reason
    for name, value in truth:
        assert float(exact.params.parameter(name)) == pytest.approx(value, rel=1e-4), name
        low, high = noisy.interval(name)
        assert low < value < high, (name, low, high)


@pytest.mark.slow
def test_a_two_pair_transient_is_shot_back():
    """The oracle's first three revolutions from rest at both bearings (a transient: `"auto"`
    shoots), exact: from kc 50 % high and mu twice the truth, multiple shooting of both pairs
    together gives back kc and mu, its model holding both pairs' columns."""
    import _fe_oracle

    oracle = _oracle_rotor()
    times = 2 * np.pi / SPEED * np.arange(3 * 32 + 1) / 32
    states, _ = _fe_oracle.integrate(oracle, _fe_oracle.static_state(oracle), times, rtol=1e-10)
    pairs = []
    for node in BEARINGS:
        c = _fe_oracle.node_columns(oracle, states, node)
        pairs.append(rj.Orbit(times, c[:, 0], c[:, 2], SPEED, node=node))
    guess = _rotor(kc=1.5 * KC, mu=2 * MU)
    options = dict(window_revolutions=1.0, anneal=(), search="guess", progress=False)
    fit = rj.identify(pairs, guess, **options, **TOLERANCES)
    assert bool(fit.success), fit.reason
    assert fit.method == "shooting"
    assert np.asarray(fit.model).shape == (times.size, 4)
    assert float(fit.params.kc) == pytest.approx(KC, rel=1e-4)
    assert float(fit.params.mu) == pytest.approx(MU, rel=1e-4)


def test_an_orbits_node_survives_a_file(tmp_path):
    for node in (2, None):
        pair = _sine_pair(node)
        rj.save(pair, tmp_path / "pair.nc")
        back = rj.load(tmp_path / "pair.nc")
        assert back.node == node
        assert np.array_equal(np.asarray(back.x), np.asarray(pair.x))
