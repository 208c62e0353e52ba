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
    response = rotorjax.simulate(params, 1.54, revolutions=300, keep=8, samples_per_revolution=32)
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
        ["simulate", "--preset", "sym1", "--set", "c=3943.6", "--speed-ratio", "1.54",
         "--revolutions", "300", "--keep", "8", "--out", str(tmp_path)]
    )  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    assert ": P1" in out
    run = tmp_path / "sym1_c3943.6_ratio1.54"
    data = np.load(run / "response.npz")
    assert data["waveform"].shape == (8 * 128, 4)
    assert str(data["classification"]) == "P1"
    assert float(data["c"]) == 3943.6
    assert (run / "response.png").stat().st_size > 10_000


def test_cli_simulate_reports_bad_input(tmp_path, capsys):
    code = main(["simulate", "--preset", "sym9", "--speed-ratio", "1.5", "--out", str(tmp_path)])
    assert code == 2
    assert "sym9" in capsys.readouterr().err
