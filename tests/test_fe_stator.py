"""An FE rotor's stator: its centre offset and a flexible stator (`rotorjax._fe_stator`),
against the independent integrator `tests/_fe_oracle.py`, closed forms and limits."""

import functools

import _fe_oracle as oracle
import numpy as np
import pytest
from test_fe_reduce import DELTA, DISK_NODE, RUB, SAMPLES, _matrices

import rotorjax as rj

OFFSET = (0.3 * DELTA, -0.2 * DELTA)  # m
STATOR = dict(stator_mass=2.0, stator_kx=4e7, stator_ky=6e7, stator_cx=2e3, stator_cy=1e3)
REVOLUTIONS = 4


def _rotor(**change):
    return rj.FERotor(*_matrices(), **{**RUB, **change})


@functools.cache
def _speed():
    return 1.0 * float(_rotor().omega_bar)


def _oracle_stator(change):
    if "stator_mass" not in change:
        return None
    return {k: change[f"stator_{k}"] for k in ("mass", "kx", "ky", "cx", "cy")}


@functools.cache
def _oracle(offset=(0.0, 0.0), stator=False):
    """The oracle's rotor, its states at `simulate`'s sample times and its crossings."""
    change = STATOR if stator else {}
    rotor = oracle.Rotor(
        *_matrices(), speed=_speed(), **RUB, offset=offset, stator=_oracle_stator(change)
    )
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
        max_steps=40000,
        **options,
    ).check()


@pytest.mark.slow
def test_offset_rub_matches_the_independent_integrator():
    reference, states, crossings = _oracle(offset=OFFSET)
    assert len(crossings) >= 6  # contact comes and goes
    response = _simulate(_rotor(stator_offset=OFFSET))
    # Response.poincare and the waveform keep the rub node's absolute columns.
    expected = oracle.node_columns(reference, states, DISK_NODE)
    error = np.max(np.abs(np.asarray(response.waveform) - expected))
    assert error < 1e-5 * DELTA  # the criterion; measured 4e-11 delta
    # The offset matters: the centred stator's response is far from it.
    _, centred, _ = _oracle()
    difference = np.max(np.abs(oracle.node_columns(reference, centred, DISK_NODE) - expected))
    assert difference > 1e-2 * DELTA


@pytest.mark.slow
def test_flexible_stator_rub_matches_the_independent_integrator():
    reference, states, crossings = _oracle(offset=OFFSET, stator=True)
    assert len(crossings) >= 6
    rotor = _rotor(stator_offset=OFFSET, **STATOR)
    assert rotor.state_size == 2 * rotor.M.shape[0] + 4
    response = _simulate(rotor)
    expected = oracle.node_columns(reference, states, DISK_NODE)
    assert np.max(np.abs(np.asarray(response.waveform) - expected)) < 1e-5 * DELTA  # 4e-11
    # The stator's motion, from the whole trajectory.
    moved = oracle.stator_columns(reference, states)
    stator = np.asarray(rotor.stator_output(response.states))
    assert np.max(np.abs(moved)) > 1e-2 * DELTA  # it moves
    assert np.max(np.abs(stator - moved)) < 1e-5 * DELTA  # measured 2e-10 delta
    # A rigid stator's response is far from it.
    _, rigid, _ = _oracle(offset=OFFSET)
    difference = np.max(np.abs(oracle.node_columns(reference, rigid, DISK_NODE) - expected))
    assert difference > 1e-2 * DELTA
    # Reduced (8 modes; the stator stays physical) against the oracle's full order: within
    # the reduction's error, measured 1.6e-3 delta at the rub node and 1.4e-3 delta at the
    # stator (the same reduction's error with this rigid offset stator: 1.7e-3 delta).
    reduced = _rotor(stator_offset=OFFSET, modes=8, **STATOR)
    assert reduced.state_size == 2 * reduced.coordinates + 4
    response = _simulate(reduced)
    assert np.max(np.abs(np.asarray(response.waveform) - expected)) < 3e-3 * DELTA
    stator = np.asarray(reduced.stator_output(response.states))
    assert np.max(np.abs(stator - moved)) < 3e-3 * DELTA


# --- the one-node rotor: limits, closed forms, derivatives, bad input --------------------
M1, K1, C1 = 1.0, 1e4, 20.0  # kg, N/m, N s/m
J_DELTA, J_KC, J_MU = 1e-3, 1e5, 0.05  # m, N/m


def _jeffcott(**change):
    base = dict(rub_node=0, delta=J_DELTA, kc=J_KC, mu=J_MU, imbalance={0: (1.2e-3, 0.0)})
    return rj.FERotor(M1 * np.eye(2), K1 * np.eye(2), C1 * np.eye(2), **{**base, **change})


J_OPTIONS = dict(speed=90.0, revolutions=12, keep=2, samples_per_revolution=16)


def _run(model, **options):
    return rj.simulate(model, **{**J_OPTIONS, "rtol": 1e-10, "atol": 1e-14, **options}).check()


def test_zero_offset_is_bit_equal_to_no_offset():
    a = _run(_jeffcott())
    b = _run(_jeffcott(stator_offset=(0.0, 0.0)))
    np.testing.assert_array_equal(np.asarray(a.waveform), np.asarray(b.waveform))
    np.testing.assert_array_equal(np.asarray(a.final_state), np.asarray(b.final_state))
    assert np.max(np.hypot(a.waveform[:, 0], a.waveform[:, 2])) > J_DELTA  # it rubs


def _closed_form_equilibrium(offset, compliance):
    """The static equilibrium of an isotropic one-node rotor (stiffness `K1`) against a
    stator centred at `offset`, with the stator's compliance `compliance` (m/N) in series,
    from the force balance: with w = r (cos t, sin t) the rub node's displacement from the
    stator's centre and F_N = kc (r - delta), the force f = F_N (-cos t + mu sin t,
    -sin t - mu cos t) moves the rotor by f / k and the stator by -compliance f, so
    o = -(F_N s + r) w/r + mu F_N s (sin t, -cos t), s = 1/k + compliance: a quadratic in r,
    then t from o's components. Returns (rotor's u, stator's u_s)."""
    s = 1.0 / K1 + compliance
    # (kc (r - delta) s + r)^2 + (mu kc (r - delta) s)^2 = |o|^2, the root r > delta.
    a1, a0 = J_KC * s + 1.0, -J_KC * s * J_DELTA
    b1, b0 = J_MU * J_KC * s, -J_MU * J_KC * s * J_DELTA
    roots = np.roots(
        [a1**2 + b1**2, 2 * (a1 * a0 + b1 * b0), a0**2 + b0**2 - np.dot(offset, offset)]
    )
    r = float(max(roots.real))
    force = J_KC * (r - J_DELTA)
    a, b = -(force * s + r), J_MU * force * s
    c, sn = np.array([[a, -b], [b, a]]) @ np.asarray(offset) / (a * a + b * b)
    f = force * np.array([-c + J_MU * sn, -sn - J_MU * c])
    return f / K1, -compliance * f


@pytest.mark.parametrize("stator", [False, True])
def test_equilibrium_against_an_offset_stator_is_the_closed_form(stator):
    offset = np.array([1.5 * J_DELTA, -0.8 * J_DELTA])
    change = dict(stator_mass=0.3, stator_kx=2e5, stator_ky=2e5) if stator else {}
    rotor = _jeffcott(stator_offset=offset, imbalance=None, **change)
    state, found, _ = rotor.equilibrium_solve(rj.HardContact())
    assert bool(found)
    u, u_s = _closed_form_equilibrium(offset, 1.0 / 2e5 if stator else 0.0)
    out = np.asarray(rotor.rub_output(state))
    np.testing.assert_allclose(out[[0, 2]], u, rtol=0, atol=1e-12 * J_DELTA)
    np.testing.assert_allclose(out[[1, 3]], 0.0, atol=0)
    assert np.linalg.norm(u) > 0.1 * J_DELTA  # in contact, pushed
    stator_state = np.asarray(rotor.stator_output(state))
    np.testing.assert_allclose(stator_state[[0, 2]], u_s, rtol=0, atol=1e-12 * J_DELTA)
    # And it is an equilibrium of the field: the rates vanish there.
    rates = np.asarray(rotor.vector_field(rj.HardContact(), 90.0)(0.0, state))
    scale = K1 * np.linalg.norm(u) / (M1 * 90.0**2)  # the spring's acceleration term
    assert np.max(np.abs(rates)) < 1e-10 * scale
