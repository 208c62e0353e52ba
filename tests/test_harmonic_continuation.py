"""Continuation in the frequency domain (`continuation(..., method="harmonic_balance")`):
the forced response of a rotor against a ring stator, through the folds of the rub's
hysteresis, against the closed form of its circular whirl and against time-integrated
run-up and run-down sweeps."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import rotorjax as rj

# An isotropic Jeffcott rotor (one node) against a ring stator, no friction, no gravity: its
# synchronous orbit is a circle of radius r, so harmonic balance with H >= 1 is exact and the
# response has a closed form.
M, K, ZETA, KC, DELTA, E = 10.0, 1e6, 0.05, 4e6, 1e-4, 5e-5  # kg, N/m, 1, N/m, m, m
C = 2 * ZETA * np.sqrt(K * M)


def _jeffcott() -> rj.FERotor:
    eye = np.eye(2)
    return rj.FERotor(
        M=M * eye,
        K=K * eye,
        C=C * eye,
        rub_node=0,
        delta=DELTA,
        kc=KC,
        mu=0.0,
        imbalance={0: (M * E, 0.0)},
        g=0.0,
    )


def _speeds(r):
    r"""The speeds (rad/s, ascending) of the circular whirl of radius r delta (r >= 1):
    $r\delta\,|k + k_e - m n^2 + i c n| = m e n^2$ with $k_e = k_c (1 - 1/r)$ is a quadratic
    in $s = n^2$."""
    ke = KC * (1.0 - 1.0 / r)
    a = (r * DELTA) ** 2
    coefficients = [a * M**2 - (M * E) ** 2, a * (C**2 - 2.0 * (K + ke) * M), a * (K + ke) ** 2]
    s = np.roots(coefficients)
    s = np.sort(s.real[(np.abs(s.imag) < 1e-9 * np.abs(s.real)) & (s.real > 0)])
    return np.sqrt(s)


def _closed_form():
    """(the upper fold's speed and radius, the two grazing speeds): the fold is the largest
    speed on the curve, found on a grid of radii and refined between its neighbours."""
    radii = np.geomspace(1.0, 100.0, 2001)
    top = np.array([(_speeds(r)[-1] if len(_speeds(r)) else 0.0) for r in radii])
    i = int(np.argmax(top))
    fold = minimize_scalar(
        lambda r: -_speeds(r)[-1],
        bounds=(radii[i - 1], radii[i + 1]),
        method="bounded",
        options=dict(xatol=1e-12),
    )
    return float(_speeds(fold.x)[-1]), float(fold.x), _speeds(1.0)


@pytest.fixture(scope="module")
def branch():
    return rj.continuation(
        _jeffcott(),
        "speed",
        200.0,
        1200.0,
        method="harmonic_balance",
        harmonics=3,
        switch=0,
        step=0.1,
        max_step=1.0,
        settle=100,
    )


def test_folds_and_grazing_of_a_ring_rub_match_the_closed_form(branch):
    fold_speed, fold_radius, grazing = _closed_form()
    assert 250.0 < grazing[0] < grazing[1] < fold_speed < 1200.0  # the loop is in range
    assert bool(branch.success), branch.termination
    folds = sorted(float(e.value) for e in branch.events_of("fold"))
    grazings = sorted(float(e.value) for e in branch.events_of("grazing"))
    # The upper fold (the run-up's jump down) is smooth; the lower (the run-down's jump up)
    # is the branch turning where the whirl grazes the stator.
    assert len(folds) == 2 and len(grazings) == 2, branch.events
    np.testing.assert_allclose(folds[1], fold_speed, rtol=1e-7)
    np.testing.assert_allclose(folds[0], grazing[1], rtol=1e-5)
    np.testing.assert_allclose(grazings, grazing, rtol=1e-6)
    upper = max(branch.events_of("fold"), key=lambda e: float(e.value))
    np.testing.assert_allclose(float(upper.max_radius), fold_radius, rtol=1e-3)

    # Every point of the branch is a circular whirl of the closed form.
    values = np.asarray(branch.values)
    radius = np.asarray(branch.max_radius)
    contact = radius > 1.0 + 1e-6
    for n, r in zip(values[contact], radius[contact]):
        assert np.min(np.abs(_speeds(r) - n)) < 1e-6 * n
    # Stable up to the upper fold, unstable back to the lower fold, stable beyond (one point
    # of margin either side of each fold, where a multiplier is 1 to rounding).
    stable = np.asarray(branch.stable)
    step = np.diff(values)
    turn = int(np.argmax(step < 0))  # the upper fold
    back = turn + int(np.argmax(step[turn:] > 0))  # the lower fold
    assert np.all(stable[:turn]) and np.all(stable[back + 2 :])
    assert back - turn > 5 and not np.any(stable[turn + 1 : back])

    # Hill's multipliers at a point of the unstable part, against shooting's from the same
    # state: an independent route (the monodromy of the integrated map).
    i = (turn + back) // 2
    orbit = rj.periodic_orbit(_jeffcott(), speed=values[i], x0=branch.states[i]).check()
    np.testing.assert_allclose(orbit.state, branch.states[i], rtol=0, atol=1e-8 * DELTA)
    np.testing.assert_allclose(
        np.sort_complex(np.asarray(branch.multipliers[i])),
        np.sort_complex(np.asarray(orbit.multipliers)),
        rtol=0,
        atol=1e-6,
    )
    assert max(abs(np.asarray(orbit.multipliers))) > 1.0
