"""Orbit loading/validation and synthetic data, checked against an independent integrator."""

import math

import numpy as np
import pytest
from _oracle import row, scipy_poincare

import rotorjax as rj
from rotorjax import presets

SPEED = 400.0


def _samples(revolutions=4.0, per_rev=32):
    t = np.arange(int(revolutions * per_rev)) * (2 * math.pi / SPEED / per_rev)
    return t, 1e-5 * np.cos(SPEED * t), 1e-5 * np.sin(SPEED * t)


def test_orbit_properties():
    t, x, y = _samples(revolutions=4.0, per_rev=32)
    orbit = rj.Orbit(t, x, y, SPEED)
    assert orbit.samples_per_revolution == pytest.approx(32.0)
    assert orbit.revolutions == pytest.approx((t.size - 1) / 32)
    np.testing.assert_allclose(orbit.tau, SPEED * t)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda t, x, y: (t, np.where(np.arange(x.size) == 5, np.nan, x), y), "x must be finite"),
        (lambda t, x, y: (t[::-1], x, y), "strictly increasing"),
        (lambda t, x, y: (t + 1e-4 * (np.arange(t.size) % 2), x, y), "uniform"),
        (lambda t, x, y: (t[:40], x[:40], y[:40]), "at least 2 shaft revolutions"),
        (lambda t, x, y: (t, x[:-1], y), "same length"),
        (lambda t, x, y: (t, x[:, None], y), "one-dimensional"),
    ],
)
def test_orbit_rejects_bad_data(mutate, match):
    with pytest.raises(ValueError, match=match):
        rj.Orbit(*mutate(*_samples()), SPEED)


@pytest.mark.parametrize("speed", [0.0, -3.0, math.inf])
def test_orbit_rejects_bad_speed(speed):
    with pytest.raises(ValueError, match="speed"):
        rj.Orbit(*_samples(), speed)


def test_csv_and_npz_round_trip(tmp_path):
    orbit = rj.Orbit(*_samples(), SPEED)
    orbit.to_csv(tmp_path / "orbit.csv")
    back = rj.Orbit.from_csv(tmp_path / "orbit.csv", speed=SPEED)
    for a, b in ((orbit.t, back.t), (orbit.x, back.x), (orbit.y, back.y)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    # Column order is free and extra columns are ignored.
    t, x, y = (np.asarray(a) for a in (orbit.t, orbit.x, orbit.y))
    table = np.stack([y, np.zeros_like(t), t, x], axis=1)
    np.savetxt(tmp_path / "shuffled.csv", table, delimiter=",", header="y,keyphasor,t,x", comments="")
    shuffled = rj.Orbit.from_csv(tmp_path / "shuffled.csv", speed=SPEED)
    np.testing.assert_allclose(np.asarray(shuffled.x), x, rtol=1e-15)
    np.savez(tmp_path / "orbit.npz", t=t, x=x, y=y, speed=SPEED)
    loaded = rj.Orbit.from_npz(tmp_path / "orbit.npz")
    assert float(loaded.speed) == SPEED
    np.testing.assert_array_equal(np.asarray(loaded.y), y)


def test_csv_without_header_is_refused(tmp_path):
    t, x, y = _samples()
    np.savetxt(tmp_path / "bare.csv", np.stack([t, x, y], axis=1), delimiter=",")
    with pytest.raises(ValueError, match="header line must name the columns t, x, y"):
        rj.Orbit.from_csv(tmp_path / "bare.csv", speed=SPEED)


def test_npz_is_never_unpickled(tmp_path):
    t, x, y = _samples()
    np.savez(tmp_path / "evil.npz", t=t, x=np.array(list(x), dtype=object), y=y)
    with pytest.raises(ValueError, match="allow_pickle"):
        rj.Orbit.from_npz(tmp_path / "evil.npz", speed=SPEED)


def test_synthetic_orbit_matches_independent_integrator():
    """Keyphasor alignment and the hard law: the record's samples at whole revolutions are
    the Poincare points of scipy's solve_ivp on the numpy right-hand side."""
    params = presets.symmetric(1, c=4820.0)
    transient, revolutions = 30, 4
    orbit = rj.synthetic_orbit(
        params, 1.54, revolutions=revolutions, samples_per_rev=16, transient=transient
    )
    n = float(orbit.speed)
    assert float(orbit.t[0]) == 0.0
    x0 = np.asarray(rj.static_state(params))
    reference, _ = scipy_poincare(
        row(params, n), x0, transient + revolutions, revolutions, rtol=1e-11, atol=1e-15
    )
    delta = float(params.delta)
    # Measured: 5.7e-9 delta (x), 3.1e-9 delta (y); bound 3e-8 delta, a factor 5 above.
    np.testing.assert_allclose(np.asarray(orbit.x[::16]) / delta, reference[:, 0] / delta, atol=3e-8)
    np.testing.assert_allclose(np.asarray(orbit.y[::16]) / delta, reference[:, 2] / delta, atol=3e-8)


def test_synthetic_noise_is_a_fraction_of_delta():
    params = presets.symmetric(1, c=4820.0)
    kwargs = dict(revolutions=20, samples_per_rev=32, transient=0)
    clean = rj.synthetic_orbit(params, 1.54, **kwargs)
    noisy = rj.synthetic_orbit(params, 1.54, noise=0.01, seed=3, **kwargs)
    diff = np.concatenate([np.asarray(noisy.x - clean.x), np.asarray(noisy.y - clean.y)])
    # 1280 samples: the sample standard deviation is within ~4 % of sigma at 2 sigma.
    assert np.std(diff) / float(params.delta) == pytest.approx(0.01, rel=0.06)
    with pytest.raises(ValueError, match="noise"):
        rj.synthetic_orbit(params, 1.54, noise=-0.1, **kwargs)
