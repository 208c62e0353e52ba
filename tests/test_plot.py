"""Figures render under Agg and carry the paper's artists; the simulate CLI writes its files."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.lines import Line2D

import rotorjax
from rotorjax import presets
from rotorjax._cli import main
from rotorjax.plot import gravity_figure, response_figure


@pytest.fixture(scope="module")
def period2():
    params = presets.symmetric(1, c=4820.0)
    return rotorjax.simulate(params, 1.54, revolutions=300, keep=8, samples_per_revolution=32).check()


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
            np.allclose(np.hypot(line.get_xdata(), line.get_ydata()), 1.0)
            for line in _lines(orbit)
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
        ["simulate", "--preset", "sym1", "--c", "3943.6", "--speed-ratio", "1.54",
         "--periods", "300", "--keep", "8", "--out", str(tmp_path)]
    )  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    assert ": P1" in out
    data = np.load(tmp_path / "sym1_n1.54.npz")
    assert data["waveform"].shape == (8 * 128, 4)
    assert str(data["classification"]) == "P1"
    assert float(data["c"]) == 3943.6
    assert (tmp_path / "sym1_n1.54.png").stat().st_size > 10_000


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
