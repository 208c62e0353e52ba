"""The imbalance-phase convention, pinned against the contact-free closed form, and the
oracle's record generators (`_oracle.probe_record`, `_oracle.orbit_record`) against
rotorjax's (`synthetic_probe_record`, `synthetic_orbit`): what the identification tests
feed to `Orbit.from_arrays` is the model rotorjax fits, not a copy of its code."""

import dataclasses
import math

import _oracle
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._model._contact import matched_hertz
from rotorjax._analysis._orbit import synthetic_probe_record

RATIO = 0.5  # below contact: the linear closed form holds
PHASE = 0.9  # neither 0 nor pi, so a sign flip moves the orbit
PROBES = {"a": 30.0, "b": 110.0}
START = 0.37


@pytest.fixture(scope="module")
def rotor():
    return rj.presets.symmetric(1, c=3943.6)


def _probe_readings(states, offset=(0.0, 0.0)):
    """The two probes' readings (um) of states (..., 4)."""
    x, y = states[:, 0] + offset[0], states[:, 2] + offset[1]
    return {
        name: (x * math.cos(math.radians(a)) + y * math.sin(math.radians(a))) / 1e-6
        for name, a in PROBES.items()
    }


def test_vector_field_phase_is_the_closed_form_steady_state(rotor):
    """rotorjax's `VectorField(..., imbalance_phase=phi)` at the closed-form steady state
    for phi returns that state's derivative; for -phi it does not."""
    n = float(rotor.speed(RATIO))
    tau = np.linspace(0.0, 2 * math.pi, 17)
    states = _oracle.linear_steady_state(rotor, n, tau, PHASE)
    assert np.hypot(states[:, 0], states[:, 2]).max() < float(rotor.delta)  # no contact
    static = _oracle.static_state(rotor)
    # The harmonic part's second derivative is minus itself.
    derivative = np.stack(
        [states[:, 1], static[0] - states[:, 0], states[:, 3], static[2] - states[:, 2]], axis=1
    )
    scale = float(rotor.e)

    def residual(phase):
        field = rj.VectorField(rotor, rj.HardContact(), jnp.asarray(n), jnp.asarray(phase))
        values = np.stack([np.asarray(field(t, jnp.asarray(s))) for t, s in zip(tau, states)])
        return np.abs(values - derivative).max() / scale

    # Measured 1.4e-15 e (rounding); bound 1e-13 e. The wrong sign: 1.57 e.
    assert residual(PHASE) < 1e-13
    assert residual(-PHASE) > 0.1


@pytest.mark.parametrize("generator", ["rotorjax", "oracle"])
def test_probe_records_are_the_closed_form_steady_state(rotor, generator):
    """Without contact, the raw probe columns of `synthetic_probe_record` and of
    `_oracle.probe_record` at imbalance phase phi are the closed form's readings at the
    record's tau (the first sample `START` of a revolution after a pulse), and the
    keyphasor column is on at the pulses tau = 2 pi k."""
    n = float(rotor.speed(RATIO))
    options = dict(
        revolutions=12, keep=2, probes=PROBES, imbalance_phase=PHASE, start_fraction=START
    )
    if generator == "rotorjax":
        record = synthetic_probe_record(rotor, RATIO, **options)
    else:
        record = _oracle.probe_record(rotor, n, **options)
    tau = 2 * math.pi * (10 + START) + n * (record["t"] - record["t"][0])
    expected = _probe_readings(_oracle.linear_steady_state(rotor, n, tau, PHASE))
    flipped = _probe_readings(_oracle.linear_steady_state(rotor, n, tau, -PHASE))
    amplitude = np.abs(expected["a"]).max()
    for name in PROBES:
        # Measured 3.4e-12 (rotorjax) and 7.2e-14 (oracle) of the reading's amplitude: the
        # transient decays exp(-4.5) a revolution, so after 10 what is left is integration
        # error; bound 1e-10. A flipped phase is 0.45 amplitudes away.
        assert np.abs(record[name] - expected[name]).max() < 1e-10 * amplitude
        assert np.abs(record[name] - flipped[name]).max() > 0.1 * amplitude
    since_pulse = np.mod(tau, 2 * math.pi) / n
    np.testing.assert_array_equal(record["kp"], (since_pulse < 3 / 20000.0).astype(float))
    assert record["kp"][0] == 0 and record["kp"].sum() == 2 * 3


@pytest.mark.slow
def test_oracle_probe_record_equals_rotorjax_with_contact(rotor):
    """With contact, phase, probe offset and noise (the same seed draws the same noise):
    `_oracle.probe_record` against `synthetic_probe_record`, and both read through
    `Orbit.from_arrays`."""
    options = dict(
        revolutions=40,
        keep=3,
        probes=PROBES,
        imbalance_phase=PHASE,
        probe_offset=(3e-6, -2e-6),
        noise=0.01,
        seed=3,
    )
    reference = synthetic_probe_record(rotor, 1.54, **options)
    record = _oracle.probe_record(rotor, float(rotor.speed(1.54)), **options)
    assert list(record) == list(reference)
    np.testing.assert_array_equal(record["t"], reference["t"])
    np.testing.assert_array_equal(record["kp"], reference["kp"])
    delta_um = float(rotor.delta) / 1e-6
    for name in PROBES:
        # Measured 1.7e-8 delta apart (rotorjax's record steps across the kink at rtol
        # 1e-11; the oracle locates it); bound 1e-7 delta, against readings of about 1 delta.
        assert np.abs(record[name] - reference[name]).max() < 1e-7 * delta_um
    kw = dict(time="t", probes=PROBES, units="um", keyphasor="kp")
    ours, theirs = rj.Orbit.from_arrays(record, **kw), rj.Orbit.from_arrays(reference, **kw)
    np.testing.assert_array_equal(np.asarray(ours.t), np.asarray(theirs.t))
    assert float(ours.speed) == float(theirs.speed)
    for axis in ("x", "y"):
        difference = np.asarray(getattr(ours, axis)) - np.asarray(getattr(theirs, axis))
        assert np.abs(difference).max() < 1e-7 * float(rotor.delta)


# The Hertzian law (matched to the hard one at a tenth of the clearance) is chaotic at
# Fig. 3's damping; at c = 6000 it settles on a rubbing period-1 orbit.
@pytest.mark.slow
@pytest.mark.parametrize("exponent, c", [(1.0, 3943.6), (1.5, 6000.0)])
def test_oracle_orbit_record_equals_synthetic_orbit(exponent, c):
    """`_oracle.orbit_record` against `synthetic_orbit` (the hard law, and a Hertzian one),
    noise included, 37 revolutions after the static deflection (the transient's
    amplification over: `_oracle.integrate`)."""
    params = rj.presets.symmetric(1, c=c)
    contact = rj.HardContact()
    if exponent != 1.0:
        contact, kc = matched_hertz(params.kc, 0.1 * params.delta, exponent)
        params = dataclasses.replace(params, kc=kc)
    orbit = rj.synthetic_orbit(
        params,
        1.54,
        revolutions=40,
        keep=3,
        samples_per_revolution=50,
        noise=0.01,
        seed=2,
        contact=contact,
    )
    t, x, y, speed = _oracle.orbit_record(
        params, float(params.speed(1.54)), 40, 3, 50, noise=0.01, seed=2, exponent=exponent
    )
    assert speed == float(orbit.speed)
    np.testing.assert_allclose(np.asarray(orbit.t), t, rtol=1e-14, atol=0)
    delta = float(params.delta)
    # Measured 2.8e-10 delta (exponent 1) and 3.0e-9 delta (1.5); bound 1e-8 delta.
    assert np.abs(np.asarray(orbit.x) - x).max() < 1e-8 * delta
    assert np.abs(np.asarray(orbit.y) - y).max() < 1e-8 * delta
    assert np.hypot(x, y).max() > delta  # it rubs (1.06 delta)
