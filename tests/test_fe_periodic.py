"""Periodic orbits and their Floquet multipliers of the finite-element rotor (`FERotor`),
against references that do not shoot an FE rotor: the paper's two-DOF rotor (the one-node
Jeffcott case), the closed-form linear unbalance response and the eigenvalues of the
first-order system (NumPy), and `simulate` (one revolution from the orbit returns to it)."""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from test_fe import _beam_rotor_matrices, _jeffcott, _unbalance_response

import rotorjax as rj

SPEED, M_E, PHASE, G = 250.0, 2e-4, 0.7, 9.81  # rad/s, kg m, rad, m/s^2
TOLERANCES = dict(rtol=1e-10, atol=1e-15)


def _beam_rotor(delta: float, g: float = 0.0) -> rj.FERotor:
    """The three-node beam rotor of tests/test_fe.py, its disc (and the rub, and the
    unbalance) at the middle node, observed at the bearing node 0."""
    M, K, C, Gyro = _beam_rotor_matrices(nodes=3, disk_node=1)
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
        g=g,
        probe_node=0,
    )


def _matched(a, b) -> float:
    """The largest distance between the multisets `a` and `b` paired one to one so that
    the largest is least (an assignment, not a sort: the moduli of pairs tie)."""
    distance = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    rows, cols = linear_sum_assignment(distance)
    return float(distance[rows, cols].max())


@pytest.mark.slow
def test_one_node_fe_rotor_has_the_jeffcott_rotors_orbit_and_multipliers():
    """The 2x2 FERotor of `RotorParams` (Fig. 3's rubbing P1 at 1.54 omega_n): the same
    fixed point (its state is (x, y, x', y'), the paper's (x, x', y, y') reordered, which
    `output` undoes) and the same Floquet multipliers, to the shooting's accuracy."""
    p = rj.presets.symmetric(1, c=3943.6)
    speed = 1.54 * float(p.omega_bar)
    options = dict(speed=speed, newton_tol=1e-11)
    reference = rj.periodic_orbit(p, settle=30, **options).check()
    rotor = _jeffcott(p, extra_dofs=False)
    x = np.asarray(reference.state)
    start = 1.05 * np.array([x[0], x[2], x[1], x[3]])  # off the orbit: Newton has work to do
    orbit = rj.periodic_orbit(rotor, x0=start, **options).check()
    delta = float(p.delta)
    assert int(orbit.num_newton_steps) > 0
    assert float(reference.max_radius) > 1.0  # it rubs
    assert orbit.state.shape == (4,) and orbit.monodromy.shape == (4, 4)
    np.testing.assert_allclose(rotor.output(orbit.state), x, rtol=0, atol=1e-9 * delta)
    np.testing.assert_allclose(
        rotor.output(orbit.poincare), reference.poincare, rtol=0, atol=1e-9 * delta
    )
    assert _matched(orbit.multipliers, reference.multipliers) < 1e-7
    assert abs(float(orbit.max_radius) - float(reference.max_radius)) < 1e-9
    assert bool(orbit.stable) == bool(reference.stable)


@pytest.mark.slow
def test_non_contacting_beam_rotor_orbit_is_the_linear_unbalance_response():
    """Off the stator the P1 orbit is the linear steady state: the state at tau = 0 is the
    static deflection plus Re(Q), (Re(i Q) the velocity per radian), Q the closed-form
    unbalance response; the monodromy is exp(2 pi A / n), so the multipliers are
    exp(2 pi lambda_i / n) of the first-order system's eigenvalues lambda_i."""
    rotor = _beam_rotor(delta=1e-2, g=G)
    orbit = rj.periodic_orbit(rotor, speed=SPEED, x0=rotor.initial_state(), **TOLERANCES)
    orbit.check()
    M, K, C, Gyro = (np.asarray(a) for a in (rotor.M, rotor.K, rotor.C, rotor.G))
    dofs = M.shape[0]
    assert orbit.state.shape == (2 * dofs,) and orbit.multipliers.shape == (2 * dofs,)
    assert orbit.poincare.shape == (1, 2 * dofs)
    Q = _unbalance_response(M, K, C, Gyro, SPEED, 1, M_E, PHASE)
    e_y = np.zeros(dofs)
    e_y[1::4] = 1.0
    static = np.linalg.solve(K, -G * M @ e_y)
    expected = np.concatenate([static + np.real(Q), np.real(1j * Q)])
    amplitude = np.max(np.abs(Q))
    error = np.max(np.abs(np.asarray(orbit.state) - expected))
    assert error < 1e-8 * amplitude  # measured 2e-15 m against 6e-5 m
    assert float(orbit.max_radius) < 1.0
    inverse = np.linalg.inv(M)
    A = np.block(
        [[np.zeros((dofs, dofs)), np.eye(dofs)], [-inverse @ K, -inverse @ (C + SPEED * Gyro)]]
    )
    multipliers = np.exp(2 * np.pi * np.linalg.eigvals(A) / SPEED)
    assert _matched(orbit.multipliers, multipliers) < 1e-8  # measured 9e-11
    # The multipliers are sorted by decreasing modulus, the largest the least damped mode's.
    moduli = np.abs(np.asarray(orbit.multipliers))
    assert np.all(np.diff(moduli) <= 1e-12) and bool(orbit.stable)


@pytest.mark.slow
def test_rubbing_beam_rotor_orbit_is_a_fixed_point_of_simulate():
    """A rubbing P1 orbit from the default start (a settled simulation): one revolution of
    `simulate` from its state returns to it, and its multipliers lie inside the unit
    circle, as the settling simulation found it."""
    delta = 2e-5
    rotor = _beam_rotor(delta=delta)
    orbit = rj.periodic_orbit(rotor, speed=SPEED, settle=60, **TOLERANCES).check()
    assert float(orbit.max_radius) > 1.0  # it rubs
    assert bool(orbit.stable)
    back = rj.simulate(
        rotor, speed=SPEED, x0=orbit.state, revolutions=1, keep=1, rtol=1e-11, atol=1e-16
    ).check()
    np.testing.assert_allclose(back.final_state, orbit.state, rtol=0, atol=1e-7 * delta)
    # The response's columns are the observed (probe) node's of the same state.
    np.testing.assert_allclose(
        back.poincare[0], rotor.output(orbit.state), rtol=0, atol=1e-15 * delta
    )


def test_bad_start_for_an_fe_rotor_names_the_whole_state():
    rotor = _beam_rotor(delta=1e-4)
    with pytest.raises(ValueError, match=r"x0 must be a finite state \(q, q'\) of shape \(24,\)"):
        rj.periodic_orbit(rotor, speed=SPEED, x0=np.zeros(4))
    with pytest.raises(TypeError, match="params must be RotorParams or an FERotor"):
        rj.periodic_orbit({"m": 1.0}, speed=SPEED)


@pytest.mark.slow
def test_continuation_in_speed_of_a_rubbing_beam_rotor_meets_periodic_orbit():
    """A short branch of the rubbing P1 orbit over speed: at its points the orbit and the
    multipliers are those `periodic_orbit` finds from its own settled simulation."""
    delta = 2e-5
    rotor = _beam_rotor(delta=delta)
    branch = rj.continuation(
        rotor, "speed", SPEED, SPEED + 6.0, settle=60, step=0.01, max_step=0.01, **TOLERANCES
    )
    assert bool(branch.success), branch.termination
    values = np.asarray(branch.values)
    assert len(values) >= 3 and values[-1] == pytest.approx(SPEED + 6.0, abs=1e-9)
    assert branch.states.shape == (len(values), rotor.state_size)
    assert branch.multipliers.shape == (len(values), rotor.state_size)
    assert np.all(np.asarray(branch.max_radius) > 1.0)  # it rubs all along
    i = len(values) // 2  # a point inside the range, between the corrector's landings
    orbit = rj.periodic_orbit(rotor, speed=values[i], settle=60, **TOLERANCES).check()
    np.testing.assert_allclose(branch.states[i], orbit.state, rtol=0, atol=1e-7 * delta)
    assert _matched(branch.multipliers[i], orbit.multipliers) < 1e-6


def test_continuation_of_an_fe_rotor_in_a_field_it_does_not_have_is_refused():
    rotor = _beam_rotor(delta=1e-4)
    with pytest.raises(ValueError, match=r"continued in one of speed, speed_ratio, .*got 'c'"):
        rj.continuation(rotor, "c", 1.0, 2.0, speed=SPEED)
    with pytest.raises(ValueError, match=r"start \(delta\) must be > 0 for an FERotor"):
        rj.continuation(rotor, "delta", 0.0, 1e-5, speed=SPEED)
    with pytest.raises(ValueError, match=r"x0 must be a finite state of shape \(24,\)"):
        rj.continuation(rotor, "speed", SPEED, SPEED + 1.0, x0=np.zeros(4))


@pytest.mark.slow
def test_an_orbit_beyond_the_divergence_bound_is_reported_as_diverged():
    """A clearance so small that the unbalance response (about 1e-5 m) lies far beyond the
    divergence bound (100 delta = 1e-6 m): `simulate` from the same start stops at the
    bound and says so; `periodic_orbit` fails at its first map evaluation with the same
    reason (the map's integration left the bound), NaN data, no Newton step taken."""
    rotor = _beam_rotor(delta=1e-8)
    x0 = rotor.initial_state()
    response = rj.simulate(rotor, speed=SPEED, revolutions=1, keep=1, x0=x0, **TOLERANCES)
    assert not bool(response.success) and "diverged" in response.reason
    orbit = rj.periodic_orbit(rotor, speed=SPEED, x0=x0, **TOLERANCES)
    assert not bool(orbit.success)
    assert orbit.reason.startswith("the solution diverged"), orbit.reason
    assert int(orbit.num_newton_steps) == 0
    assert np.all(np.isnan(np.asarray(orbit.state)))
    with pytest.raises(RuntimeError, match="divergence bound"):
        orbit.check()


@pytest.mark.slow
def test_fe_continuation_in_a_scalar_field_is_periodic_orbit_at_its_points():
    """A branch of the rubbing P1 orbit continued in the clearance delta (the state's scale
    changes along it): at each of its points the state is the fixed point that
    `periodic_orbit` finds independently for the rotor with that delta, started from the
    base orbit (off the point, so that Newton's method has work to do); so are the
    multipliers."""
    import equinox as eqx
    import jax.numpy as jnp

    delta = 2e-5
    rotor = _beam_rotor(delta)
    start = rj.simulate(rotor, speed=SPEED, revolutions=40, keep=1).check().final_state
    base = rj.periodic_orbit(rotor, speed=SPEED, x0=start, **TOLERANCES).check()
    branch = rj.continuation(
        rotor, "delta", delta, 1.1 * delta, speed=SPEED, x0=base.state, max_points=3, **TOLERANCES
    )
    # max_points regular points, and the located events among them in order of the control.
    assert branch.name == "delta"
    assert branch.states.shape == (3 + len(branch.events), rotor.state_size)
    values = np.asarray(branch.values)
    assert values[-1] > delta  # it moved along the range
    for i in (1, 2):
        at = eqx.tree_at(lambda r: r.delta, rotor, jnp.asarray(values[i]))
        orbit = rj.periodic_orbit(at, speed=SPEED, x0=base.state, **TOLERANCES).check()
        assert int(orbit.num_newton_steps) > 0
        np.testing.assert_allclose(branch.states[i], orbit.state, rtol=0, atol=1e-7 * values[i])
        assert _matched(branch.multipliers[i], orbit.multipliers) < 1e-6
        assert float(branch.max_radius[i]) == pytest.approx(float(orbit.max_radius), abs=1e-7)
