"""Result files: every result type saved and loaded exactly; files that plain xarray reads.

The reference for "exactly" is the in-memory result itself: every array (values, dtype,
shape; NaN where NaN), every static field and every parameter must come back identical,
compared leaf by leaf on the result's pytree, whose structure includes the static fields
and the contact law's type.
"""

import dataclasses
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


def assert_same_law(a, b):
    """Field by field, nested modules included: the same class, and each value of the same
    Python type (a float stays a float, a jax array a jax array) and exactly equal."""
    assert type(a) is type(b)
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, eqx.Module):
            assert_same_law(x, y)
            continue
        assert type(x) is type(y), field.name
        if x is None:
            continue
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape, field.name
        assert np.array_equal(x, y, equal_nan=True), field.name
    assert bool(a == b)


def round_trip(result, tmp_path, name="result.nc"):
    path = rj.save(result, tmp_path / name)
    loaded = rj.load(path)
    assert_same(result, loaded)
    if hasattr(result, "contact"):
        assert_same_law(result.contact, loaded.contact)
    return loaded, path


# Every law of the family: both normal laws, damped or not, with either friction law, and
# the smoothed form of each (tests/test_contact_laws.py checks their forces).
HARD_LAWS = {
    "hard": rj.HardContact(),
    "hertz": rj.HertzContact(exponent=1.3),
    "damped": rj.HardContact(alpha=0.4),
    "damped_hertz": rj.HertzContact(alpha=0.4),
    "slip": rj.HardContact(friction=rj.SlipFriction(radius=0.02)),
    "damped_hertz_slip": rj.HertzContact(
        exponent=1.5, alpha=0.4, friction=rj.SlipFriction(radius=0.02)
    ),
}
LAWS = {
    **HARD_LAWS,
    **{f"smooth_{k}": rj.SmoothContact(width=0.05, law=v) for k, v in HARD_LAWS.items()},
}


@pytest.mark.parametrize("name", list(LAWS))
def test_response_round_trip_with_every_contact_law(name, tmp_path):
    """Each law comes back field by field (nested law and friction included), and
    `rotorjax plot` redraws the file."""
    import matplotlib.pyplot as plt

    from rotorjax._cli import main

    law = LAWS[name]
    response = rj.simulate(
        presets.symmetric(1, c=4820.0),
        RATIO,
        revolutions=3,
        keep=1,
        samples_per_revolution=8,
        contact=law,
    )
    assert bool(response.success)
    loaded, path = round_trip(response, tmp_path, f"{name}.nc")
    assert_same_law(law, loaded.contact)
    with xr.open_dataset(path) as ds:  # readable without rotorjax
        assert ds.attrs["contact.type"] == type(law).__name__
        if isinstance(law, rj.SmoothContact):
            assert ds.attrs["contact.law.type"] == type(law.law).__name__
            assert ds.attrs["contact.width"] == 0.05
        inner = getattr(law, "law", law)
        prefix = "contact.law" if inner is not law else "contact"
        assert ds.attrs[f"{prefix}.friction.type"] == type(inner.friction).__name__
        if isinstance(inner.friction, rj.SlipFriction):
            assert ds.attrs[f"{prefix}.friction.radius"] == 0.02
    assert main(["plot", str(path), "--dpi", "40"]) == 0
    for figure in ("response", "orbit"):
        assert (tmp_path / f"{name}_{figure}.png").stat().st_size > 1000
    plt.close("all")


@pytest.fixture(scope="module")
def batch():
    """A `jax.vmap` of simulate over two speeds whose law fields are arrays, so that the
    batch broadcasts them along `member` too."""
    import jax.numpy as jnp

    return jax.vmap(
        lambda n: rj.simulate(
            presets.symmetric(1, c=4820.0),
            speed=n,
            revolutions=2,
            keep=1,
            samples_per_revolution=8,
            contact=rj.SmoothContact(jnp.asarray(0.05), rj.HertzContact(alpha=jnp.asarray(0.4))),
        ),
    )(jnp.array([500.0, 560.0]))


def test_contact_law_arrays_and_a_law_without_its_fields_entry(batch, tmp_path):
    """Law fields that are arrays (a fitted parameter, a batch's broadcast field) keep their
    dtype, shape and array type; a law block without its `.fields` entry (which `save`
    always writes) is refused, naming the entry."""
    assert np.shape(batch.contact.law.alpha) == (2,)
    round_trip(batch, tmp_path, "batch.nc")
    flat = rj._io.to_xarray(
        rj.simulate(
            presets.symmetric(1, c=4820.0),
            RATIO,
            revolutions=3,
            keep=1,
            samples_per_revolution=8,
            contact=rj.SmoothContact(width=0.05),
        )
    )
    for key in [k for k in flat.attrs if k.startswith("contact.")]:
        del flat.attrs[key]
    flat.attrs.update({"contact.type": "SmoothContact", "contact.width": "0.05"})
    flat.to_netcdf(tmp_path / "flat.nc")
    with pytest.raises(rj._io.FileError, match="attribute contact.fields is missing"):
        rj.load(tmp_path / "flat.nc")


@pytest.fixture(scope="module")
def response():
    # A smoothed contact law, so that the law's type and its field both have to come back.
    return rj.simulate(
        presets.symmetric(1, c=4820.0),
        RATIO,
        revolutions=40,
        keep=8,
        samples_per_revolution=16,
        contact=rj.SmoothContact(width=0.05),
    )


@pytest.fixture(scope="module")
def small_sweep():
    return rj.sweep(
        presets.symmetric(1, c=4820.0),
        "kxy/kyy",
        [0.0, 0.1, 0.2],
        speed_ratio=RATIO,
        revolutions=8,
        keep=2,
        progress=False,
    )


def test_response_round_trip(response, tmp_path):
    loaded, _ = round_trip(response, tmp_path)
    assert isinstance(loaded.contact, rj.SmoothContact) and loaded.contact.width == 0.05


def test_batch_of_responses_round_trip(batch, tmp_path):
    """A `jax.vmap` of simulate stacks every field along `member`."""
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
    # The contact law the members were integrated with is part of the file.
    assert ds.attrs["contact.type"] == "HardContact"
    assert isinstance(loaded.contact, rj.HardContact)
    lines = []
    for sweep in (small_sweep, loaded):
        fig = bifurcation_figure(sweep)
        lines.append([(ln.get_xdata(), ln.get_ydata()) for ln in fig.axes[0].lines])
    assert len(lines[0]) == len(lines[1]) > 0
    for (xa, ya), (xb, yb) in zip(*lines, strict=True):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(ya, yb)


@pytest.mark.slow
def test_failed_member_round_trip(tmp_path):
    """NaN Poincaré points and failure codes of a failed member come back as they were."""
    sweep = rj.sweep(
        presets.symmetric(1, c=4820.0),
        "speed_ratio",
        [1.3, 1.54],
        revolutions=8,
        keep=2,
        max_steps=50,
        progress=False,
    )
    assert not np.any(np.asarray(sweep.success))
    loaded, _ = round_trip(sweep, tmp_path)
    assert np.all(np.isnan(np.asarray(loaded.poincare)))


@pytest.fixture(scope="module")
def branch():
    # The PS1 period doubling between zeta = 0.48 and 0.46 (tests/test_continuation.py):
    # a short branch with one event and one switched-onto child.
    params = presets.symmetric(1, zeta=0.48)
    start = rj.periodic_orbit(params, RATIO).check()

    def c(zeta):
        return 2 * zeta * float(params.m) * float(params.omega_bar)

    branch = rj.continuation(
        params, "c", c(0.48), c(0.46), speed_ratio=RATIO, x0=start.state, max_points=6
    )
    return start, branch


PERIODIC_LAW = rj.SmoothContact(width=0.05, law=rj.HardContact(friction=rj.SlipFriction(0.02)))


@pytest.fixture(scope="module")
def law_orbit(branch):
    """The same orbit with a non-default law (Newton from the hard law's fixed point)."""
    start, _ = branch
    return rj.periodic_orbit(start.params, RATIO, x0=start.state, contact=PERIODIC_LAW).check()


@pytest.mark.slow
def test_periodic_orbit_and_branch_round_trip(branch, law_orbit, tmp_path):
    orbit, branch = branch
    assert_same_law(orbit.contact, rj.HardContact())
    assert_same_law(law_orbit.contact, PERIODIC_LAW)  # periodic_orbit records its law
    round_trip(orbit, tmp_path, "orbit.nc")
    loaded, path = round_trip(law_orbit, tmp_path, "law_orbit.nc")
    with xr.open_dataset(path) as ds:
        assert ds.attrs["contact.law.friction.type"] == "SlipFriction"
    # A file whose field list lacks the law (`save` lists every field) is refused, not read
    # with the constructor's default law.
    lawless = rj._io.to_xarray(law_orbit)
    for key in [k for k in lawless.attrs if k.startswith("contact.")]:
        del lawless.attrs[key]
    fields = json.loads(lawless.attrs["rotorjax.fields"])
    del fields["contact"]
    lawless.attrs["rotorjax.fields"] = json.dumps(fields)
    lawless.to_netcdf(tmp_path / "lawless.nc")
    with pytest.raises(rj._io.FileError, match=r"does not list the field\(s\) \['contact'\]"):
        rj.load(tmp_path / "lawless.nc")
    # Multipliers are complex when a pair is (netCDF has no complex type: re_im axis).
    spiral = eqx.tree_at(lambda o: o.multipliers, orbit, orbit.multipliers * (1 + 0.5j))
    loaded, _ = round_trip(spiral, tmp_path, "spiral.nc")
    assert np.iscomplexobj(np.asarray(loaded.multipliers))
    assert branch.events and branch.children  # nested results are exercised
    assert_same_law(branch.contact, rj.HardContact())
    loaded, path = round_trip(branch, tmp_path, "branch.nc")
    # The events and children are groups of the file, each a dataset of its own.
    event = xr.open_dataset(path, group="events/0")
    assert event.attrs["rotorjax.type"] == "BranchEvent"
    assert event.attrs["kind"] == branch.events[0].kind
    event.close()


@pytest.fixture(scope="module")
def measured():
    return rj.synthetic_orbit(
        presets.symmetric(1, c=4820.0), RATIO, revolutions=54, keep=4, samples_per_revolution=16
    )


def _fit(orbit, **options):
    # A non-default law with a fitted law parameter: Fit.contact holds jax arrays.
    law = rj.HertzContact(exponent=1.2, alpha=0.3, friction=rj.SlipFriction(radius=0.02))
    return rj.identify(
        orbit,
        presets.symmetric(1, c=4820.0),
        ("kc", "contact.alpha"),
        contact=law,
        # One optimiser step of the hard stage alone: the file holds what any fit holds.
        max_iterations=1,
        reseeds=0,
        anneal=(),
        **options,
    )


@pytest.fixture(scope="module")
def fit(measured):
    return measured, _fit(measured)


@pytest.fixture(scope="module")
def guess_fit(measured):
    """The fit of `fit` from the guess alone, without the global search's screening: a
    figure of a fit needs a `Fit`, not where its search started."""
    return measured, _fit(measured, search="guess")


@pytest.mark.slow
def test_fit_and_orbit_round_trip(fit, tmp_path):
    orbit, fit = fit
    assert isinstance(fit.contact, rj.HertzContact) and fit.contact.exponent == 1.2
    assert isinstance(fit.contact.friction, rj.SlipFriction)
    loaded, _ = round_trip(fit, tmp_path, "fit.nc")
    assert loaded.stderr.keys() == fit.stderr.keys()
    assert loaded.value("contact.alpha") == fit.value("contact.alpha")
    round_trip(orbit, tmp_path, "orbit.nc")


@pytest.mark.slow
def test_lyapunov_result_round_trip(tmp_path):
    exponent = rj.lyapunov(
        presets.symmetric(1, c=4820.0), RATIO, revolutions=12, transient=4, tolerance_revolutions=2
    )
    assert np.isfinite(float(exponent.tolerance_error))  # the tolerance check ran
    loaded, path = round_trip(exponent, tmp_path)
    assert float(loaded) == float(exponent)
    assert loaded.uncertainty == exponent.uncertainty and loaded.tolerance_revolutions == 2
    with xr.open_dataset(path) as ds:
        assert ds.exponent.attrs["units"] == "1/revolution"
        assert ds.tolerance_error.attrs["units"] == "1/revolution"
        assert ds.attrs["revolutions"] == 12 and ds.attrs["transient"] == 4
        assert ds.attrs["tolerance_revolutions"] == 2


@pytest.fixture(scope="module")
def grid():
    """A 2 x 2 grid (speed ratio x kxx/kyy) with exponents: too short for physics, long
    enough that every field (exponents, stderr, tolerance error, max radius) is a number."""
    return rj.sweep(
        presets.symmetric(1, c=4820.0),
        {"speed_ratio": [1.3, 1.54], "kxx/kyy": [0.8, 1.0]},
        revolutions=6,
        keep=3,
        lyapunov=True,
        tolerance_revolutions=1,
        progress=False,
    )


def _regime_map_data(sweep):
    from matplotlib.collections import QuadMesh

    from rotorjax.plot import regime_map

    fig = regime_map(sweep)
    data = []
    for ax in fig.axes:
        for mesh in (c for c in ax.collections if isinstance(c, QuadMesh)):
            data.append((np.asarray(mesh.get_array()), np.asarray(mesh.get_coordinates())))
        data.append(([t.get_text() for t in ax.texts], ax.get_xlabel(), ax.get_ylabel()))
    return data


@pytest.mark.slow
def test_grid_sweep_round_trip_draws_the_same_regime_map(grid, tmp_path):
    assert grid.shape == (2, 2) and np.all(np.isfinite(np.asarray(grid.lyapunov_tolerance_error)))
    loaded, path = round_trip(grid, tmp_path, "grid.nc")
    assert loaded.name == ("speed_ratio", "kxx/kyy") and isinstance(loaded.values, tuple)
    np.testing.assert_array_equal(loaded.classification, grid.classification)
    with xr.open_dataset(path) as ds:  # the members' axes are the controls, named and valued
        assert ds.poincare.dims == ("speed_ratio", "kxx_over_kyy", "revolution", "component")
        assert ds.lyapunov.dims == ("speed_ratio", "kxx_over_kyy")
        assert ds.lyapunov.attrs["units"] == "1/revolution" and ds.max_radius.attrs["units"] == "m"
        np.testing.assert_array_equal(ds.speed_ratio.values, [1.3, 1.54])
        np.testing.assert_array_equal(ds.kxx_over_kyy.values, [0.8, 1.0])
        assert ds["params.kxx"].dims == ("speed_ratio", "kxx_over_kyy")
        assert ds.classification.values.tolist() == grid.classification.tolist()
    a, b = _regime_map_data(grid), _regime_map_data(loaded)
    assert len(a) == len(b) >= 4  # two panels: verdicts and exponents
    for x, y in zip(a, b, strict=True):
        if isinstance(x[0], np.ndarray):
            np.testing.assert_array_equal(x[0], y[0])
            np.testing.assert_array_equal(x[1], y[1])
        else:
            assert x == y


@pytest.mark.slow
def test_sweep_with_exponents_round_trip(tmp_path):
    sweep = rj.sweep(
        presets.symmetric(1, c=4820.0),
        "speed_ratio",
        [1.3, 1.54],
        revolutions=6,
        keep=3,
        lyapunov=True,
        progress=False,
    )
    # All three exponent fields present: the exponents and their errors finite, the
    # tolerance error NaN (no tolerance check was asked for); each comes back equal.
    assert np.all(np.isfinite(np.asarray(sweep.lyapunov)))
    assert np.all(np.isfinite(np.asarray(sweep.lyapunov_stderr)))
    assert np.all(np.isnan(np.asarray(sweep.lyapunov_tolerance_error)))
    loaded, path = round_trip(sweep, tmp_path)
    for name in ("lyapunov", "lyapunov_stderr", "lyapunov_tolerance_error"):
        assert np.shape(getattr(loaded, name)) == (2,), name
    np.testing.assert_array_equal(loaded.classification, sweep.classification)
    with xr.open_dataset(path) as ds:
        assert ds.lyapunov.dims == ds.max_radius.dims == ("member",)
        assert ds.lyapunov_stderr.dims == ds.lyapunov_tolerance_error.dims == ("member",)
        assert ds.classification.dims == ("member",)
    # Without exponents the fields are absent, and come back absent.
    plain = rj.sweep(
        presets.symmetric(1, c=4820.0), "speed_ratio", [1.3], revolutions=4, keep=2, progress=False
    )
    loaded, _ = round_trip(plain, tmp_path, "plain.nc")
    assert loaded.lyapunov is None and loaded.lyapunov_stderr is None


@pytest.fixture(scope="module")
def basin_map():
    # A loose period tolerance, so that 6 revolutions already give attractors to store.
    p = presets.symmetric(1, c=4820.0)
    d = float(p.delta)
    return rj.basins(
        p,
        RATIO,
        ux=[0.0, 0.5 * d],
        uy=[-0.5 * d, 0.0, 0.5 * d],
        revolutions=6,
        keep=4,
        period_tol=0.5,
        max_period=2,
    )


def test_basins_round_trip_and_redraw(basin_map, tmp_path):
    import matplotlib.pyplot as plt

    from rotorjax._cli import main

    assert basin_map.attractors  # the tuple of Poincare sets is exercised
    loaded, path = round_trip(basin_map, tmp_path, "basins.nc")
    for a, b in zip(basin_map.attractors, loaded.attractors, strict=True):
        assert type(a) is type(b)  # NumPy arrays come back as NumPy arrays
    assert loaded.fractions() == basin_map.fractions()
    with xr.open_dataset(path) as ds:
        assert ds.labels.dims == ("ux", "uy")
        assert ds["attractors.0"].dims[-1] == "component"
    with xr.open_dataset(path, group="sweep") as ds:
        assert ds.attrs["rotorjax.type"] == "Sweep"
    figures = [rj.plot.basin_figure(b) for b in (basin_map, loaded)]
    meshes = [np.asarray(f.axes[0].collections[0].get_array()) for f in figures]
    np.testing.assert_array_equal(*meshes)
    assert main(["plot", str(path), "--dpi", "40"]) == 0
    assert (tmp_path / "basins_basins.png").stat().st_size > 1000
    plt.close("all")


@pytest.mark.slow
def test_plot_redraws_the_map_of_rotorjax_map(tmp_path):
    """`rotorjax map ... --out DIR` then `rotorjax plot DIR/RUN/map.nc` draws the map."""
    import matplotlib.pyplot as plt

    from rotorjax._cli import main

    argv = [
        "map",
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--x",
        "speed_ratio:1.3:1.54:2",
        "--y",
        "kxx/kyy:0.8:1:2",
        "--revolutions",
        "6",
        "--keep",
        "3",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 0
    (run,) = tmp_path.iterdir()
    loaded = rj.load(run / "map.nc")
    assert loaded.name == ("speed_ratio", "kxx/kyy") and loaded.shape == (2, 2)
    assert main(["plot", str(run / "map.nc"), "--dpi", "40"]) == 0
    assert (run / "map_regime_map.png").stat().st_size > 5_000
    plt.close("all")


@pytest.mark.slow
def test_sweep_with_spectra_round_trip(tmp_path):
    sweep = rj.sweep(
        presets.symmetric(1, c=4820.0),
        "speed_ratio",
        [1.3, 1.54],
        revolutions=8,
        keep=2,
        spectra=True,
        samples_per_revolution=8,
        progress=False,
    )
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
    # A nested module is looked up the same way: a name no known law or friction class has
    # is refused, never imported.
    nested = rj._io.to_xarray(response)
    nested.attrs["contact.law.friction.type"] = "subprocess.Popen"
    nested.to_netcdf(tmp_path / "friction.nc")
    with pytest.raises(ValueError, match="'subprocess.Popen', unknown to this rotorjax"):
        rj.load(tmp_path / "friction.nc")

    class Stranger(eqx.Module):  # no known base: a file could not name it back
        radius: float = 0.01

    odd = eqx.tree_at(lambda r: r.contact.law.friction, response, Stranger())
    with pytest.raises(TypeError, match="cannot save the contact-law module"):
        rj.save(odd, tmp_path / "odd.nc")
    assert not (tmp_path / "odd.nc").exists()
    ds = rj._io.to_xarray(response)
    ds.attrs["rotorjax.type"] = "Popen"
    ds.to_netcdf(tmp_path / "type.nc")
    with pytest.raises(ValueError, match="not a result type"):
        rj.load(tmp_path / "type.nc")
    with pytest.raises(ValueError, match="overwrite"):
        rj.save(response, tmp_path / "clash.nc", attrs={"params.kc": 1.0})
    assert not (tmp_path / "clash.nc").exists()
    fields = json.loads(rj._io.to_xarray(response).attrs["rotorjax.fields"])
    assert set(fields.values()) <= {"params", "contact", "array", "json", "str", "int", "float"}


def test_importing_rotorjax_imports_no_file_format():
    code = (
        "import sys, rotorjax; "
        "print(sorted(m for m in ('xarray', 'netCDF4', 'matplotlib') if m in sys.modules))"
    )
    env = {"PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu", "PATH": ""}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "[]"


def _artist_data(figure):
    """The data of every line, collection and image of a figure's axes, in drawing order."""
    data = []
    for axes in figure.axes:
        data += [np.asarray(line.get_xydata()) for line in axes.get_lines()]
        data += [np.asarray(c.get_offsets()) for c in axes.collections]
        data += [np.asarray(image.get_array()) for image in axes.get_images()]
    return data


def test_every_loaded_result_redraws(
    response, small_sweep, branch, guess_fit, law_orbit, tmp_path, monkeypatch
):
    """`rotorjax plot FILE` draws, from the file, the figures that fit each result, with
    the data the API draws from the result itself."""
    import matplotlib.figure
    import matplotlib.pyplot as plt

    from rotorjax._cli import main
    from rotorjax.plot import redraw

    orbit, branch = branch
    measured, fit = guess_fit
    expected = {
        "response": ["response", "orbit"],
        "sweep": ["bifurcation_ux", "bifurcation_uy"],
        "branch": ["branches"],
        "periodic": ["orbit"],
        "law_periodic": ["orbit"],
        "fit": ["orbit"],
        "measured": ["orbit"],
    }
    results = {
        "response": response,
        "sweep": small_sweep,
        "branch": branch,
        "periodic": orbit,
        "law_periodic": law_orbit,
        "fit": fit,
        "measured": measured,
    }
    # What the command draws, caught as it saves each figure.
    drawn = {}
    save = matplotlib.figure.Figure.savefig

    def catch(figure, target, **kwargs):
        drawn[Path(target).stem] = _artist_data(figure)
        return save(figure, target, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", catch)
    for stem, result in results.items():
        path = rj.save(result, tmp_path / f"{stem}.nc")
        delta = float(fit.params.delta) if stem == "measured" else None
        extra = ["--delta", repr(delta)] if stem == "measured" else []
        assert main(["plot", str(path), "--dpi", "40", *extra]) == 0
        # The figures from the file hold the data that the API draws from the result in
        # memory (`plot.redraw`, plotting functions of `rotorjax.plot`): equal.
        figures = redraw(result, delta=delta)
        assert sorted(figures) == sorted(expected[stem])
        for name, figure in figures.items():
            assert (tmp_path / f"{stem}_{name}.png").stat().st_size > 1000
            ours, theirs = drawn[f"{stem}_{name}"], _artist_data(figure)
            assert len(ours) == len(theirs) > 0, (stem, name)
            for a, b in zip(ours, theirs):
                np.testing.assert_array_equal(a, b, err_msg=f"{stem} {name}")
        plt.close("all")
    # A measured orbit has no clearance of its own: the command says so.
    assert main(["plot", str(tmp_path / "measured.nc")]) == 2


def test_loaded_periodic_orbit_redraws_with_its_own_law(law_orbit, tmp_path):
    """The redrawn orbit is integrated with the law in the file: it equals the orbit
    simulated with that law and differs from the paper's law's from the same state."""
    import matplotlib.pyplot as plt

    from rotorjax.plot import orbit_figure, redraw

    loaded = rj.load(rj.save(law_orbit, tmp_path / "orbit.nc"))

    def lines(fig):
        return [np.column_stack([ln.get_xdata(), ln.get_ydata()]) for ln in fig.axes[0].lines]

    drawn = lines(redraw(loaded)["orbit"])
    for law, same in ((PERIODIC_LAW, True), (rj.HardContact(), False)):
        expected = lines(
            orbit_figure(
                rj.simulate(
                    law_orbit.params,
                    speed=law_orbit.speed,
                    x0=law_orbit.state,
                    revolutions=1,
                    keep=1,
                    contact=law,
                )
            )
        )
        assert len(drawn) == len(expected) > 0
        equal = all(
            a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            for a, b in zip(drawn, expected, strict=True)
        )
        assert equal is same
    plt.close("all")
