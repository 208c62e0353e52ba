"""Figures render under Agg and carry the paper's artists; the simulate CLI writes its files."""

import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr
from matplotlib.lines import Line2D

import rotorjax
from rotorjax import presets
from rotorjax._cli import main
from rotorjax.plot import gravity_figure, response_figure


@pytest.fixture(scope="module")
def period2():
    # The sizes of `rotorjax simulate`'s defaults (test_cli_simulate_writes_data_and_figure):
    # one compiled solve for both.
    params = presets.symmetric(1, c=4820.0)
    response = rotorjax.simulate(params, 1.54, revolutions=300, keep=8, samples_per_revolution=128)
    return response.check()


def _lines(ax):
    return [a for a in ax.get_children() if isinstance(a, Line2D)]


@pytest.mark.parametrize("full", [False, True])
def test_response_figure_has_the_four_panels(period2, full):
    fig = response_figure(period2, full=full, classification="P2")
    try:
        axes = fig.axes
        assert len(axes) == 4
        waveform, orbit, spectrum, section = axes
        # (a) the contact threshold r / delta = 1.
        assert any(np.allclose(line.get_ydata(), 1.0) for line in _lines(waveform))
        # (b) the clearance circle (radius 1 in units of delta) and the 8 Poincaré points.
        assert any(
            np.allclose(np.hypot(line.get_xdata(), line.get_ydata()), 1.0) for line in _lines(orbit)
        )
        points = [line for line in _lines(orbit) if line.get_marker() == "o"]
        assert [len(line.get_xdata()) for line in points] == [8]
        # (c) log amplitude; the full spectrum shows backward whirl (negative orders).
        assert spectrum.get_yscale() == "log"
        orders = np.concatenate([line.get_xdata() for line in _lines(spectrum)])
        assert (orders.min() < 0) == full
        assert orders.max() <= 5.0
        # (d) the section's points.
        assert sum(len(line.get_xdata()) for line in _lines(section)) == 8
        for ax in axes:
            assert "(" in ax.get_xlabel() and "(" in ax.get_ylabel()  # units
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                # Subscripts typeset with mathtext ($u_x$), never a literal underscore.
                assert "_" not in re.sub(r"\$[^$]*\$", "", label), label
        assert "P2" in fig._suptitle.get_text()
        fig.canvas.draw()
    finally:
        plt.close(fig)


def test_response_figure_rejects_bad_arguments(period2):
    with pytest.raises(ValueError, match="coordinate"):
        response_figure(period2, coordinate="z")
    with pytest.raises(ValueError, match="revolutions"):
        response_figure(period2, revolutions=0)


def test_gravity_figure_marks_the_threshold():
    params = presets.symmetric(2, c=4685.2, e=0.8e-4)
    fig = gravity_figure(params)
    try:
        (ax,) = fig.axes
        assert ax.get_yscale() == "log"
        threshold = float(rotorjax.gravity_threshold(params))
        assert any(np.allclose(line.get_xdata(), threshold) for line in _lines(ax))
        labels = [line.get_label() for line in _lines(ax)]
        assert any("g / n²" in label for label in labels)
        assert "(" in ax.get_xlabel() and "(m)" in ax.get_ylabel()
        fig.canvas.draw()
    finally:
        plt.close(fig)


def test_cli_simulate_writes_data_and_figure(tmp_path, capsys):
    code = main(
        [
            "simulate",
            "--preset",
            "sym1",
            "--set",
            "c=3943.6",
            "--speed-ratio",
            "1.54",
            "--revolutions",
            "300",
            "--keep",
            "8",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert ": P1" in out
    run = tmp_path / "sym1_c3943.6_ratio1.54"
    response = rotorjax.load(run / "response.nc")
    assert response.waveform.shape == (8 * 128, 4)
    assert float(response.params.c) == 3943.6
    with xr.open_dataset(run / "response.nc") as data:  # plain xarray: the verdict, the units
        assert data.attrs["classification"] == "P1" and data.attrs["period"] == 1
        assert data.waveform.attrs["units"] == "m"
    assert (run / "response.png").stat().st_size > 10_000


def test_cli_simulate_reports_bad_input(tmp_path, capsys):
    code = main(["simulate", "--preset", "sym9", "--speed-ratio", "1.5", "--out", str(tmp_path)])
    assert code == 2
    assert "sym9" in capsys.readouterr().err


def test_orbit_figure_marks_clearance_contact_and_keyphasor(period2):
    """The keyphasor dots are the Poincaré points; the rubbed arcs lie on the clearance
    circle (drawn just outside it) in the directions of the samples with r > delta."""
    from rotorjax.plot import orbit_figure

    delta = float(period2.params.delta)
    fig = orbit_figure(period2, revolutions=4)
    try:
        ax = fig.axes[0]
        lines = {line.get_label(): line for line in _lines(ax)}
        circle = lines["clearance"]
        np.testing.assert_allclose(np.hypot(circle.get_xdata(), circle.get_ydata()), 1.0)
        dots = lines["keyphasor"]
        poincare = np.asarray(period2.poincare)[-4:] / delta
        np.testing.assert_array_equal(dots.get_xdata(), poincare[:, 0])
        np.testing.assert_array_equal(dots.get_ydata(), poincare[:, 2])
        ux, uy = np.asarray(period2.ux) / delta, np.asarray(period2.uy) / delta
        rubbing = np.hypot(ux, uy) > 1.0
        assert rubbing.any()  # Fig. 4 rubs
        contact = lines["in contact"]
        assert np.all(np.hypot(contact.get_xdata(), contact.get_ydata()) > 1.0)
        arc = lines["rubbed arc"]
        ax_, ay_ = arc.get_xdata(), arc.get_ydata()
        finite = np.isfinite(ax_)
        np.testing.assert_allclose(np.hypot(ax_[finite], ay_[finite]), 1.04)
        # Every contact sample's direction is covered by an arc (to the 2-degree padding).
        arc_angles = np.arctan2(ay_[finite], ax_[finite])
        for angle in np.arctan2(contact.get_ydata(), contact.get_xdata()):
            assert np.min(np.abs(np.angle(np.exp(1j * (arc_angles - angle))))) < np.radians(1.0)
        assert ax.get_xlabel() == r"$u_x/\delta$ (–)" and ax.get_ylabel() == r"$u_y/\delta$ (–)"
        fig.canvas.draw()
    finally:
        plt.close(fig)


def test_orbit_figure_of_a_measured_orbit_needs_the_clearance():
    from rotorjax.plot import orbit_figure

    params = presets.symmetric(1, c=4820.0)
    speed = float(params.speed(1.54))
    t = np.arange(0, 4 * 2 * np.pi / speed, 2 * np.pi / speed / 64)
    radius = 1.1 * float(params.delta)
    orbit = rotorjax.Orbit(t, radius * np.cos(speed * t), radius * np.sin(speed * t), speed)
    with pytest.raises(ValueError, match="delta"):
        orbit_figure(orbit)
    fig = orbit_figure(orbit, delta=float(params.delta))
    try:
        lines = {line.get_label(): line for line in _lines(fig.axes[0])}
        # A synchronous circular whirl: one keyphasor position, once per revolution.
        dots = lines["keyphasor"]
        assert len(dots.get_xdata()) == 4
        np.testing.assert_allclose(dots.get_xdata(), 1.1, rtol=1e-9)
        np.testing.assert_allclose(dots.get_ydata(), 0.0, atol=1e-9)
        assert "rubbed arc" in lines  # r = 1.1 delta all the way round
    finally:
        plt.close(fig)


@pytest.fixture(scope="module")
def ps1_speed_sweep():
    """PS1 at c = 4820 N s/m (Fig. 4's damping), n / omega_bar 1.3-1.8, with spectra."""
    return rotorjax.sweep(
        presets.symmetric(1, c=4820.0),
        "speed_ratio",
        np.linspace(1.3, 1.8, 6),
        revolutions=150,
        keep=16,
        spectra=True,
        progress=False,
    )


@pytest.mark.slow
def test_sweep_spectra_are_the_full_spectra_of_the_members(ps1_speed_sweep):
    """Keeping spectra changes the Poincaré points of the periodic members by no more than
    rounding carried on by the steps (the extra waveform samples are dense output, not
    steps), and a member's spectrum is `full_spectrum` of the same solve run through
    `simulate` (to the sweep/simulate agreement)."""
    sweep = ps1_speed_sweep
    plain = rotorjax.sweep(
        presets.symmetric(1, c=4820.0),
        "speed_ratio",
        np.linspace(1.3, 1.8, 6),
        revolutions=150,
        keep=16,
        progress=False,
    )
    # The two programs round the kink control's arithmetic differently in the last bit
    # now and then; on the members without a period (n = 1.7, 1.8) that bit grows
    # without bound. Measured on the periodic ones: at most 3.9e-8 delta; bound 1e-6.
    delta = float(plain.params.delta[0])
    periodic = rotorjax.poincare_period(plain.poincare, np.asarray(plain.params.delta)) > 0
    assert periodic.sum() == 4
    apart = np.abs(np.asarray(sweep.poincare - plain.poincare)).max(axis=(1, 2))
    assert apart[periodic].max() < 1e-6 * delta
    assert plain.spectrum is None and sweep.spectrum.shape == (6, 16 * 32)
    response = rotorjax.simulate(
        presets.symmetric(1, c=4820.0),
        float(sweep.values[2]),
        revolutions=150,
        keep=16,
        samples_per_revolution=32,
        solver=rotorjax.UnrolledTsit5(),
    )
    full = rotorjax.full_spectrum(response)
    np.testing.assert_array_equal(full.order, sweep.order)
    delta = float(response.params.delta)
    assert np.max(np.abs(np.asarray(full.amplitude) - np.asarray(sweep.spectrum[2]))) < 2e-6 * delta
    with pytest.raises(ValueError, match="only with spectra=True"):
        rotorjax.sweep(
            presets.symmetric(1, c=4820.0),
            "speed_ratio",
            [1.5],
            revolutions=2,
            keep=1,
            samples_per_revolution=16,
            progress=False,
        )


def test_cascade_shows_the_half_order_line_where_the_sweep_is_period_2(ps1_speed_sweep):
    """Fig. 4's period-2 response has a line at half the shaft speed: the cascade shows it
    on exactly the members whose Poincaré points have period 2, and not on the P1 ones.
    Measured: the 0.5-order line is 0.12-0.17 of the synchronous one on the P2 members,
    below 3e-8 on the P1 members (bounds 1e-2 and 1e-5)."""
    from rotorjax.plot import cascade_figure

    sweep = ps1_speed_sweep
    period = rotorjax.poincare_period(sweep.poincare, np.asarray(sweep.params.delta))
    p2, p1 = period == 2, period == 1
    assert p2.any() and p1.any()  # the sweep crosses Fig. 4's period-2 window
    order = np.asarray(sweep.order)
    half, one = np.argmin(np.abs(order - 0.5)), np.argmin(np.abs(order - 1.0))
    assert order[half] == 0.5 and order[one] == 1.0
    amplitude = np.asarray(sweep.spectrum)
    line = amplitude[:, half] / amplitude[:, one]
    assert np.all(line[p2] > 1e-2) and np.all(line[p1] < 1e-5)
    # A peak: the Hann window spreads a line over +-1 bin, so two bins away is the floor.
    assert np.all(amplitude[p2, half] > 100 * amplitude[p2][:, [half - 2, half + 2]].max(axis=1))
    fig = cascade_figure(sweep, style="map")
    try:
        mesh = fig.axes[0].collections[0]
        cells = np.asarray(mesh.get_array()).reshape(6, -1)  # rows: members by speed
        shown = order[(np.abs(order) <= 3.0) & (order != 0)]
        column = np.argmin(np.abs(shown - 0.5))
        speeds = np.argsort(np.asarray(sweep.speed))
        drawn = cells[:, column]  # log10 amplitude in micrometres, in speed order
        assert np.all(drawn[p2[speeds]] > drawn[p1[speeds]].max() + 3)  # > 3 decades above
        assert "orders" in fig.axes[0].get_xlabel()
    finally:
        plt.close(fig)
    for frequency_unit, speed_unit in (("Hz", "rpm"), ("cpm", "rad/s")):
        fig = cascade_figure(sweep, frequency_unit=frequency_unit, speed_unit=speed_unit)
        try:
            # The synchronous peak of the slowest (P1) member sits at n / (2 pi) Hz (x 60
            # in cpm), on the trace drawn lowest.
            n = float(np.min(sweep.speed))
            scale = 1.0 if frequency_unit == "Hz" else 60.0
            traces = [line for line in _lines(fig.axes[0]) if len(line.get_xdata()) > 10]
            assert len(traces) == 6
            lowest = min(traces, key=lambda line: np.min(line.get_ydata()))
            peak = lowest.get_xdata()[np.argmax(lowest.get_ydata())]
            assert peak == pytest.approx(scale * n / (2 * np.pi), rel=1e-12)
            fig.canvas.draw()
        finally:
            plt.close(fig)
    with pytest.raises(ValueError, match="frequency_unit"):
        cascade_figure(sweep, frequency_unit="rpm")
