"""`rotorjax demo`, the README's main job: the Fig. 4 case as data and a figure."""

import numpy as np
import xarray as xr

from rotorjax import _cli


def test_demo_writes_the_fig4_period2_data_and_figure(tmp_path, capsys):
    assert _cli.main(["demo", "--revolutions", "200", "--keep", "8", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    data = xr.open_dataset(tmp_path / "fig04_period2.nc")
    assert (tmp_path / "fig04_period2.png").stat().st_size > 10_000
    assert str(tmp_path / "fig04_period2.nc") in printed
    poincare = data["poincare"].values / float(data.attrs["params.delta"])
    assert poincare.shape == (8, 4) and data["waveform"].shape == (8 * 128, 4)
    # Period 2: the return points alternate between two distinct states.
    assert np.max(np.abs(poincare[2:] - poincare[:-2])) < 1e-3
    assert np.min(np.abs(poincare[1:] - poincare[:-1]).max(axis=1)) > 0.1
    np.testing.assert_allclose(data["time"] * float(data["speed"]), data["tau"], rtol=1e-14)
    data.close()
    # `rotorjax plot` redraws the saved response: its four panels and its orbit.
    assert _cli.main(["plot", str(tmp_path / "fig04_period2.nc")]) == 0
    for name in ("response", "orbit"):
        assert (tmp_path / f"fig04_period2_{name}.png").stat().st_size > 10_000


def test_plot_refuses_a_file_it_cannot_read(tmp_path, capsys):
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"not netCDF")
    assert _cli.main(["plot", str(junk)]) == 2
    assert "not a readable netCDF file" in capsys.readouterr().err
