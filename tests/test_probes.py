"""Real probe records: geometry, units, keyphasor, comments, resampling (closed forms), and
identification through them with nuisance parameters (imbalance phase, probe offset)."""

import dataclasses
import math

import numpy as np
import pytest

import rotorjax as rj
from rotorjax._analysis._orbit import write_csv

RATE = 20000.0


def _closed_form_record(angles=(30.0, 110.0), units="um", revolutions=6.3, hz=47.0, phase0=0.4):
    """x, y an ellipse at the shaft frequency; probe readings and a keyphasor in closed form."""
    n = 2 * math.pi * hz
    t = 3.0 + np.arange(int(revolutions * RATE / hz)) / RATE
    # First pulse at t_p = 3.0 + phase0 / hz (mid-record start), then every 1 / hz.
    t_p = 3.0 + phase0 / hz
    x = 40e-6 * np.cos(n * (t - t_p)) + 5e-6
    y = 25e-6 * np.sin(n * (t - t_p)) - 3e-6
    scale = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "mil": 25.4e-6}[units]
    a, b = np.radians(angles)
    cols = {
        "time_s": t,
        "pa": (x * np.cos(a) + y * np.sin(a)) / scale,
        "pb": (x * np.cos(b) + y * np.sin(b)) / scale,
        "kp": (np.mod(t - t_p, 1 / hz) < 2 / RATE).astype(float),
    }
    return cols, {"n": n, "t_p": t_p, "x": x, "y": y, "t": t, "angles": angles, "scale": scale}


@pytest.mark.parametrize("units", ["m", "mm", "um", "mil"])
@pytest.mark.parametrize("angles", [(0.0, 90.0), (45.0, 135.0), (30.0, 110.0), (-20.0, 200.0)])
def test_geometry_units_keyphasor_against_closed_form(units, angles):
    cols, ref = _closed_form_record(angles, units)
    orbit = rj.Orbit.from_arrays(
        cols,
        time="time_s",
        probes={"pa": angles[0], "pb": angles[1]},
        units=units,
        keyphasor="kp",
    )
    # Speed from the pulses: the edge quantisation (1/20 kHz) dithers over 6 pulses.
    assert float(orbit.speed) == pytest.approx(ref["n"], rel=2e-4)
    # Time re-referenced to the first pulse; samples before it kept with negative t.
    np.testing.assert_allclose(np.asarray(orbit.t), ref["t"] - ref["t_p"], atol=0.3 / RATE)
    assert float(orbit.t[0]) < 0
    np.testing.assert_allclose(np.asarray(orbit.x), ref["x"], atol=1e-15 + 1e-12 * 40e-6)
    np.testing.assert_allclose(np.asarray(orbit.y), ref["y"], atol=1e-15 + 1e-12 * 40e-6)
    # Not a whole number of samples a revolution.
    assert orbit.samples_per_revolution == pytest.approx(RATE / 47.0, rel=2e-4)


def test_csv_with_comments_probes_and_keyphasor(tmp_path):
    cols, ref = _closed_form_record()
    path = tmp_path / "rec.csv"
    write_csv(path, cols, comments=["instrument: ADRE", "probes: pa 30 deg, pb 110 deg"])
    assert path.read_text().startswith("# instrument")
    orbit = rj.Orbit.from_csv(
        path, time="time_s", probes={"pa": 30, "pb": 110}, units="um", keyphasor="kp"
    )
    np.testing.assert_allclose(np.asarray(orbit.x), ref["x"], atol=1e-17)
    np.testing.assert_allclose(np.asarray(orbit.y), ref["y"], atol=1e-17)
    # Today's format keeps working.
    plain = tmp_path / "plain.csv"
    rj.Orbit(orbit.t, orbit.x, orbit.y, orbit.speed).to_csv(plain)
    again = rj.Orbit.from_csv(plain, speed=float(orbit.speed))
    np.testing.assert_array_equal(np.asarray(again.x), np.asarray(orbit.x))


def test_speed_argument_checked_against_the_keyphasor():
    cols, ref = _closed_form_record()
    kw = {"time": "time_s", "probes": {"pa": 30, "pb": 110}, "units": "um", "keyphasor": "kp"}
    rj.Orbit.from_arrays(cols, speed=ref["n"] * 1.001, **kw)
    with pytest.raises(ValueError, match="disagrees with the keyphasor"):
        rj.Orbit.from_arrays(cols, speed=ref["n"] * 1.05, **kw)
    with pytest.raises(ValueError, match="pass speed="):
        rj.Orbit.from_arrays(cols, time="time_s", probes={"pa": 30, "pb": 110})


def test_varying_speed_is_refused_saying_by_how_much():
    cols, _ref = _closed_form_record(revolutions=8)
    t = cols["time_s"]
    # A 5 % speed ramp over the record: pulses at the phase of a ramped shaft.
    hz = 47.0 * (1 + 0.05 * (t - t[0]) / (t[-1] - t[0]))
    phase = np.cumsum(hz) / RATE
    cols["kp"] = (np.mod(phase, 1.0) < 2 * hz / RATE).astype(float)
    with pytest.raises(ValueError, match=r"speed varies .* % of the mean"):
        rj.Orbit.from_arrays(
            cols, time="time_s", probes={"pa": 30, "pb": 110}, units="um", keyphasor="kp"
        )


def test_nonuniform_sampling_needs_resample():
    """A jittered clock: refused without resample=True; with it, the uniform grid spans the
    record from its first sample, re-referenced to the closed-form pulse times, and x and y
    are the closed form there."""
    # 30 revolutions: the fitted pulse line's quantisation error averages down to a few
    # hundredths of a sampling interval (0.16 over 6 revolutions).
    cols, ref = _closed_form_record(revolutions=30.3)
    rng = np.random.default_rng(1)
    t = cols["time_s"] + rng.uniform(-0.2, 0.2, cols["time_s"].size) / RATE
    n, t_p = ref["n"], ref["t_p"]
    a, b = np.radians(ref["angles"])
    x = 40e-6 * np.cos(n * (t - t_p)) + 5e-6
    y = 25e-6 * np.sin(n * (t - t_p)) - 3e-6
    cols = dict(
        cols,
        time_s=t,
        pa=(x * np.cos(a) + y * np.sin(a)) / 1e-6,
        pb=(x * np.cos(b) + y * np.sin(b)) / 1e-6,
        kp=(np.mod(t - t_p, 2 * np.pi / n) < 2 / RATE).astype(float),  # pulses at t_p + k T
    )
    kw = {"time": "time_s", "probes": {"pa": 30, "pb": 110}, "units": "um", "keyphasor": "kp"}
    with pytest.raises(ValueError, match="resample=True"):
        rj.Orbit.from_arrays(cols, **kw)
    orbit = rj.Orbit.from_arrays(cols, resample=True, **kw)
    # The time: a uniform grid of the median interval from the first sample, with t = 0 at
    # the first pulse. Measured 0.033 of a sampling interval from t - t_p (the pulse line
    # fitted to 30 edges, each quantised to a sample); bound 0.1 (dating an edge at its
    # sample instead of the interval's middle moves it by 0.5).
    step = np.median(np.diff(t))
    grid = t[0] + step * np.arange(orbit.t.size)
    assert grid[-1] <= t[-1] < grid[-1] + step
    np.testing.assert_allclose(np.asarray(orbit.t), grid - t_p, rtol=0, atol=0.1 / RATE)
    assert float(orbit.speed) == pytest.approx(n, rel=2e-5)  # measured 4.7e-6
    # x and y against the closed form at the grid's times: measured 9.0e-14 m (cubic
    # interpolation at 425 samples a revolution); bound 1e-12 m.
    np.testing.assert_allclose(
        np.asarray(orbit.x), 40e-6 * np.cos(n * (grid - t_p)) + 5e-6, rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        np.asarray(orbit.y), 25e-6 * np.sin(n * (grid - t_p)) - 3e-6, rtol=0, atol=1e-12
    )


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"probes": {"pa": 30, "pb": 32}}, ValueError, "from parallel"),
        ({"probes": {"pa": 30, "pb": 210}}, ValueError, "from parallel"),
        ({"probes": {"pa": 30}}, ValueError, "exactly two"),
        ({"probes": "pa:30"}, TypeError, "mapping"),
        ({"probes": {"pa": 30, "pb": 110}, "units": "inch"}, ValueError, "units must be one of"),
        ({"probes": {"pa": 30, "pc": 110}}, ValueError, "no column 'pc'"),
        ({"probes": {"pa": 30, "pb": 110}, "keyphasor": "pa"}, ValueError, "rising edge"),
    ],
)
def test_reader_rejects_bad_arguments(kwargs, error, match):
    cols, _ = _closed_form_record()
    cols["pa"] = cols["pa"] * 0 + 1.0 if kwargs.get("keyphasor") == "pa" else cols["pa"]
    with pytest.raises(error, match=match):
        rj.Orbit.from_arrays(cols, time="time_s", speed=300.0, **kwargs)


# --- identification through the real format -------------------------------------------

FIT = ("kc", "mu", "e", "imbalance_phase", "probe_offset")


@pytest.mark.slow
def test_fits_a_raw_probe_record_with_nuisances(tmp_path):
    """PS1's period-2 rub (Fig. 4) written as a data-acquisition system would, by the
    independent oracle (`_oracle.probe_record`: SciPy's DOP853 on the paper's equations,
    the imbalance force at 0.8 rad at each pulse): probes at 30 and 100 degrees (not
    orthogonal), um, a keyphasor column, 20 kHz (223.5 samples a revolution), starting
    mid-revolution, the stator centre (3, -2) um off the probes' zero, 1 % noise; read
    through `Orbit.from_csv` and fitted from kc off by 2 and mu = 0.1. Each fitted value
    within 3 of its standard errors, each standard error capped (the phase 0.01 rad, the
    offset 0.1 um, kc, mu and e 2 %; measured 0.0005 rad, 0.03 um, 0.9 %, 0.3 %, 0.4 %), so
    a wrong convention cannot hide behind a large error bar."""
    import _oracle

    params = rj.presets.symmetric(1, c=4820.0)
    probes = {"a_um": 30.0, "b_um": 100.0}
    offset, phase = (3e-6, -2e-6), 0.8
    cols = _oracle.probe_record(
        params,
        1.54 * float(params.omega_bar),
        revolutions=46,
        keep=6,
        probes=probes,
        units="um",
        probe_offset=offset,
        imbalance_phase=phase,
        start_fraction=0.37,
        noise=0.01,
        seed=2,
    )
    path = tmp_path / "probe.csv"
    write_csv(path, cols, comments=["rig: PS1", "probes a 30 deg, b 100 deg, um"])
    orbit = rj.Orbit.from_csv(path, time="t", probes=probes, units="um", keyphasor="kp")
    guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
    fit = rj.identify(orbit, guess, fit=FIT, progress=False)
    assert bool(fit.success), fit.reason
    print(fit.summary())
    for name in ("kc", "mu", "e"):
        value, err, true = fit.value(name), float(fit.stderr[name]), float(getattr(params, name))
        assert err < 0.02 * true and abs(value - true) < 3 * err, name
    err = float(fit.stderr["imbalance_phase"])
    assert err < 0.01 and abs(float(fit.imbalance_phase) - phase) < 3 * err
    err = np.asarray(fit.stderr["probe_offset"])
    assert np.all(err < 1e-7)
    assert np.all(np.abs(np.asarray(fit.probe_offset) - offset) < 3 * err)
    # Reported: every fitted unknown with its standard error, and the correlations.
    assert fit.labels == ("kc", "mu", "e", "imbalance_phase", "probe_offset_x", "probe_offset_y")
    corr = np.asarray(fit.correlation)
    np.testing.assert_allclose(np.diag(corr), 1.0, rtol=1e-12)
    np.testing.assert_allclose(corr, corr.T, atol=1e-12)
    assert fit.minima and fit.minima[0]["loss"] == min(m["loss"] for m in fit.minima)
    assert isinstance(fit.params, rj.RotorParams)
    import matplotlib

    matplotlib.use("Agg")
    fig = rj.plot.fit_figure(fit)
    assert len(fig.axes) == 3
    fig.savefig(tmp_path / "fit.png")


@pytest.mark.slow
def test_near_full_annular_rub_from_a_poor_guess():
    """An asymmetric rotor (Table A2 set 1, kxy = kyy/4, twice the eccentricity) at
    n = 1.5 omega_bar: rubbing on more than half the samples, 2 % probe noise; from kc off
    by a factor 2 and mu = 0.1 the global start finds the optimum."""
    base = rj.presets.asymmetric(1, kxy=2.5e5)
    params = dataclasses.replace(base, e=2 * base.e)
    orbit = rj.synthetic_orbit(
        params, 1.5, revolutions=208, keep=8, samples_per_revolution=64, noise=0.02, seed=3
    )
    assert np.mean(np.hypot(orbit.x, orbit.y) > float(params.delta)) > 0.5
    guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
    fit = rj.identify(orbit, guess, progress=False)
    assert bool(fit.success), fit.reason
    # The truth within 3 standard errors, each capped at 1 % (measured 0.4 % or less) so
    # that a large error bar cannot pass a wrong value; kc's 95 % interval holds it.
    for name in ("kc", "mu"):
        value, err = float(getattr(fit.params, name)), float(fit.stderr[name])
        true = float(getattr(params, name))
        assert err < 0.01 * true and abs(value - true) < 3 * err, name
    low, high = fit.interval("kc")
    assert low < float(params.kc) < high
    assert float(fit.params.kc) == pytest.approx(float(params.kc), rel=0.03)


def test_spectrum_and_poincare_of_a_measured_orbit():
    """An Orbit's spectra and Poincaré section against the closed form: x = A cos(nt) + B,
    y = C sin(2nt) over whole revolutions at a whole number of samples (lines on bins)."""
    n, spr, revs = 300.0, 50, 8
    t = np.arange(spr * revs) * 2 * np.pi / (n * spr) - 0.013
    x = 40e-6 * np.cos(n * t) + 5e-6
    y = 10e-6 * np.sin(2 * n * t)
    orbit = rj.Orbit(t, x, y, n)
    s = rj.spectrum(orbit, window="rectangular")
    order = np.asarray(s.order)
    assert float(s.ux[np.argmin(abs(order - 1))]) == pytest.approx(40e-6, rel=1e-9)
    assert float(s.ux[0]) == pytest.approx(5e-6, rel=1e-9)
    assert float(s.uy[np.argmin(abs(order - 2))]) == pytest.approx(10e-6, rel=1e-9)
    full = rj.full_spectrum(orbit, window="rectangular")
    fo, fa = np.asarray(full.order), np.asarray(full.amplitude)
    # cos = (e^{i} + e^{-i}) / 2: 20 um forward and backward at order 1.
    assert fa[np.argmin(abs(fo - 1))] == pytest.approx(20e-6, rel=1e-9)
    assert fa[np.argmin(abs(fo + 1))] == pytest.approx(20e-6, rel=1e-9)
    # Poincaré points at the keyphasor times t = 2 pi k / n: (A + B, 0).
    points = np.asarray(orbit.poincare)
    assert points.shape == (revs, 2)  # t in [-0.013, 0.154] s: pulses k = 0 .. 7 inside
    np.testing.assert_allclose(points[:, 0], 45e-6, atol=1e-9)
    np.testing.assert_allclose(points[:, 1], 0.0, atol=1e-9)


def test_cli_reads_probe_records(tmp_path):
    from rotorjax._cli import UserError
    from rotorjax._cli._identify import probe_columns, read_orbit

    assert probe_columns("a_um:45,b_um:135") == {"a_um": 45.0, "b_um": 135.0}
    with pytest.raises(Exception, match="COLUMN:DEGREES"):
        probe_columns("a_um=45")
    cols, ref = _closed_form_record()
    path = tmp_path / "rec.csv"
    write_csv(path, cols, comments=["a comment"])
    record = {
        "time": "time_s",
        "probes": {"pa": 30.0, "pb": 110.0},
        "units": "um",
        "keyphasor": "kp",
        "resample": False,
    }
    orbit = read_orbit(path, None, record)
    np.testing.assert_allclose(np.asarray(orbit.x), ref["x"], atol=1e-17)
    with pytest.raises(UserError, match="keyphasor"):
        read_orbit(path, None, dict(record, keyphasor=None))


def test_figures_accept_an_orbit_and_a_fit(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    cols, _ = _closed_form_record()
    orbit = rj.Orbit.from_arrays(
        cols, time="time_s", probes={"pa": 30, "pb": 110}, units="um", keyphasor="kp"
    )
    fig = rj.plot.response_figure(orbit, revolutions=None)
    assert len(fig.axes) == 4
    # The Poincaré panel holds one point a keyphasor pulse.
    assert sum(len(line.get_xdata()) for line in fig.axes[3].get_lines()) == len(orbit.poincare)
    fig.savefig(tmp_path / "orbit.png")


@pytest.fixture(scope="module")
def sym1_records():
    """`sym1` (c = 4820) at 1.54 omega_bar, period 2, 6 revolutions at 32 samples: exact
    and at 1 % noise."""
    params = rj.presets.symmetric(1, c=4820.0)
    options = dict(revolutions=46, keep=6, samples_per_revolution=32, seed=1)
    exact = rj.synthetic_orbit(params, 1.54, noise=0.0, **options)
    noisy = rj.synthetic_orbit(params, 1.54, noise=0.01, **options)
    return params, exact, noisy


def _read_at(orbit, angles, path):
    """`orbit` written by `to_csv` and read back as probes at `angles` (degrees)."""
    orbit.to_csv(path)
    return rj.Orbit.from_csv(path, probes=dict(zip("xy", angles)), speed=orbit.speed)


def test_free_flight_test_against_the_integrator(sym1_records, tmp_path):
    """The free-flight test's closed form (each arc clear of the stator: the matrix
    exponential of the free rotor's linear field from a free state, plus its steady
    response to the imbalance and gravity) against the integrated record: an exact record
    is followed to 1e-9 delta; at 1 % noise the record passes the test, and read at probe
    angles 45 degrees off it fails it."""
    from rotorjax._identify._free_flight import free_flight_verdict
    from rotorjax._identify._verdict import noise_level
    from rotorjax._model._rigid import as_model

    params, exact, noisy = sym1_records
    delta = float(params.delta)
    model = as_model(params)
    verdict = free_flight_verdict(exact, model, 0.0, (0.0, 0.0), noise_level(exact, delta))
    assert verdict["arcs"] >= 4 and verdict["rms"] < 1e-9
    right = free_flight_verdict(noisy, model, 0.0, (0.0, 0.0), noise_level(noisy, delta))
    assert right["ratio"] < right["threshold"]
    misread = _read_at(noisy, (45.0, 135.0), tmp_path / "orbit.csv")
    wrong = free_flight_verdict(misread, model, 0.0, (0.0, 0.0), noise_level(misread, delta))
    assert wrong["ratio"] > wrong["threshold"]


def test_misread_probe_angles_fail_without_shooting(sym1_records, tmp_path):
    """Issue 34 item 10: an `Orbit.to_csv` record (x, y at 0 and 90 degrees) read as probes
    at 45 and 135 degrees turns the orbit 45 degrees against gravity and the keyphasor.
    The record still repeats, so `"auto"` fits it steadily; the fit misses the orbit out
    of contact with any state (the free-flight test), where no contact parameter acts, so the
    multiple-shooting search (before: 70 % of a 371 s run; with `search="global"` the
    widened search too) is not run and the reason names the probe angles."""
    params, _, record = sym1_records
    misread = _read_at(record, (45.0, 135.0), tmp_path / "orbit.csv")
    fit = rj.identify(misread, params, search="guess", max_iterations=20, progress=False)
    assert not bool(fit.success)
    assert fit.method == "periodic" and fit.period > 0
    assert "multiple shooting not run" in fit.reason
    assert "probe angles" in fit.reason and "out of contact" in fit.reason
    assert fit.misfit_ratio > fit.misfit_threshold
