"""Result files: every result type saved and loaded exactly; files that plain xarray reads.

The reference for "exactly" is the in-memory result itself: every array (values, dtype,
shape; NaN where NaN), every static field and every parameter must come back identical,
compared leaf by leaf on the result's pytree, whose structure includes the static fields
and the contact law's type.
"""

import json
import subprocess
import sys
from pathlib import Path

import equinox as eqx
import jax
import numpy as np
import pytest
import xarray as xr

import rotorjax as rj
from rotorjax import presets

ROOT = Path(__file__).resolve().parents[1]
RATIO = 1.54


def assert_same(a, b):
    assert type(a) is type(b)
    leaves_a, tree_a = jax.tree.flatten(a)
    leaves_b, tree_b = jax.tree.flatten(b)
    assert tree_a == tree_b  # static fields, contact type, nested structure
    for x, y in zip(leaves_a, leaves_b, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y, equal_nan=True)


def round_trip(result, tmp_path, name="result.nc"):
    path = rj.save(result, tmp_path / name)
    loaded = rj.load(path)
    assert_same(result, loaded)
    return loaded, path


@pytest.fixture(scope="module")
def response():
    # A smoothed contact law, so that the law's type and its field both have to come back.
    return rj.simulate(presets.symmetric(1, c=4820.0), RATIO, revolutions=40, keep=8,
                       samples_per_revolution=16, contact=rj.SmoothContact(width=0.05))  # fmt: skip


@pytest.fixture(scope="module")
def small_sweep():
    return rj.sweep(presets.symmetric(1, c=4820.0), "kxy/kyy", [0.0, 0.1, 0.2],
                    speed_ratio=RATIO, revolutions=8, keep=2, progress=False)  # fmt: skip


def test_response_round_trip(response, tmp_path):
    loaded, _ = round_trip(response, tmp_path)
    assert isinstance(loaded.contact, rj.SmoothContact) and loaded.contact.width == 0.05


def test_batch_of_responses_round_trip(tmp_path):
    """A `jax.vmap` of simulate stacks every field along `member`."""
    params = presets.symmetric(1, c=4820.0)
    batch = jax.vmap(lambda n: rj.simulate(params, speed=n, revolutions=20, keep=4,
                                           samples_per_revolution=8))(jax.numpy.array([500.0, 560.0]))
    _, path = round_trip(batch, tmp_path)
    with xr.open_dataset(path) as ds:
        assert ds.waveform.dims == ("member", "tau_index", "component")
        assert ds.speed.dims == ("member",) and ds.time.dims == ("member", "tau_index")


def test_sweep_round_trip_draws_the_same_bifurcation_figure(small_sweep, tmp_path):
    from rotorjax.plot import bifurcation_figure

    loaded, _ = round_trip(small_sweep, tmp_path)
    # Members differ in kxy: it is a variable along `member`, the rest are attributes.
    ds = small_sweep.to_xarray()
    assert ds["params.kxy"].dims == ("member",) and "params.kxx" in ds.attrs
    lines = []
    for sweep in (small_sweep, loaded):
        fig = bifurcation_figure(sweep)
        lines.append([(ln.get_xdata(), ln.get_ydata()) for ln in fig.axes[0].lines])
    assert len(lines[0]) == len(lines[1]) > 0
    for (xa, ya), (xb, yb) in zip(*lines, strict=True):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)


def test_failed_member_round_trip(tmp_path):
    """NaN Poincaré points and failure codes of a failed member come back as they were."""
    sweep = rj.sweep(presets.symmetric(1, c=4820.0), "speed_ratio", [1.3, 1.54], revolutions=8,
                     keep=2, max_steps=50, progress=False)  # fmt: skip
    assert not np.any(np.asarray(sweep.success))
    loaded, _ = round_trip(sweep, tmp_path)
    assert np.all(np.isnan(np.asarray(loaded.poincare)))


@pytest.fixture(scope="module")
def branch():
    # The PS1 period doubling between zeta = 0.48 and 0.46 (tests/test_continuation.py):
    # a short branch with one event and one switched-onto child.
    params = presets.symmetric(1, zeta=0.48)
    start = rj.periodic_orbit(params, RATIO).check()
    c = lambda zeta: 2 * zeta * float(params.m) * float(params.omega_bar)
    branch = rj.continuation(params, "c", c(0.48), c(0.46), speed_ratio=RATIO,
                             guess=start.state, max_points=6)  # fmt: skip
    return start, branch


def test_periodic_orbit_and_branch_round_trip(branch, tmp_path):
    orbit, branch = branch
    round_trip(orbit, tmp_path, "orbit.nc")
    # Multipliers are complex when a pair is (netCDF has no complex type: re_im axis).
    spiral = eqx.tree_at(lambda o: o.multipliers, orbit, orbit.multipliers * (1 + 0.5j))
    loaded, _ = round_trip(spiral, tmp_path, "spiral.nc")
    assert np.iscomplexobj(np.asarray(loaded.multipliers))
    assert branch.events and branch.children  # nested results are exercised
    loaded, path = round_trip(branch, tmp_path, "branch.nc")
    # The events and children are groups of the file, each a dataset of its own.
    event = xr.open_dataset(path, group="events/0")
    assert event.attrs["rotorjax.type"] == "BranchEvent"
    assert event.attrs["kind"] == branch.events[0].kind
    event.close()


@pytest.fixture(scope="module")
def fit():
    params = presets.symmetric(1, c=4820.0)
    orbit = rj.synthetic_orbit(params, RATIO, revolutions=54, keep=4, samples_per_revolution=16)
    return orbit, rj.identify(orbit, params, ("kc",), max_iterations=3, reseeds=0,
                              anneal=(0.05,))  # fmt: skip


def test_fit_and_orbit_round_trip(fit, tmp_path):
    orbit, fit = fit
    loaded, _ = round_trip(fit, tmp_path, "fit.nc")
    assert loaded.stderr.keys() == fit.stderr.keys()
    round_trip(orbit, tmp_path, "orbit.nc")


def test_lyapunov_result_round_trip(tmp_path):
    exponent = rj.lyapunov(presets.symmetric(1, c=4820.0), RATIO, revolutions=12, transient=4)
    loaded, path = round_trip(exponent, tmp_path)
    assert float(loaded) == float(exponent)
    with xr.open_dataset(path) as ds:
        assert ds.exponent.attrs["units"] == "1/revolution"
        assert ds.attrs["revolutions"] == 12 and ds.attrs["transient"] == 4


def test_sweep_with_spectra_round_trip(tmp_path):
    sweep = rj.sweep(presets.symmetric(1, c=4820.0), "speed_ratio", [1.3, 1.54], revolutions=8,
                     keep=2, spectra=True, samples_per_revolution=8, progress=False)  # fmt: skip
    _, path = round_trip(sweep, tmp_path)
    with xr.open_dataset(path) as ds:
        assert ds.spectrum.dims == ("member", "order") and ds.order.attrs["units"] == "1"
        np.testing.assert_array_equal(ds.order.values, np.asarray(sweep.order))


def test_files_open_in_plain_xarray_with_units(response, small_sweep, tmp_path):
    path = rj.save(response, tmp_path / "response.nc")
    with xr.open_dataset(path) as ds:  # no engine, no rotorjax
        assert ds.waveform.dims == ("tau", "component")
        assert list(ds.component.values) == ["ux", "ux'", "uy", "uy'"]
        assert ds.tau.attrs["units"] == "rad" and ds.time.attrs["units"] == "s"
        assert ds.waveform.attrs["units"] == "m" and ds.speed.attrs["units"] == "rad/s"
        np.testing.assert_array_equal(ds.time.values, np.asarray(response.t))
        assert list(ds.revolution.values) == list(range(32, 40))
        assert ds.attrs["params.kc"] == float(response.params.kc)
        assert "kc: N/m" in ds.attrs["parameter_units"]
        assert ds.attrs["contact.type"] == "SmoothContact"
        # The solver settings: tolerances, step budget per revolution, the solver.
        assert ds.attrs["rtol"] == 1e-9 and ds.attrs["atol"] == 1e-13
        assert ds.attrs["max_steps"] == 4000 and ds.attrs["solver"].startswith("Tsit5")
        assert ds.success.dtype == bool
    path = rj.save(small_sweep, tmp_path / "sweep.nc")
    with xr.open_dataset(path) as ds:
        assert ds.poincare.dims == ("member", "revolution", "component")
        assert ds.attrs["name"] == "kxy/kyy" and ds.attrs["solver"] == "UnrolledTsit5()"
        np.testing.assert_array_equal(ds["values"].values, [0.0, 0.1, 0.2])
        assert ds.speed.attrs["units"] == "rad/s"


def test_load_refuses_what_it_cannot_trust(response, tmp_path):
    plain = tmp_path / "plain.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(plain)
    with pytest.raises(ValueError, match="not a rotorjax result file"):
        rj.load(plain)
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"\x80\x04\x95 a pickle, not a netCDF file")
    with pytest.raises(ValueError, match="not a readable netCDF file"):
        rj.load(junk)
    ds = rj._io.to_xarray(response)
    ds.attrs["contact.type"] = "os.system"
    ds.to_netcdf(tmp_path / "law.nc")
    with pytest.raises(ValueError, match="unknown to this rotorjax"):
        rj.load(tmp_path / "law.nc")
    ds = rj._io.to_xarray(response)
    ds.attrs["rotorjax.type"] = "Popen"
    ds.to_netcdf(tmp_path / "type.nc")
    with pytest.raises(TypeError, match="not a result type"):
        rj.load(tmp_path / "type.nc")
    with pytest.raises(ValueError, match="overwrite"):
        rj.save(response, tmp_path / "clash.nc", attrs={"params.kc": 1.0})
    assert not (tmp_path / "clash.nc").exists()
    fields = json.loads(rj._io.to_xarray(response).attrs["rotorjax.fields"])
    assert set(fields.values()) <= {"params", "contact", "array", "json", "str", "int", "float"}


def test_importing_rotorjax_imports_no_file_format():
    code = ("import sys, rotorjax; "
            "print(sorted(m for m in ('xarray', 'netCDF4', 'matplotlib') if m in sys.modules))")
    env = {"PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu", "PATH": ""}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=env)  # fmt: skip
    assert out.stdout.strip() == "[]"


def test_every_loaded_result_redraws(response, small_sweep, branch, fit, tmp_path):
    """`rotorjax plot FILE` draws, from the file, the figures that fit each result."""
    import matplotlib.pyplot as plt

    from rotorjax._cli import main

    orbit, branch = branch
    measured, fit = fit
    expected = {"response": ["response", "orbit"], "sweep": ["bifurcation_ux", "bifurcation_uy"],
                "branch": ["branches"], "periodic": ["orbit"], "fit": ["orbit"],
                "measured": ["orbit"]}  # fmt: skip
    results = {"response": response, "sweep": small_sweep, "branch": branch,
               "periodic": orbit, "fit": fit, "measured": measured}  # fmt: skip
    for stem, result in results.items():
        path = rj.save(result, tmp_path / f"{stem}.nc")
        extra = ["--delta", repr(float(fit.params.delta))] if stem == "measured" else []
        assert main(["plot", str(path), "--dpi", "40", *extra]) == 0
        for name in expected[stem]:
            assert (tmp_path / f"{stem}_{name}.png").stat().st_size > 1000
        plt.close("all")
    # A measured orbit has no clearance of its own: the command says so.
    assert main(["plot", str(tmp_path / "measured.nc")]) == 2
