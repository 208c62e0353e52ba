"""A multi-node FE rotor's rub through `simulate`, against the independent full-order
integrator `tests/_fe_oracle.py` (NumPy/SciPy, physical time, every contact onset and exit
located by events), at the rub node and at another node (`observed_at`)."""

import functools

import _fe_oracle as oracle
import numpy as np
import pytest
from test_fe import _beam_rotor_matrices

import rotorjax as rj

DELTA = 2e-5  # m
NODES, DISK_NODE, OTHER_NODE = 5, 1, 3
RUB = dict(
    rub_node=DISK_NODE,
    delta=DELTA,
    kc=2e7,
    mu=0.15,
    imbalance={DISK_NODE: (1e-4, 0.3), OTHER_NODE: (1e-4, 2.0)},
    g=0.0,
)
EXTRA_X_SUPPORT = (
    4e6  # N/m at both bearings in x: an elliptic orbit, so that contact comes and goes
)
REVOLUTIONS, SAMPLES = 5, 16


def _matrices():
    """The five-node beam rotor of `test_fe`, with stiffer supports in x."""
    M, K, C, G = _beam_rotor_matrices(NODES, DISK_NODE)
    for node in (0, NODES - 1):
        K[4 * node, 4 * node] += EXTRA_X_SUPPORT
    return M, K, C, G


def _rotor(**change):
    return rj.FERotor(*_matrices(), **{**RUB, **change})


def _speed():
    return 1.0 * float(_rotor().omega_bar)


@functools.cache
def _oracle(mu=RUB["mu"]):
    """The oracle's states at `simulate`'s sample times and its clearance crossings."""
    rotor = oracle.Rotor(*_matrices(), speed=_speed(), **{**RUB, "mu": mu})
    tau = oracle.tau_samples(REVOLUTIONS, REVOLUTIONS, SAMPLES)
    states, crossings = oracle.integrate(rotor, oracle.static_state(rotor), tau / _speed())
    return rotor, states, crossings


def _simulate(model, **options):
    return rj.simulate(
        model,
        speed=_speed(),
        revolutions=REVOLUTIONS,
        keep=REVOLUTIONS,
        samples_per_revolution=SAMPLES,
        rtol=1e-10,
        atol=1e-15,
        max_steps=20000,
        **options,
    ).check()


def test_rub_response_of_a_beam_rotor_matches_the_independent_integrator():
    rotor = _rotor()
    reference, states, crossings = _oracle()
    # Several contact episodes (an onset and an exit each), with friction.
    assert len(crossings) >= 10
    at_rub = _simulate(rotor)
    expected = oracle.node_columns(reference, states, DISK_NODE)
    error = np.max(np.abs(np.asarray(at_rub.waveform) - expected))
    assert error < 1e-5 * DELTA  # the criterion; measured 5e-11 delta
    # Another node, observed: its columns of the same trajectory.
    elsewhere = _simulate(rotor.observed_at(OTHER_NODE))
    expected = oracle.node_columns(reference, states, OTHER_NODE)
    error = np.max(np.abs(np.asarray(elsewhere.waveform) - expected))
    assert error < 1e-5 * DELTA  # measured 5e-10 delta
    # The comparison can tell friction: without it the response differs by far more.
    _, frictionless, _ = _oracle(mu=0.0)
    difference = np.max(np.abs(oracle.node_columns(reference, frictionless, OTHER_NODE) - expected))
    assert difference > 1e-3 * DELTA


# --- modal reduction ----------------------------------------------------------------------
def _waveform_error(reduced, full):
    """The largest difference of two responses' rub-node columns, in clearances."""
    return np.max(np.abs(np.asarray(reduced.waveform) - np.asarray(full.waveform))) / DELTA


def test_reduced_basis_is_mass_orthonormal_and_keeps_the_static_deflection_exact():
    """The basis is M-orthonormal, its first k columns are the k lowest modes (K phi = w^2 M
    phi), and the static deflection under gravity (in the span) is the full model's."""
    M, K, _, _ = _matrices()
    full = _rotor(g=9.81)
    reduced = _rotor(g=9.81, modes=4)
    T = np.asarray(reduced.basis)
    np.testing.assert_allclose(T.T @ M @ T, np.eye(T.shape[1]), rtol=0, atol=1e-10)
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    np.testing.assert_allclose(np.diag(T.T @ K @ T)[:4], np.sort(w2)[:4], rtol=1e-9)
    # rub node x, y; the unbalanced node 3's x, y (node 1 is both); gravity's shape.
    assert reduced.state_size == 2 * (4 + 5)
    static = np.asarray(reduced.full_state(reduced.initial_state()))
    np.testing.assert_allclose(static, full.initial_state(), rtol=0, atol=1e-12 * DELTA)
    assert float(reduced.divergence_bound()) == pytest.approx(float(full.divergence_bound()))
    # A node outside the corrected set is the modal reconstruction there; in the set
    # (probe_nodes), the static deflection is exact.
    kept = _rotor(g=9.81, modes=4, probe_nodes=(2,))
    state = kept.initial_state()
    np.testing.assert_allclose(
        kept.observed_at(2).output(state), full.node_output(full.initial_state(), 2), atol=1e-12
    )


@pytest.mark.parametrize(
    "modes", [0, 21, 2.5, True, "4"], ids=["zero", "above", "float", "bool", "str"]
)
def test_modes_out_of_range_is_refused_naming_it(modes):
    with pytest.raises(
        ValueError, match=r"modes must be None \(full order\) or an integer in \[1, 20\]"
    ):
        _rotor(modes=modes)


def test_probe_nodes_must_be_nodes():
    with pytest.raises(ValueError, match=r"probe_nodes must be in \[0, 4\]"):
        _rotor(modes=4, probe_nodes=(5,))
    with pytest.raises(ValueError, match="probe_nodes must be a tuple"):
        _rotor(modes=4, probe_nodes=2)


def test_a_reduced_rotor_matches_full_order_within_its_bound():
    """Eight modes and the static correction against full order, both through `simulate`
    on the rubbing beam rotor; the state is (eta, eta'), mapped back by `full_state`."""
    full = _simulate(_rotor())
    reduced_rotor = _rotor(modes=8)
    reduced = _simulate(reduced_rotor)
    assert reduced.final_state.shape == (2 * reduced_rotor.coordinates,)
    assert _waveform_error(reduced, full) < 5e-3  # measured 1.0e-3 delta
    whole = np.asarray(reduced_rotor.full_state(reduced.final_state))
    assert whole.shape == np.asarray(full.final_state).shape


@pytest.mark.slow
def test_reduction_error_decreases_with_the_modes_kept_and_vanishes_with_all():
    full = _simulate(_rotor())
    errors = [_waveform_error(_simulate(_rotor(modes=k)), full) for k in (2, 4, 8)]
    assert errors[0] > errors[1] > errors[2]  # measured 0.13, 0.020, 1.0e-3 delta
    # All the modes: the full model in other coordinates, to the integration's accuracy.
    assert _waveform_error(_simulate(_rotor(modes=20)), full) < 1e-6  # measured 8e-11


@pytest.mark.slow
def test_a_reduced_rotor_is_differentiable_in_kc_forward_and_reverse():
    """d/dkc of a reduced rubbing rotor's state after 3 revolutions (a weighted sum of it),
    forward and reverse mode, against central differences of the solve."""
    import diffrax
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    base = _rotor(modes=4)
    weights = jnp.asarray(np.random.default_rng(0).standard_normal(base.state_size))

    def end(kc, adjoint):
        rotor = eqx.tree_at(lambda r: r.kc, base, kc)
        response = rj.simulate(
            rotor,
            speed=_speed(),
            revolutions=3,
            keep=1,
            samples_per_revolution=1,
            rtol=1e-11,
            atol=1e-16,
            max_steps=20000,
            adjoint=adjoint,
        )
        return jnp.dot(weights, response.final_state) / DELTA

    kc, h = RUB["kc"], 1e-5 * RUB["kc"]
    forward = jax.jacfwd(lambda k: end(k, diffrax.ForwardMode()))(kc)
    reverse = jax.grad(lambda k: end(k, diffrax.RecursiveCheckpointAdjoint()))(kc)
    central = (end(kc + h, diffrax.ForwardMode()) - end(kc - h, diffrax.ForwardMode())) / (2 * h)
    # Measured: forward 1.1e-3 and reverse 1.0e-3 relative from the central difference (the
    # solves' own error in it), 9e-5 from each other.
    np.testing.assert_allclose(forward, central, rtol=3e-3)
    np.testing.assert_allclose(reverse, central, rtol=3e-3)
