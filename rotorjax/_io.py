r"""Result files: every result as a self-describing `xarray.Dataset`, saved as netCDF.

`to_xarray(result)` lays a result out with named dimensions, coordinates (`revolution`,
`tau`, `time`, the control values of a sweep), a `units` attribute on every variable, and
the full parameter set, the contact law and the solver settings as attributes, so that a
file opened in plain xarray (or `ncdump`, or any netCDF reader) explains itself.
`save(result, path)` writes that dataset as netCDF-4; `load(path)` rebuilds the result
object bit for bit, so that every `rotorjax.plot` figure can be redrawn from a file.

**How a result is laid out.** A result is an `equinox.Module`; each of its fields is stored
by what it holds:

- arrays: a variable of the same name, with the dimensions that the type's layout names
  (`register`); extra leading axes (a batch of responses) get the dimension `member`.
  Complex arrays get a trailing dimension `re_im` (netCDF has no complex type), booleans
  are stored as bytes and restored as booleans (xarray's convention);
- `RotorParams`: one attribute per field (`params.kc = 1e7`, units in
  `parameter_units`); for a batch of members the fields that differ between members are
  variables along `member`, the rest attributes;
- a contact law: its class name (`contact.type = "SmoothContact"`) and fields;
- strings and numbers: attributes of their own type; tuples, dicts, None, booleans:
  attributes holding JSON (netCDF has no type for them);
- nested results (the events and children of a `Branch`): groups of the file
  (`events/0`, `children/1`, ...), each laid out the same way.

The attribute `rotorjax.fields` lists every field with how it was stored; `load` reads
exactly those back and constructs the result with them. Loading never unpickles and never
runs code from the file: types are looked up by name among the registered result types
and the subclasses of `AbstractContact`, values are numbers, strings and JSON.

**Why netCDF4-python (engine "netcdf4") and not h5netcdf.** xarray writes netCDF-4
through either; the files are the same format (HDF5 underneath) and each reads the
other's (`benchmarks/files.py` checks both ways). netCDF4-python wrote and read a
sweep-sized result several times faster than h5netcdf in every run measured
(the numbers are in that benchmark's section of docs/benchmarks.md). It is the binding of
Unidata's reference netCDF-C library, which every netCDF tool (ncdump, Panoply, MATLAB's
ncread) is built on, and xarray's default engine, so `xarray.open_dataset(path)` with no
arguments reads these files through the library that wrote them. Its wheels (Linux,
macOS, Windows) carry netCDF-C and HDF5. The files stay strict netCDF-4 (complex arrays
split, booleans as bytes).

**Adding a result type.** Call `register(MyResult, dims={...}, units={...})` next to the
others below; fields not named in `dims` get dimensions of their own (`field_0`, ...).
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
from collections.abc import Callable
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractContact
from ._params import RotorParams

ENGINE = "netcdf4"
FORMAT = "rotorjax-result"
FORMAT_VERSION = 1
STATE = ("ux", "ux'", "uy", "uy'")
"""Labels of the state coordinate: displacements (m) and their derivatives d/dtau (m)."""

PARAM_UNITS = {
    "m": "kg", "kxx": "N/m", "kyy": "N/m", "kxy": "N/m", "c": "N s/m", "e": "m",
    "delta": "m", "mu": "1", "kc": "N/m", "g": "m/s^2",
}  # fmt: skip
PARAM_NAMES = {
    "m": "rotor mass", "kxx": "direct support stiffness in x",
    "kyy": "direct support stiffness in y", "kxy": "cross-coupling support stiffness",
    "c": "viscous damping", "e": "mass eccentricity", "delta": "radial clearance",
    "mu": "Coulomb friction coefficient", "kc": "contact stiffness",
    "g": "gravitational acceleration (in -y)",
}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Layout:
    """How one result type is laid out in a dataset.

    - `dims`: field name -> the dimension names of its trailing axes.
    - `units`, `long_names`: field name -> the `units` and `long_name` attributes.
    - `coords`: fields made coordinates rather than data variables.
    - `derived`: a function of the result giving extra coordinates
      `{name: (dims, values, attrs)}` (time in s, revolution numbers); they are for the
      reader and are not read back.
    """

    dims: dict = dataclasses.field(default_factory=dict)
    units: dict = dataclasses.field(default_factory=dict)
    long_names: dict = dataclasses.field(default_factory=dict)
    coords: tuple = ()
    derived: Callable | None = None


_LAYOUTS: dict[str, tuple[type, Layout]] = {}


def register(cls: type, **layout) -> None:
    """Make `cls` (an `equinox.Module` result type) savable and loadable.

    **Arguments:** `cls`, and the fields of a `Layout` (`dims`, `units`, `long_names`,
    `coords`, `derived`) as keywords.
    """
    _LAYOUTS[cls.__name__] = (cls, Layout(**layout))


def _contact_types() -> dict[str, type]:
    found, todo = {}, [AbstractContact]
    while todo:
        for sub in todo.pop().__subclasses__():
            found[sub.__name__] = sub
            todo.append(sub)
    return found


def _json(value) -> str:
    def plain(v):
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, (jax.Array, np.ndarray, np.generic)):
            a = np.asarray(v)
            return a.tolist() if a.ndim else a.item()
        return v

    return json.dumps(plain(value))


def _unjson(text: str, tuples: bool = True):
    def back(v):
        if isinstance(v, list):
            items = [back(x) for x in v]
            return tuple(items) if tuples else items
        if isinstance(v, dict):
            return {k: back(x) for k, x in v.items()}
        return v

    return back(json.loads(text))


def _is_array(value) -> bool:
    return isinstance(value, (jax.Array, np.ndarray, np.generic))


def _kind(value) -> str:
    if isinstance(value, RotorParams):
        return "params"
    if isinstance(value, AbstractContact):
        return "contact"
    if _is_array(value):
        return "array"
    if isinstance(value, eqx.Module):
        return "module"
    if isinstance(value, tuple) and value and all(isinstance(v, eqx.Module) for v in value):
        return "modules"
    return "json"


def _dims_for(name: str, ndim: int, layout: Layout) -> tuple[str, ...]:
    named = tuple(layout.dims.get(name, ()))
    if len(named) >= ndim:
        return named[len(named) - ndim :]
    lead = ndim - len(named)
    if name not in layout.dims:
        return tuple(f"{name}_{i}" for i in range(ndim))
    extra = ("member",) if lead == 1 else tuple(f"member_{i}" for i in range(lead))
    return extra + named


def _layout(cls_name: str) -> tuple[type, Layout]:
    _ensure_registered()
    if cls_name not in _LAYOUTS:
        raise TypeError(
            f"rotorjax: {cls_name} is not a result type that can be saved; registered: "
            f"{', '.join(sorted(_LAYOUTS))}"
        )
    return _LAYOUTS[cls_name]


def _encode(result) -> tuple[dict, dict, dict, dict]:
    """`(variables, coordinates, attrs, nested)` of one result; nested: group -> module."""
    import xarray as xr  # noqa: F401  (fail early with a clear ImportError)

    cls, layout = _layout(type(result).__name__)
    variables, coords, attrs, nested, kinds = {}, {}, {}, {}, {}
    for field in dataclasses.fields(result):
        name, value = field.name, getattr(result, field.name)
        kind = _kind(value)
        kinds[name] = kind
        if kind == "params":
            _encode_params(name, value, variables, attrs, layout)
        elif kind == "contact":
            attrs[f"{name}.type"] = type(value).__name__
            for f in dataclasses.fields(value):
                attrs[f"{name}.{f.name}"] = _json(getattr(value, f.name))
        elif kind == "array":
            a = np.asarray(value)
            dims = _dims_for(name, a.ndim, layout)
            var_attrs = {}
            if name in layout.units:
                var_attrs["units"] = layout.units[name]
            if name in layout.long_names:
                var_attrs["long_name"] = layout.long_names[name]
            if np.iscomplexobj(a):
                a = np.stack([a.real, a.imag], axis=-1)
                dims = dims + ("re_im",)
                var_attrs["rotorjax.complex"] = 1
                coords.setdefault("re_im", (("re_im",), np.array(["real", "imag"]), {}))
            (coords if name in layout.coords else variables)[name] = (dims, a, var_attrs)
        elif kind == "module":
            nested[name] = value
        elif kind == "modules":
            for i, module in enumerate(value):
                nested[f"{name}/{i}"] = module
            kinds[name] = f"modules:{len(value)}"
        elif isinstance(value, str):
            attrs[name] = value
            kinds[name] = "str"
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            attrs[name] = value  # a number reads as a number in any netCDF tool
            kinds[name] = type(value).__name__
        else:
            attrs[name] = _json(value)
    if layout.derived is not None:
        for cname, spec in layout.derived(result).items():
            coords.setdefault(cname, spec)
    if any("component" in spec[0] for spec in list(variables.values()) + list(coords.values())):
        coords.setdefault("component", (("component",), np.array(STATE), {
            "long_name": "state component: displacements and their d/dtau", "units": "m"}))
    _rename_clashing_dims(variables, coords)
    attrs["rotorjax.type"] = cls.__name__
    attrs["rotorjax.fields"] = json.dumps(kinds)
    return variables, coords, attrs, nested


def _rename_clashing_dims(variables: dict, coords: dict) -> None:
    """A batch of responses has `tau` of shape (member, tau): a variable may share its
    name with one of its dimensions only when it is that dimension's 1-D index, so the
    dimension becomes `<name>_index` in every variable."""
    clashes = {name for table in (variables, coords) for name, (dims, _, _) in table.items()
               if name in dims and len(dims) > 1}  # fmt: skip
    for table in (variables, coords):
        for name, (dims, values, var_attrs) in list(table.items()):
            dims = tuple(f"{d}_index" if d in clashes else d for d in dims)
            table[name] = (dims, values, var_attrs)


def _encode_params(name, params: RotorParams, variables, attrs, layout: Layout) -> None:
    shape = np.shape(params.m)
    attrs[f"{name}.shape"] = _json(list(shape))
    for field in dataclasses.fields(params):
        a = np.asarray(getattr(params, field.name), dtype=np.float64)
        flat = a.ravel()
        if a.ndim == 0 or np.all(flat == flat[0]):
            attrs[f"{name}.{field.name}"] = float(flat[0]) if flat.size else float("nan")
        else:
            dims = _dims_for(name, a.ndim, layout)
            variables[f"{name}.{field.name}"] = (dims, a, {
                "units": PARAM_UNITS.get(field.name, ""),
                "long_name": PARAM_NAMES.get(field.name, field.name)})  # fmt: skip
    attrs.setdefault("parameter_units", ", ".join(f"{k}: {v}" for k, v in PARAM_UNITS.items()))


def _dataset(variables, coords, attrs):
    import xarray as xr

    ds = xr.Dataset(
        {k: xr.Variable(d, v, a) for k, (d, v, a) in variables.items()},
        coords={k: xr.Variable(d, v, a) for k, (d, v, a) in coords.items()},
        attrs=attrs,
    )
    return ds


def to_xarray(result):
    """The result as an `xarray.Dataset` with named dimensions, coordinates and units.

    Nested results (a `Branch`'s events and children) are not in the dataset; `save`
    writes them as groups of the file.

    **Arguments:** `result`: a rotorjax result (`Response`, `Sweep`, `PeriodicOrbit`,
    `Branch`, `Fit`, `Orbit`, spectra, ...).

    **Returns:** the `xarray.Dataset`.
    """
    variables, coords, attrs, _ = _encode(result)
    ds = _dataset(variables, coords, attrs)
    ds.attrs.update(_file_attrs(type(result).__name__))
    return ds


def _file_attrs(type_name: str) -> dict:
    from . import __version__

    return {
        "title": f"rotorjax {type_name}",
        "rotorjax.format": FORMAT,
        "rotorjax.format_version": FORMAT_VERSION,
        "rotorjax.version": __version__,
        "source": "rotorjax, a JAX simulator of rotor-stator rub (Varney & Green 2015 model)",
        "history": f"written {datetime.datetime.now(datetime.UTC).isoformat()}",
    }


def save(result, path, *, attrs: dict | None = None) -> Path:
    """Write a result to a netCDF-4 file (netCDF4-python) that `load` reads back exactly.

    The file is written under a temporary name and moved into place, so an interrupted
    save never leaves a truncated file under `path`.

    **Arguments:**

    - `result`: a rotorjax result (see `to_xarray`).
    - `path`: the file; `.nc` is the usual suffix. An existing file is replaced.
    - `attrs`: extra global attributes for the reader (strings or numbers, e.g. a
      classification or the command that made the file); `load` does not read them.

    **Returns:** the path written.
    """
    path = Path(path)
    extra = {}
    for key, value in (attrs or {}).items():
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            raise TypeError(f"save: attrs[{key!r}] must be a string or a number, got {value!r}")
        extra[key] = value
    tmp = path.with_name(f".{path.name}.tmp")
    if tmp.exists():
        tmp.unlink()
    try:
        _write(result, tmp, group=None, extra=extra)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write(result, path: Path, group: str | None, extra: dict | None = None) -> None:
    variables, coords, attrs, nested = _encode(result)
    ds = _dataset(variables, coords, attrs)
    if group is None:
        ds.attrs.update(_file_attrs(type(result).__name__))
        clash = sorted(set(extra or {}) & set(ds.attrs))
        if clash:
            raise ValueError(f"save: attrs {clash} would overwrite the result's own attributes")
        ds.attrs.update(extra or {})
    ds.to_netcdf(path, mode="w" if group is None else "a", group=group, engine=ENGINE)
    for sub, module in nested.items():
        _write(module, path, sub if group is None else f"{group}/{sub}")


def load(path):
    """Read a result written by `save`.

    The result type and every field are rebuilt from the file's variables and attributes:
    nothing is unpickled or executed.

    **Arguments:** `path`: a file written by `rotorjax.save` (or the CLI).

    **Returns:** the result (`Response`, `Sweep`, ...), equal to the saved one field by
    field.

    **Raises:** `ValueError` for a file that is not a rotorjax result file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"rotorjax.load: no file {path}")
    return _read(path, None)


def open_dataset(path, group: str | None = None):
    """The file's dataset (or one of its groups), loaded into memory, file closed."""
    import xarray as xr

    with xr.open_dataset(path, engine=ENGINE, group=group) as ds:
        return ds.load()


def _read(path: Path, group: str | None):
    try:
        ds = open_dataset(path, group)
    except (OSError, ValueError) as error:
        raise ValueError(f"rotorjax.load: {path} is not a readable netCDF file ({error})") from None
    attrs = ds.attrs
    if group is None and attrs.get("rotorjax.format") != FORMAT:
        raise ValueError(f"rotorjax.load: {path} is not a rotorjax result file")
    if group is None and int(attrs.get("rotorjax.format_version", -1)) > FORMAT_VERSION:
        raise ValueError(
            f"rotorjax.load: {path} has format version {attrs['rotorjax.format_version']}, "
            f"newer than this rotorjax reads ({FORMAT_VERSION}); upgrade rotorjax"
        )
    cls, _ = _layout(str(attrs["rotorjax.type"]))
    kinds = json.loads(attrs["rotorjax.fields"])
    values = {}
    for name, kind in kinds.items():
        if kind == "params":
            values[name] = _decode_params(name, ds)
        elif kind == "contact":
            values[name] = _decode_contact(name, attrs, path)
        elif kind == "array":
            values[name] = _decode_array(ds[name])
        elif kind == "module":
            values[name] = _read(path, name if group is None else f"{group}/{name}")
        elif kind.startswith("modules:"):
            count = int(kind.split(":")[1])
            sub = name if group is None else f"{group}/{name}"
            values[name] = tuple(_read(path, f"{sub}/{i}") for i in range(count))
        elif kind == "str":
            values[name] = str(attrs[name])
        elif kind in ("int", "float"):
            values[name] = int(attrs[name]) if kind == "int" else float(attrs[name])
        else:
            values[name] = _unjson(str(attrs[name]))
    fields = {f.name for f in dataclasses.fields(cls) if f.init}
    return cls(**{k: v for k, v in values.items() if k in fields})


def _decode_array(var):
    a = var.values
    if var.attrs.get("rotorjax.complex") or var.encoding.get("rotorjax.complex"):
        a = a[..., 0] + 1j * a[..., 1]
    return jnp.asarray(a)


def _decode_params(name: str, ds) -> RotorParams:
    shape = tuple(_unjson(str(ds.attrs[f"{name}.shape"])))
    fields = {}
    for field in dataclasses.fields(RotorParams):
        key = f"{name}.{field.name}"
        if key in ds.variables:
            fields[field.name] = np.asarray(ds[key].values, dtype=np.float64)
        else:
            fields[field.name] = np.full(shape, float(ds.attrs[key]))
    return RotorParams(**fields)


def _decode_contact(name: str, attrs, path) -> AbstractContact:
    type_name = str(attrs[f"{name}.type"])
    types = _contact_types()
    if type_name not in types:
        raise ValueError(
            f"rotorjax.load: {path} uses the contact law {type_name!r}, unknown to this "
            f"rotorjax (known: {', '.join(sorted(types))})"
        )
    cls = types[type_name]
    kwargs = {}
    for f in dataclasses.fields(cls):
        key = f"{name}.{f.name}"
        if key in attrs:
            value = _unjson(str(attrs[key]))
            kwargs[f.name] = value
    return cls(**kwargs)


# ----------------------------------------------------------------------------------------
# The layouts of the result types.

_TAU = "tau: shaft angle n t (rad)"
_REVOLUTION_ATTRS = {"long_name": "shaft revolution k (the state at tau = 2 pi k)",
                     "units": "1"}  # fmt: skip


def _response_coords(response) -> dict:
    tau = np.asarray(response.tau)
    speed = np.asarray(response.speed)
    keep = np.shape(response.poincare)[-2]
    first = round(float(tau.ravel()[0]) / (2 * math.pi)) if tau.size else 0
    dims = ("tau",) if tau.ndim == 1 else _dims_for("tau", tau.ndim, _LAYOUTS["Response"][1])
    return {
        # The Response's own t (jax's division), so that the coordinate equals response.t.
        "time": (dims, np.asarray(response.tau / jnp.asarray(speed)[..., None]),
                 {"long_name": "time t = tau / n", "units": "s"}),
        "revolution": (("revolution",), first + np.arange(keep), _REVOLUTION_ATTRS),
    }


def _sweep_coords(sweep) -> dict:
    keep = np.shape(sweep.poincare)[-2]
    revolutions = _total_revolutions(sweep)
    out = {
        "speed_ratio": (("member",), np.asarray(sweep.speed_ratio),
                        {"long_name": "speed ratio n / omega_bar", "units": "1"}),
    }  # fmt: skip
    if revolutions is not None:
        out["revolution"] = (("revolution",), revolutions - keep + np.arange(keep),
                             _REVOLUTION_ATTRS)  # fmt: skip
    return out


def _total_revolutions(result):
    value = getattr(result, "revolutions", None)
    return value if isinstance(value, int) else None


def _scalars(*names) -> dict:
    """Fields that are one value per result: a batch of results stacks them along
    `member`."""
    return dict.fromkeys(names, ())


_BUILT_IN = []


def _ensure_registered() -> None:
    # Lazily, so that importing rotorjax._io imports no result module (and a layout
    # registered from elsewhere before the first save does not stop these).
    if _BUILT_IN:
        return
    _BUILT_IN.append(True)
    from ._continuation import Branch, BranchEvent
    from ._identify import Fit
    from ._orbit import Orbit
    from ._periodic import PeriodicOrbit
    from ._solve import Response
    from ._spectrum import FullSpectrum, Spectrum
    from ._sweep import Sweep

    register(
        Response,
        dims={**_scalars("params", "speed", "success", "result", "num_steps", "num_rejected"),
              "tau": ("tau",), "waveform": ("tau", "component"),
              "poincare": ("revolution", "component"), "final_state": ("component",)},
        units={"tau": "rad", "waveform": "m", "poincare": "m", "final_state": "m",
               "speed": "rad/s", "num_steps": "1", "num_rejected": "1"},
        long_names={"tau": _TAU, "waveform": "state (ux, ux', uy, uy') over the kept "
                    "revolutions; primes are d/dtau", "poincare": "state at tau = 2 pi k",
                    "final_state": "state at the end of the last revolution",
                    "speed": "shaft speed n", "success": "the solve succeeded",
                    "result": "failure code (0: success)"},
        coords=("tau",),
        derived=_response_coords,
    )  # fmt: skip
    register(
        Sweep,
        dims={"values": ("member",), "speed": ("member",), "direction": ("member",),
              "poincare": ("member", "revolution", "component"),
              "final_state": ("member", "component"),
              "success": ("member",), "result": ("member",), "num_steps": ("member",),
              "num_rejected": ("member",), "params": ("member",),
              "order": ("order",), "spectrum": ("member", "order")},
        units={"speed": "rad/s", "poincare": "m", "final_state": "m", "direction": "1",
               "order": "1", "spectrum": "m", "num_steps": "1", "num_rejected": "1"},
        long_names={"values": "control value of each member", "speed": "shaft speed n",
                    "direction": "0 independent, +1 upward, -1 downward continuation",
                    "poincare": "Poincare return points, state at tau = 2 pi k",
                    "order": "frequency / shaft speed (< 0: backward whirl)",
                    "spectrum": "full-spectrum whirl amplitude of ux + i uy"},
        coords=("values", "speed", "direction", "order"),
        derived=_sweep_coords,
    )  # fmt: skip
    register(
        PeriodicOrbit,
        dims={**_scalars("params", "speed", "max_radius", "residual", "success", "result",
                         "num_newton_steps"),
              "state": ("component",), "poincare": ("revolution", "component"),
              "monodromy": ("component", "component_in"), "multipliers": ("multiplier",)},
        units={"state": "m", "poincare": "m", "speed": "rad/s", "monodromy": "1",
               "multipliers": "1", "max_radius": "1", "residual": "1"},
        long_names={"state": "fixed point of the period-fold map, state at tau = 0",
                    "monodromy": "d P^k / d x at the fixed point",
                    "multipliers": "Floquet multipliers", "max_radius": "max r / delta",
                    "residual": "max |P^k(x) - x| / delta"},
    )  # fmt: skip
    register(
        BranchEvent,
        dims={**_scalars("value", "max_radius"), "state": ("component",),
              "multipliers": ("multiplier",)},
        units={"state": "m", "multipliers": "1", "max_radius": "1"},
    )  # fmt: skip
    register(
        Branch,
        dims={**_scalars("params", "speed", "success", "result"),
              "values": ("point",), "states": ("point", "component"),
              "poincare": ("point", "revolution", "component"),
              "multipliers": ("point", "multiplier"),
              "stable": ("point",), "max_radius": ("point",), "contacts": ("point",)},
        units={"states": "m", "poincare": "m", "multipliers": "1", "max_radius": "1",
               "contacts": "1", "speed": "rad/s"},
        long_names={"values": "control value along the branch (arclength order)",
                    "max_radius": "max r / delta over the orbit",
                    "contacts": "contact episodes per orbit"},
        coords=("values",),
    )  # fmt: skip
    register(
        Fit,
        dims={**_scalars("params", "start", "success", "result"),
              "covariance": ("fitted", "fitted_"), "loss_history": ("step",),
              "value_history": ("step", "fitted"), "revolution_history": ("step",),
              "t": ("sample",), "measured": ("sample", "probe"), "model": ("sample", "probe"),
              "window_states": ("window", "component")},
        units={"t": "s", "measured": "m", "model": "m", "window_states": "m",
               "revolution_history": "1"},
        long_names={"t": "fitted sample times", "measured": "measured (x, y)",
                    "model": "simulated (x, y) of the fitted model",
                    "loss_history": "half the squared residual norm after each step"},
        coords=("t",),
    )  # fmt: skip
    register(
        Orbit,
        dims={"t": ("time",), "x": ("time",), "y": ("time",), "speed": ()},
        units={"t": "s", "x": "m", "y": "m", "speed": "rad/s"},
        long_names={"t": "time (keyphasor-aligned)", "x": "probe x", "y": "probe y",
                    "speed": "shaft speed n"},
        coords=("t",),
    )  # fmt: skip
    register(
        Spectrum,
        dims={"order": ("order",), "ux": ("order",), "uy": ("order",)},
        units={"order": "1", "ux": "m", "uy": "m"}, coords=("order",),
    )  # fmt: skip
    register(
        FullSpectrum,
        dims={"order": ("order",), "amplitude": ("order",)},
        units={"order": "1", "amplitude": "m"}, coords=("order",),
    )  # fmt: skip
    _register_lyapunov()


def _register_lyapunov() -> None:
    try:
        from ._lyapunov import LyapunovExponent
    except ImportError:  # before the Lyapunov result type exists
        return
    register(
        LyapunovExponent,
        dims={**_scalars("exponent", "stderr", "rtol", "atol", "success", "result"),
              "final_state": ("component",)},
        units={"exponent": "1/revolution", "stderr": "1/revolution", "atol": "m",
               "rtol": "1", "final_state": "m"},
        long_names={"exponent": "largest Lyapunov exponent of the once-per-revolution map",
                    "stderr": "standard error by batch means",
                    "final_state": "state after the last revolution"},
    )  # fmt: skip

