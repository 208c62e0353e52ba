"""Records `identify` refuses before any search (a probe that reads no motion, sampling too
coarse for the rub, too short for its period), and the period test on records sampled a
fractional number of times a revolution (closed-form orbits: periodic, quasiperiodic, a
transient)."""

import math

import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets
from rotorjax._identify import _steady, _verdict

PARAMS = presets.symmetric(1, c=4820.0)
DELTA = float(PARAMS.delta)
SPEED = 1.54 * float(PARAMS.omega_bar)


def _fe_rotor():
    """The issue's one-node FE rotor."""
    M = np.diag([10.0, 10, 0.1, 0.1])
    K = np.diag([1e6, 1e6, 1e4, 1e4])
    return rj.FERotor(
        M, K, 1e-4 * K, rub_node=0, delta=1e-4, kc=1e7, mu=0.1, imbalance={0: (1e-3, 0.0)}
    )


def _record(shape, *, revolutions=6.0, per_revolution=32.0, delta=DELTA, noise=0.0, seed=0):
    """A closed-form record: x + i y = delta * shape(tau) at `per_revolution` samples a
    revolution (not necessarily whole) over `revolutions`, white noise of `noise` delta."""
    tau = 2 * math.pi * np.arange(math.floor(revolutions * per_revolution) + 1) / per_revolution
    z = delta * shape(tau)
    rng = np.random.default_rng(seed)
    x = z.real + noise * delta * rng.standard_normal(tau.size)
    y = z.imag + noise * delta * rng.standard_normal(tau.size)
    return rj.Orbit(tau / SPEED, x, y, SPEED)


def _period1(tau):
    """A period-1 rub-like orbit: forward whirl with a 2X and 3X harmonic (an impact a
    revolution), off centre."""
    return 0.8 * np.exp(1j * tau) + 0.1 * np.exp(2j * tau + 0.3) + 0.04 * np.exp(-3j * tau) - 0.05j


@pytest.mark.parametrize("guess", ["rigid", "fe"])
def test_an_all_zero_record_is_refused_before_the_search(guess):
    rotor = PARAMS if guess == "rigid" else _fe_rotor()
    zero = _record(lambda tau: 0 * tau, delta=float(rotor.delta))
    with pytest.raises(ValueError, match=r"the record is constant \(peak to peak 0 m in x and 0"):
        rj.identify(zero, rotor, progress=False)
    offset = _record(lambda tau: 0 * tau + 0.3 - 0.2j, delta=float(rotor.delta))
    with pytest.raises(ValueError, match="the record is constant"):
        rj.identify(offset, rotor, method="shooting", progress=False)


def test_a_probe_that_reads_nothing_is_refused():
    orbit = _record(_period1)
    dead = rj.Orbit(orbit.t, orbit.x, np.full(orbit.t.shape, 1e-6), orbit.speed)
    with pytest.raises(ValueError, match="probe y is constant .*nothing to fit"):
        rj.identify(dead, PARAMS, progress=False)
    with pytest.raises(ValueError, match="probe y is constant"):
        rj.multiple_shooting(dead, PARAMS)


@pytest.mark.parametrize("per_revolution", [6.0, 12.5])
def test_a_coarsely_sampled_record_is_refused(per_revolution):
    orbit = _record(_period1, revolutions=20.0, per_revolution=per_revolution)
    hz = 16 * SPEED / (2 * math.pi)
    match = (
        f"the record has {per_revolution:.3g} samples a revolution; at least 16 are needed "
        f"to resolve the rub .* at least {hz:.4g} Hz"
    )
    for method in ("auto", "periodic", "shooting"):
        with pytest.raises(ValueError, match=match):
            rj.identify(orbit, PARAMS, method=method, progress=False)


def test_a_record_too_short_for_its_period_is_refused_saying_so():
    """A period-2 orbit recorded for 3 revolutions cannot show its period (two periods are
    compared): `method="periodic"` refuses it, saying the longest period it can show."""
    period2 = _record(lambda tau: _period1(tau) + 0.2 * np.exp(0.5j * tau), revolutions=3.0)
    with pytest.raises(
        ValueError, match="spans 3 revolutions, so it can show a period of at most 1"
    ):
        rj.identify(period2, PARAMS, method="periodic", progress=False)


@pytest.mark.parametrize("per_revolution", [30.3, 17.7, 64.0])
def test_a_clean_periodic_record_repeats_at_any_sampling(per_revolution):
    """A clean period-1 record at a fractional number of samples a revolution repeats:
    the difference of samples a revolution apart is linear interpolation's error (about
    2e-3 delta at 30.3 samples), far above the noise estimate of a clean record; with 1 %
    noise too. A period-2 orbit repeats after 2."""
    delta = DELTA
    for noise in (0.0, 0.01):
        orbit = _record(_period1, revolutions=10.0, per_revolution=per_revolution, noise=noise)
        estimate = _verdict.noise_level(orbit, delta)
        assert _steady.record_period(orbit, delta, estimate) == 1
    period2 = _record(
        lambda tau: _period1(tau) + 0.2 * np.exp(0.5j * tau),
        revolutions=10.0,
        per_revolution=per_revolution,
    )
    assert _steady.record_period(period2, delta, _verdict.noise_level(period2, delta)) == 2


@pytest.mark.parametrize(
    "shape",
    [
        # quasiperiodic: a second frequency at 0.37X (no period within 8 revolutions)
        lambda tau: _period1(tau) + 0.05 * np.exp(0.37j * tau),
        # a transient: a free whirl at 0.45X decaying by 2 % a revolution
        lambda tau: _period1(tau) + 0.05 * np.exp((0.45j - 0.02 / (2 * math.pi)) * tau),
    ],
    ids=["quasiperiodic", "transient"],
)
def test_a_record_that_does_not_repeat_is_still_refused(shape):
    orbit = _record(shape, revolutions=20.0, per_revolution=30.3)
    assert _steady.record_period(orbit, DELTA, _verdict.noise_level(orbit, DELTA)) == 0
    with pytest.raises(ValueError, match="needs a record that repeats"):
        rj.identify(orbit, PARAMS, method="periodic", progress=False)
