"""A sweep of the speed over a stack of FE rotors, one model per member (`FERotor.stack`):
the case of bearings that depend on speed, each member's matrices its own speed's. Each
member is checked against `simulate` of its own rotor at its own speed."""

import numpy as np
import pytest

import rotorjax as rj

M = np.diag([10.0, 10.0, 0.1, 0.1])
DELTA = 1e-4
OPTIONS = dict(rub_node=0, delta=DELTA, kc=1e7, mu=0.1, imbalance={0: (1e-3, 0.0)})
# Two "bearing stiffnesses", as a speed-dependent bearing gives at two speeds.
ROTORS = [
    rj.FERotor(M, K, 1e-4 * K, **OPTIONS)
    for K in (np.diag([1e6, 1e6, 1e4, 1e4]), np.diag([2e6, 1.5e6, 2e4, 2e4]))
]
SPEEDS = [300.0, 420.0]
SHORT = dict(revolutions=6, keep=2, rtol=1e-11, atol=1e-15)


@pytest.fixture(scope="module")
def stacked_sweep():
    return rj.sweep(rj.FERotor.stack(ROTORS), "speed", SPEEDS, progress=False, **SHORT).check()


def test_each_member_of_a_stacked_sweep_is_its_own_rotors_simulate(stacked_sweep):
    s = stacked_sweep
    np.testing.assert_array_equal(s.speed, SPEEDS)
    for i, (rotor, speed) in enumerate(zip(ROTORS, SPEEDS)):
        np.testing.assert_array_equal(s.params.K[i], rotor.K)
        reference = rj.simulate(rotor, speed=speed, solver=rj.UnrolledTsit5(), **SHORT).check()
        # A sweep's and simulate's step control differ at the contact kink only
        # (tests/test_fe_analyses.py): the same solve to the integration error (measured
        # 2.6e-9 delta here).
        np.testing.assert_allclose(s.poincare[i], reference.poincare, rtol=0, atol=1e-7 * DELTA)
        np.testing.assert_allclose(
            s.final_state[i], reference.final_state, rtol=0, atol=1e-7 * DELTA
        )
    # Each member's own reference frequency: the stack's members differ.
    omega = [float(r.omega_bar) for r in ROTORS]
    np.testing.assert_allclose(s.omega_bar, omega, rtol=1e-12)
    assert omega[0] != omega[1]


@pytest.mark.parametrize(
    "name, values, kwargs, match",
    [
        ("speed", [300.0, 360.0, 420.0], {}, "has 2 members but 3 values"),
        ("speed_ratio", [1.0, 1.2], {}, "sweeps 'speed' only"),
        ("kc", [1e7, 2e7], {"speed": 300.0}, "sweeps 'speed' only"),
        ("speed", [300.0, 420.0], {"mode": "follow"}, "needs mode='independent'"),
    ],
)
def test_a_stacked_sweep_refuses_what_its_members_do_not_match(name, values, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rj.sweep(rj.FERotor.stack(ROTORS), name, values, progress=False, **SHORT, **kwargs)


def test_stack_refuses_rotors_that_differ_in_more_than_values():
    other = rj.FERotor(M, ROTORS[0].K, **{**OPTIONS, "imbalance": {}})
    with pytest.raises(ValueError, match=r"rotors\[1\] differs from rotors\[0\]"):
        rj.FERotor.stack([ROTORS[0], other])
    with pytest.raises(ValueError, match="non-empty sequence"):
        rj.FERotor.stack([])


def test_each_member_asks_each_member_or_once_for_members_alike():
    # `each_member` computes what depends on leaves all members share once; each member's
    # answer must still be its own rotor's, asked alone.
    import jax

    from rotorjax._model._rigid import _first_if_alike, each_member

    stack = rj.FERotor.stack(ROTORS)  # M alike, K differs
    alike = jax.tree.map(lambda a: np.broadcast_to(np.asarray(a), (3,) + np.shape(a)), ROTORS[0])
    for batch, rotors in ((stack, ROTORS), (alike, [ROTORS[0]] * 3)):
        shape = (len(rotors),)
        omega = each_member(batch, shape, lambda m: m.omega_bar)
        np.testing.assert_array_equal(omega, [float(r.omega_bar) for r in rotors])
        states = np.arange(len(rotors) * 8, dtype=float).reshape(len(rotors), 8) * 1e-6
        out = each_member(batch, shape, lambda m, x: m.contact_output(x), states)
        for i, rotor in enumerate(rotors):
            np.testing.assert_array_equal(out[i], rotor.contact_output(states[i]))
    # Alike means equal bit for bit in every member: not -0.0 against 0.0, never NaN.
    assert _first_if_alike(np.array([0.0, 0.0]), 1) == 0.0
    assert _first_if_alike(np.array([0.0, -0.0]), 1) is None
    assert _first_if_alike(np.array([np.nan, np.nan]), 1) is None
    assert _first_if_alike(np.array([[1.0, 2.0], [1.0, 3.0]]), 1) is None
