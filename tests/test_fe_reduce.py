"""A multi-node FE rotor's rub through `simulate`, against the independent full-order
integrator `tests/_fe_oracle.py` (NumPy/SciPy, physical time, every contact onset and exit
located by events), at the rub node and at another node (`observed_at`)."""

import functools

import _fe_oracle as oracle
import numpy as np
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
