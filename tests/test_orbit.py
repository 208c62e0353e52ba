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
    np.savetxt(
        tmp_path / "shuffled.csv", table, delimiter=",", header="y,keyphasor,t,x", comments=""
    )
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
    transient, keep = 30, 4
    orbit = rj.synthetic_orbit(
        params, 1.54, revolutions=transient + keep, keep=keep, samples_per_revolution=16
    )
    n = float(orbit.speed)
    assert float(orbit.t[0]) == 0.0
    x0 = np.asarray(rj.static_state(params))
    reference, _ = scipy_poincare(
        row(params, n), x0, transient + keep, keep, rtol=1e-11, atol=1e-15
    )
    delta = float(params.delta)
    # Measured: 5.7e-9 delta (x), 3.1e-9 delta (y); bound 3e-8 delta, a factor 5 above.
    for ours, theirs in ((orbit.x, reference[:, 0]), (orbit.y, reference[:, 2])):
        np.testing.assert_allclose(np.asarray(ours[::16]) / delta, theirs / delta, atol=3e-8)


def test_synthetic_noise_is_a_fraction_of_delta():
    params = presets.symmetric(1, c=4820.0)
    kwargs = dict(revolutions=20, keep=20, samples_per_revolution=32)
    clean = rj.synthetic_orbit(params, 1.54, **kwargs)
    noisy = rj.synthetic_orbit(params, 1.54, noise=0.01, seed=3, **kwargs)
    diff = np.concatenate([np.asarray(noisy.x - clean.x), np.asarray(noisy.y - clean.y)])
    # 1280 samples: the sample standard deviation is within ~4 % of sigma at 2 sigma.
    assert np.std(diff) / float(params.delta) == pytest.approx(0.01, rel=0.06)
    with pytest.raises(ValueError, match="noise"):
        rj.synthetic_orbit(params, 1.54, noise=-0.1, **kwargs)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(speed_ratio=1.54, speed=500.0), TypeError, "exactly one of speed_ratio"),
        (dict(), TypeError, "exactly one of speed_ratio"),
        (dict(speed_ratio=1.54, revolutions=10, keep=20), ValueError, "keep must be in"),
        (dict(speed_ratio=1.54, revolutions=10.0), TypeError, "revolutions must be an integer"),
        (dict(speed_ratio=1.54, samples_per_revolution=0), ValueError, "samples_per_revolution"),
    ],
)
def test_synthetic_orbit_rejects_bad_arguments(kwargs, error, match):
    params = presets.symmetric(1, c=4820.0)
    with pytest.raises(error, match=match):
        rj.synthetic_orbit(params, **kwargs)


def test_synthetic_orbit_keeps_the_last_revolutions():
    """revolutions are integrated, the last keep recorded: the record of (34, 4) is the
    tail of the record of (34, 8), time restarting at 0 on its first kept revolution."""
    params = presets.symmetric(1, c=4820.0)
    short = rj.synthetic_orbit(params, 1.54, revolutions=34, keep=4, samples_per_revolution=16)
    long = rj.synthetic_orbit(params, 1.54, revolutions=34, keep=8, samples_per_revolution=16)
    assert short.t.size == 4 * 16 and long.t.size == 8 * 16
    delta = float(params.delta)
    # Measured: 3e-9 delta (the integration legs differ), and t to 1e-13 (t is recovered
    # from tau - 2 pi transient, tau up to 2 pi revolutions).
    np.testing.assert_allclose(np.asarray(short.x), np.asarray(long.x)[4 * 16 :], atol=1e-8 * delta)
    np.testing.assert_allclose(np.asarray(short.t), np.asarray(long.t)[: 4 * 16], rtol=1e-12)


def _write_csv(path, header, rows, encoding="utf-8", bom=False):
    text = header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in rows) + "\n"
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode(encoding))


def test_csv_with_a_duplicated_column_is_refused(tmp_path):
    """Issue 15 item 6: `x,t,x,y` used to read the first x silently."""
    t, x, y = _samples()
    _write_csv(tmp_path / "dup.csv", "x,t,x,y", np.stack([x, t, 2 * x, y], axis=1))
    with pytest.raises(ValueError, match="'x' more than once"):
        rj.Orbit.from_csv(tmp_path / "dup.csv", speed=SPEED)


def test_csv_with_a_byte_order_mark_is_read(tmp_path):
    """A UTF-8 byte-order mark (as spreadsheets write it) before the header `t,x,y`: the
    first column is still `t`."""
    t, x, y = _samples()
    _write_csv(tmp_path / "bom.csv", "t,x,y", np.stack([t, x, y], axis=1), bom=True)
    orbit = rj.Orbit.from_csv(tmp_path / "bom.csv", speed=SPEED)
    np.testing.assert_array_equal(np.asarray(orbit.t), t)
    np.testing.assert_array_equal(np.asarray(orbit.y), y)


def test_csv_that_is_not_utf8_is_refused_with_the_file_named(tmp_path):
    """A Latin-1 header (`t,x,y,température`): a clear error naming the file and the
    encoding, not a UnicodeDecodeError from deep inside."""
    t, x, y = _samples()
    path = tmp_path / "latin1.csv"
    _write_csv(path, "t,x,y,température", np.stack([t, x, y, t], axis=1), encoding="latin-1")
    with pytest.raises(ValueError, match=r"latin1\.csv: not UTF-8 text \(byte 0xe9"):
        rj.Orbit.from_csv(path, speed=SPEED)
