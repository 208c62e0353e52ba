"""The analyses on a finite-element rotor (`rotorjax.FERotor`): `Response.at`, `sweep`,
`lyapunov`, files and figures, each against a second formulation (independent solves, the
paper's two-DOF rotor, the closed-form linear exponent)."""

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
    options = dict(
        rub_node=1, delta=DELTA, kc=KC, mu=MU, imbalance={1: (M_E, 0.0)}, g=9.81, **changes
    )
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
