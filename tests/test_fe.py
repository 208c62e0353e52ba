"""The finite-element rotor (`rotorjax.FERotor`) through `simulate`, against references
that do not use it: the paper's two-DOF rotor (the Jeffcott case), and the closed-form
linear unbalance response of a beam rotor whose matrices this file assembles itself from
the textbook Euler-Bernoulli element (NumPy only)."""

import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets


def _jeffcott(p, extra_dofs: bool):
    """The one-node FERotor of `RotorParams` `p`: 2x2 matrices (x, y), or 4x4 with the
    alpha, beta DOFs decoupled (unit inertia and stiffness, no forcing)."""
    m, c = float(p.m), float(p.c)
    k = np.array([[float(p.kxx), float(p.kxy)], [float(p.kxy), float(p.kyy)]])
    M, K, C = m * np.eye(2), k, c * np.eye(2)
    if extra_dofs:
        M, K, C = (
            np.block([[a, np.zeros((2, 2))], [np.zeros((2, 2)), b * np.eye(2)]])
            for a, b in ((M, 1.0), (K, 1.0), (C, 0.0))
        )
    return rj.FERotor(
        M=M,
        K=K,
        C=C,
        rub_node=0,
        delta=p.delta,
        kc=p.kc,
        mu=p.mu,
        imbalance={0: (m * float(p.e), 0.0)},
        g=float(p.g),
    )


JEFFCOTT_CASES = {
    # Fig. 4: PS1 at n = 1.54 omega_n, a rub (period 2 after the transient).
    "fig4": (presets.symmetric(1, c=4820.0), 1.54),
    # Cross-coupled support with gravity, rubbing.
    "asymmetric": (presets.asymmetric(1, kxy=0.2e6), 1.3),
}


@pytest.mark.parametrize("extra_dofs", [False, True], ids=["2x2", "4x4"])
@pytest.mark.parametrize("case", JEFFCOTT_CASES)
def test_one_node_fe_rotor_is_the_jeffcott_rotor(case, extra_dofs):
    p, ratio = JEFFCOTT_CASES[case]
    speed = float(p.omega_bar) * ratio
    options = dict(speed=speed, revolutions=60, keep=6, samples_per_revolution=16)
    reference = rj.simulate(p, **options).check()
    fe = rj.simulate(_jeffcott(p, extra_dofs), **options).check()
    delta = float(p.delta)
    # It rubs: the test is of the contact too, not only of the linear part.
    assert np.max(np.asarray(reference.r)) > delta
    assert fe.waveform.shape == reference.waveform.shape
    assert fe.final_state.shape == (8 if extra_dofs else 4,)
    error = np.max(np.abs(np.asarray(fe.waveform) - np.asarray(reference.waveform)))
    # 2x2: the same steps, the arithmetic's order alone differs (measured 9e-12 delta).
    # 4x4: the step-size control's RMS norm sees 8 components, not 4, so the steps differ
    # and the two agree to the integration's accuracy (measured 4e-9 delta).
    assert error < (1e-7 if extra_dofs else 1e-10) * delta
    np.testing.assert_allclose(fe.poincare, reference.poincare, rtol=0, atol=1e-7 * delta)
    assert float(fe.speed) == speed


# --- a four-node beam rotor, assembled here ----------------------------------------------
E, RHO = 2.1e11, 7810.0  # steel: Young's modulus (Pa), density (kg/m^3)
DIAMETER, LENGTH = 0.04, 0.4  # shaft diameter and element length (m)
DISK = dict(mass=12.0, polar=0.12, diametral=0.07)  # kg, kg m^2
BEARING_K, BEARING_C = 2.0e6, 800.0  # N/m, N s/m, at the end nodes


def _beam_plane(L: float = LENGTH):
    """The Euler-Bernoulli element of length `L` (m) in one plane, DOFs (w1, w1', w2, w2'):
    (stiffness, mass)."""
    area = np.pi * DIAMETER**2 / 4
    EI = E * np.pi * DIAMETER**4 / 64
    k = (
        EI
        / L**3
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L**2, -6 * L, 4 * L**2],
            ]
        )
    )
    m = (
        RHO
        * area
        * L
        / 420
        * np.array(
            [
                [156, 22 * L, 54, -13 * L],
                [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                [54, 13 * L, 156, -22 * L],
                [-13 * L, -3 * L**2, -22 * L, 4 * L**2],
            ]
        )
    )
    return k, m


def _beam_rotor_matrices(nodes: int = 4, disk_node: int = 1, length: float = LENGTH):
    """M, K, C, G of a shaft of `nodes - 1` elements of `length` (m), DOFs (x, y, alpha,
    beta) a node, a
    disc at `disk_node` (off the middle, so that it tilts and its gyroscopic moment acts)
    and isotropic damped bearings at the ends. In the x-z plane the slope is beta, in the
    y-z plane it is -alpha."""
    n = 4 * nodes
    M, K, C, G = (np.zeros((n, n)) for _ in range(4))
    k_e, m_e = _beam_plane(length)
    for e in range(nodes - 1):
        a, b = 4 * e, 4 * (e + 1)
        xz = [a + 0, a + 3, b + 0, b + 3]  # (x, beta)
        yz = [a + 1, a + 2, b + 1, b + 2]  # (y, -alpha)
        sign = np.array([1.0, -1.0, 1.0, -1.0])
        M[np.ix_(xz, xz)] += m_e
        K[np.ix_(xz, xz)] += k_e
        M[np.ix_(yz, yz)] += sign[:, None] * m_e * sign[None, :]
        K[np.ix_(yz, yz)] += sign[:, None] * k_e * sign[None, :]
    d = 4 * disk_node
    M[d, d] += DISK["mass"]
    M[d + 1, d + 1] += DISK["mass"]
    M[d + 2, d + 2] += DISK["diametral"]
    M[d + 3, d + 3] += DISK["diametral"]
    G[d + 2, d + 3] += DISK["polar"]
    G[d + 3, d + 2] -= DISK["polar"]
    for node in (0, nodes - 1):
        for i in (4 * node, 4 * node + 1):
            K[i, i] += BEARING_K
            C[i, i] += BEARING_C
    # A light mass-proportional damping so that every mode's transient dies out quickly.
    C += 20.0 * M
    return M, K, C, G


def _unbalance_response(M, K, C, G, speed, node, m_e, phase):
    """The complex amplitude Q of q(t) = Re(Q e^{i n t}): (K - n^2 M + i n (C + n G)) Q = F,
    F the unbalance m_e n^2 (cos(nt + phase), sin(nt + phase)) at `node`'s x, y."""
    force = np.zeros(M.shape[0], dtype=complex)
    force[4 * node] = m_e * speed**2 * np.exp(1j * phase)
    force[4 * node + 1] = -1j * m_e * speed**2 * np.exp(1j * phase)
    dynamic = K - speed**2 * M + 1j * speed * (C + speed * G)
    return np.linalg.solve(dynamic, force)


def test_unbalance_response_of_a_beam_rotor_is_the_linear_steady_state():
    M, K, C, G = _beam_rotor_matrices()
    speed, node, m_e, phase, g = 600.0, 1, 2e-4, 0.7, 9.81
    rotor = rj.FERotor(
        M=M,
        K=K,
        C=C,
        G=G,
        rub_node=2,
        delta=1.0,
        kc=1e6,
        mu=0.1,
        imbalance={node: (m_e, phase)},
        g=g,
    )
    response = rj.simulate(rotor, speed=speed, revolutions=150, keep=2, samples_per_revolution=32)
    response.check()
    Q = _unbalance_response(M, K, C, G, speed, node, m_e, phase)
    e_y = np.zeros(M.shape[0])
    e_y[1::4] = 1.0
    static = np.linalg.solve(K, -g * M @ e_y)
    tau = np.asarray(response.tau)
    # The rub node's columns (the unbalance sits at another node).
    x, y = 8, 9
    expected = np.stack(
        [
            static[x] + np.real(Q[x] * np.exp(1j * tau)),
            np.real(1j * Q[x] * np.exp(1j * tau)),
            static[y] + np.real(Q[y] * np.exp(1j * tau)),
            np.real(1j * Q[y] * np.exp(1j * tau)),
        ],
        axis=-1,
    )
    amplitude = np.max(np.abs(Q[[x, y]]))
    error = np.max(np.abs(np.asarray(response.waveform) - expected))
    assert error < 1e-7 * amplitude  # measured 3.6e-13 m against 1.8e-5 m
    # The test can tell the gyroscopic term: without it the steady state differs by far more.
    Q0 = _unbalance_response(M, K, C, 0 * G, speed, node, m_e, phase)
    assert np.max(np.abs(Q0[[x, y]] - Q[[x, y]])) > 1e3 * error
    assert response.final_state.shape == (2 * M.shape[0],)


# --- a stiff full-order rotor at the default step budget ---------------------------------
STIFF_SPEED, STIFF_NODE, STIFF_UNBALANCE = 200.0, 2, 2e-4  # rad/s, the rub node, kg m


def _stiff_rotor_arguments():
    """The beam rotor of 0.1 m elements at full order, 32 states: its highest natural
    frequency, about 1400 times the speed, sets an explicit solver's step, more than 4000 a
    revolution. The clearance is 0.7 of the rub node's linear unbalance response, so it
    rubs."""
    M, K, C, G = _beam_rotor_matrices(nodes=4, disk_node=1, length=0.1)
    Q = _unbalance_response(M, K, C, G, STIFF_SPEED, 1, STIFF_UNBALANCE, 0.0)
    delta = 0.7 * float(np.abs(Q[4 * STIFF_NODE]))
    return (M, K, C, G), dict(
        rub_node=STIFF_NODE, delta=delta, kc=1e7, mu=0.1, imbalance={1: (STIFF_UNBALANCE, 0.0)}
    )


@pytest.fixture(scope="module")
def stiff_response():
    matrices, rub = _stiff_rotor_arguments()
    rotor = rj.FERotor(*matrices, **rub)
    # At every default: no max_steps, the paper's tolerances.
    response = rj.simulate(
        rotor, speed=STIFF_SPEED, revolutions=1, keep=1, samples_per_revolution=8
    )
    return rotor, response


def test_a_stiff_full_order_rotor_runs_at_the_default_step_budget(stiff_response):
    rotor, response = stiff_response
    response.check()
    # It needs more steps than the two-DOF rotor's 4000 a revolution: the budget is the
    # model's, scaled from its highest natural frequency.
    assert int(response.num_steps) > 4000
    assert response.max_steps == rotor.default_max_steps(STIFF_SPEED) > 4000
    frequencies = rotor.natural_frequencies(STIFF_SPEED)
    assert rotor.linear_rate(STIFF_SPEED) >= frequencies.max()


def test_a_stiff_full_order_rotor_at_defaults_is_the_oracle_orbit(stiff_response):
    import _fe_oracle

    rotor, response = stiff_response
    matrices, rub = _stiff_rotor_arguments()
    oracle = _fe_oracle.Rotor(*matrices, g=0.0, speed=STIFF_SPEED, **rub)
    times = np.asarray(response.tau) / STIFF_SPEED
    states, crossings = _fe_oracle.integrate(oracle, _fe_oracle.static_state(oracle), times)
    assert crossings.size > 0  # it rubs
    expected = _fe_oracle.node_columns(oracle, states, STIFF_NODE)
    delta = rub["delta"]
    error = np.max(np.abs(np.asarray(response.waveform) - expected)[:, ::2])
    assert error < 1e-8 * delta  # measured 2.3e-11 delta


@pytest.mark.slow
def test_a_sweep_of_a_stiff_full_order_rotor_runs_at_the_default_step_budget(stiff_response):
    """sweep's default budget is its members' largest, at its lowest speed; each member is
    simulate's orbit (the fast sibling: the two tests above)."""
    rotor, response = stiff_response
    speeds = np.array([STIFF_SPEED, 2 * STIFF_SPEED])
    result = rj.sweep(rotor, "speed", speeds, revolutions=1, keep=1, progress=False)
    assert np.all(np.asarray(result.success))
    assert result.max_steps == rotor.default_max_steps(STIFF_SPEED) > 4000
    # The rub node's state after the revolution, the first member's against simulate's.
    ends = [np.asarray(rotor.output(r.final_state)) for r in (result, response)]
    error = np.max(np.abs(ends[0][0] - ends[1])[::2])
    # Another solver (UnrolledTsit5) and control (landing): the integration's accuracy
    # (measured 6e-12 delta).
    assert error < 1e-8 * float(rotor.delta)


@pytest.mark.slow
def test_lyapunov_of_a_stiff_full_order_rotor_runs_at_the_default_step_budget(stiff_response):
    """lyapunov's default budget is the model's too (at 4000 its solve ran out of steps),
    and bounds the steps only: a budget twice as large gives the same exponent."""
    rotor, _ = stiff_response
    options = dict(speed=STIFF_SPEED, revolutions=2, transient=1, tolerance_revolutions=0)
    exponent = rj.lyapunov(rotor, **options)
    exponent.check()
    generous = rj.lyapunov(rotor, **options, max_steps=2 * rotor.default_max_steps(STIFF_SPEED))
    assert float(exponent) == float(generous)


# --- bad input ----------------------------------------------------------------------------
def _good():
    return dict(M=np.eye(2), K=np.eye(2) * 1e6, rub_node=0, delta=1e-4, kc=1e7, mu=0.1)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(M=np.eye(3), K=np.eye(3)), r"M must be \(4 N, 4 N\).*or \(2, 2\).*shape \(3, 3\)"),
        (dict(M=np.ones(4)), "M must be a square matrix"),
        (dict(K=np.eye(4)), r"K must be shape \(2, 2\), got shape \(4, 4\)"),
        (dict(C=np.eye(4)), r"C must be shape \(2, 2\)"),
        (dict(K=[[1e6, 1e5], [0.0, 1e6]]), "K must be symmetric"),
        (dict(M=[[1.0, 0.0], [0.0, -1.0]]), "M must be positive definite.*-1"),
        (dict(M=[[1.0, np.nan], [np.nan, 1.0]]), "M must be finite"),
        (dict(rub_node=1), r"rub_node must be in \[0, 0\].*1 nodes.*got 1"),
        (dict(rub_node=0.0), "rub_node must be an integer"),
        (dict(delta=0.0), "delta must be finite and > 0, got 0"),
        (dict(kc=-1.0), "kc must be finite and >= 0"),
        (dict(mu=-0.1), "mu must be finite and >= 0"),
        (dict(imbalance={2: (1e-4, 0.0)}), r"imbalance's node must be in \[0, 0\].*got 2"),
        (dict(imbalance={0: 1e-4}), r"imbalance\[0\] must be \(m_e, phase\)"),
        (dict(imbalance=[(0, 1e-4)]), "imbalance must be a dict"),
    ],
)
def test_bad_matrices_and_fields_raise_naming_the_parameter(change, match):
    with pytest.raises(ValueError, match=match):
        rj.FERotor(**{**_good(), **change})


def test_multi_node_rub_node_range():
    M, K, C, G = _beam_rotor_matrices()
    with pytest.raises(ValueError, match=r"rub_node must be in \[0, 3\] \(the rotor has 4 nodes\)"):
        rj.FERotor(M=M, K=K, rub_node=4, delta=1e-4, kc=1e7, mu=0.1)


@pytest.mark.parametrize(
    "x0, match",
    [
        (np.zeros(8), r"x0 must be a state \(q, q'\) of shape \(4,\).*got shape \(8,\)"),
        ("rest", "got 'rest'"),
        (np.array([np.nan, 0.0, 0.0, 0.0]), "x0 must be finite"),
    ],
)
def test_simulate_refuses_a_bad_start_for_an_fe_rotor(x0, match):
    with pytest.raises(ValueError, match=match):
        rj.simulate(rj.FERotor(**_good()), speed=100.0, revolutions=2, keep=1, x0=x0)


def test_singular_stiffness_needs_a_start():
    rotor = rj.FERotor(**{**_good(), "K": np.zeros((2, 2))})
    with pytest.raises(ValueError, match="K is singular; pass x0"):
        rj.simulate(rotor, speed=100.0, revolutions=2, keep=1)


@pytest.mark.slow
def test_a_rotor_observed_at_another_node_reads_that_nodes_columns():
    """`observed_at(node)` changes only what is read: the whole state is the same, and its
    Poincare points are that node's columns of the state at tau = 2 pi k (from a second,
    shorter solve that ends there)."""
    M, K, C, G = _beam_rotor_matrices()
    rotor = rj.FERotor(
        M, K, C, G, rub_node=1, delta=2e-5, kc=1e6, mu=0.1, imbalance={1: (2e-4, 0.0)}
    )
    speed = 0.8 * float(rotor.omega_bar)
    kw = dict(speed=speed, rtol=1e-10, atol=1e-14)
    probe = 3
    seen = rj.simulate(rotor.observed_at(probe), revolutions=12, keep=2, **kw)
    rub = rj.simulate(rotor, revolutions=12, keep=2, **kw)
    shorter = rj.simulate(rotor, revolutions=11, keep=1, **kw)
    assert seen.success and rub.success and shorter.success
    np.testing.assert_array_equal(seen.final_state, rub.final_state)
    assert not np.allclose(seen.poincare, rub.poincare)
    expected = rotor.node_output(shorter.final_state, probe)
    np.testing.assert_allclose(seen.poincare[-1], expected, rtol=0, atol=1e-6 * 2e-5)
    with pytest.raises(ValueError, match=r"node must be in \[0, 3\]"):
        rotor.observed_at(4)
