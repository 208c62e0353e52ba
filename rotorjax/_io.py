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
  A two-parameter grid sweep's members have two dimensions named after its controls
  (`speed_ratio`, `kxx_over_kyy`: a `/` would name a group), whose coordinates are the
  control values (`Sweep.values`; the tuple `Sweep.name` is the attribute `name`), and
  its verdicts are the coordinate `classification`. NumPy arrays (a `Basins`' grid) come
  back as NumPy arrays, JAX arrays as JAX arrays;
- tuples of arrays (a `Basins`' attractors): variables `<field>.<i>`, listed in the
  attribute `<field>.arrays`;
  Complex arrays get a trailing dimension `re_im` (netCDF has no complex type), booleans
  are stored as bytes and restored as booleans (xarray's convention);
- `RotorParams`: one attribute per field (`params.kc = 1e7`, units in
  `parameter_units`); for a batch of members the fields that differ between members are
  variables along `member`, the rest attributes;
- a contact law, and the equinox modules nested in it (a smoothed law's hard `law`, a
  friction law): a block of attributes per module, its class name, how each field is
  stored and the fields, a nested module as a block of its own
  (`contact.type = "SmoothContact"`, `contact.width = 0.05`,
  `contact.law.type = "HertzContact"`, `contact.law.friction.radius = 0.02`; see
  `_encode_law`);
- strings and numbers: attributes of their own type; tuples, dicts, None, booleans:
  attributes holding JSON (netCDF has no type for them);
- nested results (the events and children of a `Branch`, the sweep of a `Basins`):
  groups of the file (`events/0`, `children/1`, `sweep`, ...), each laid out the same way.

The attribute `rotorjax.fields` lists every field with how it was stored; `load` reads
exactly those back and constructs the result with them. Loading never unpickles and never
runs code from the file: types are looked up by name among the registered result types
and the already imported subclasses of `AbstractContact`, `AbstractFriction` and
`AbstractRegularisation` (nothing is imported by name), values are numbers, strings and
JSON.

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

from ._contact import AbstractContact, AbstractFriction
from ._contact._regularise import AbstractRegularisation
from ._params import ParameterError, RotorParams

ENGINE = "netcdf4"
FORMAT = "rotorjax-result"
FORMAT_VERSION = 1
STATE = ("ux", "ux'", "uy", "uy'")
"""Labels of the state coordinate: displacements (m) and their derivatives d/dtau (m)."""

PARAM_UNITS = {
    "m": "kg",
    "kxx": "N/m",
    "kyy": "N/m",
    "kxy": "N/m",
    "c": "N s/m",
    "e": "m",
    "delta": "m",
    "mu": "1",
    "kc": "N/m",
    "g": "m/s^2",
}
PARAM_NAMES = {
    "m": "rotor mass",
    "kxx": "direct support stiffness in x",
    "kyy": "direct support stiffness in y",
    "kxy": "cross-coupling support stiffness",
    "c": "viscous damping",
    "e": "mass eccentricity",
    "delta": "radial clearance",
    "mu": "Coulomb friction coefficient",
    "kc": "contact stiffness",
    "g": "gravitational acceleration (in -y)",
}


@dataclasses.dataclass(frozen=True)
class Layout:
    """How one result type is laid out in a dataset.

    - `dims`: field name -> the dimension names of its trailing axes.
    - `units`, `long_names`: field name -> the `units` and `long_name` attributes.
    - `coords`: fields made coordinates rather than data variables.
    - `derived`: a function of the result giving extra coordinates
      `{name: (dims, values, attrs)}` (time in s, revolution numbers); they are for the
      reader and are not read back.
    - `members`: a function of the result giving the dimension names that stand for
      `"member"` in `dims` (a grid sweep's two control axes); default `("member",)`.
    - `axes`: a function of the result giving, for a field that holds a tuple of 1-D
      arrays (a grid sweep's `values`), the names of the coordinates that hold them
      (`{field: (names, attrs of each)}`); other tuples of arrays are variables
      `<field>.<i>`.
    """

    dims: dict = dataclasses.field(default_factory=dict)
    units: dict = dataclasses.field(default_factory=dict)
    long_names: dict = dataclasses.field(default_factory=dict)
    coords: tuple = ()
    derived: Callable | None = None
    members: Callable | None = None
    axes: Callable | None = None


_LAYOUTS: dict[str, tuple[type, Layout]] = {}


def register(cls: type, **layout) -> None:
    """Make `cls` (an `equinox.Module` result type) savable and loadable.

    **Arguments:** `cls`, and the fields of a `Layout` (`dims`, `units`, `long_names`,
    `coords`, `derived`) as keywords.
    """
    _LAYOUTS[cls.__name__] = (cls, Layout(**layout))


def _module_types() -> dict[str, type]:
    """The equinox modules a file may name inside a contact law, by class name: every
    subclass (at any depth) of `AbstractContact`, `AbstractFriction` and
    `AbstractRegularisation` that has been imported. Nothing else is ever constructed from a
    file; a name two such classes share is refused (`None` marks it)."""
    found, todo = {}, [AbstractContact, AbstractFriction, AbstractRegularisation]
    seen = set()
    while todo:
        for sub in todo.pop().__subclasses__():
            if sub in seen:
                continue
            seen.add(sub)
            name = sub.__name__
            found[name] = sub if found.get(name, sub) is sub else None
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
    if isinstance(value, tuple) and value and all(_is_array(v) for v in value):
        return "arrays"
    return "json"


def _dims_for(name: str, ndim: int, layout: Layout, members=("member",)) -> tuple[str, ...]:
    named = tuple(layout.dims.get(name, ()))
    # "member" stands for the result's member axes (two for a grid sweep).
    expanded = tuple(d for n in named for d in (members if n == "member" else (n,)))
    if name in layout.dims and len(expanded) == ndim:
        return expanded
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
    members = tuple(layout.members(result)) if layout.members else ("member",)
    axes = layout.axes(result) if layout.axes else {}
    variables, coords, attrs, nested, kinds = {}, {}, {}, {}, {}
    for field in dataclasses.fields(result):
        name, value = field.name, getattr(result, field.name)
        kind = _kind(value)
        kinds[name] = kind
        if kind == "params":
            _encode_params(name, value, variables, attrs, layout, members)
        elif kind == "contact":
            _encode_law(name, value, attrs)
        elif kind == "arrays":
            _encode_arrays(name, value, axes.get(name), variables, coords, attrs, layout)
        elif kind == "array":
            a = np.asarray(value)
            dims = _dims_for(name, a.ndim, layout, members)
            var_attrs = {}
            if not isinstance(value, jax.Array):
                var_attrs["rotorjax.numpy"] = 1  # a NumPy array comes back as one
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
        coords.setdefault(
            "component",
            (
                ("component",),
                np.array(STATE),
                {"long_name": "state component: displacements and their d/dtau", "units": "m"},
            ),
        )
    _rename_clashing_dims(variables, coords)
    attrs["rotorjax.type"] = cls.__name__
    attrs["rotorjax.fields"] = json.dumps(kinds)
    return variables, coords, attrs, nested


def _rename_clashing_dims(variables: dict, coords: dict) -> None:
    """A batch of responses has `tau` of shape (member, tau): a variable may share its
    name with one of its dimensions only when it is that dimension's 1-D index, so the
    dimension becomes `<name>_index` in every variable."""
    clashes = {
        name
        for table in (variables, coords)
        for name, (dims, _, _) in table.items()
        if name in dims and len(dims) > 1
    }
    for table in (variables, coords):
        for name, (dims, values, var_attrs) in list(table.items()):
            dims = tuple(f"{d}_index" if d in clashes else d for d in dims)
            table[name] = (dims, values, var_attrs)


def _encode_arrays(name, arrays, axes, variables, coords, attrs, layout: Layout) -> None:
    """A tuple of arrays: as the coordinates `axes` names (a grid sweep's control axes),
    or as variables `<name>.<i>` with the dimensions `layout.dims[name]` (`{i}` replaced
    by the index)."""
    if axes is not None:
        keys, each = axes
        for key, a, extra in zip(keys, arrays, each, strict=True):
            coords[key] = ((key,), np.asarray(a), dict(extra))
    else:
        keys = []
        for i, a in enumerate(arrays):
            a = np.asarray(a)
            key = f"{name}.{i}"
            template = tuple(layout.dims.get(name, ()))
            dims = tuple(d.format(i=i) for d in template)
            if len(dims) != a.ndim:
                dims = tuple(f"{name}_{i}_{j}" for j in range(a.ndim))
            var_attrs = {"units": layout.units[name]} if name in layout.units else {}
            if name in layout.long_names:
                var_attrs["long_name"] = f"{layout.long_names[name]} ({i})"
            variables[key] = (dims, a, var_attrs)
            keys.append(key)
    for key, a in zip(keys, arrays, strict=True):
        table = coords if key in coords else variables
        var_attrs = table[key][2]
        if not isinstance(a, jax.Array):
            var_attrs["rotorjax.numpy"] = 1
    attrs[f"{name}.arrays"] = _json(list(keys))


def _encode_params(
    name, params: RotorParams, variables, attrs, layout: Layout, members=("member",)
) -> None:
    shape = np.shape(params.m)
    attrs[f"{name}.shape"] = _json(list(shape))
    for field in dataclasses.fields(params):
        a = np.asarray(getattr(params, field.name), dtype=np.float64)
        flat = a.ravel()
        if a.ndim == 0 or np.all(flat == flat[0]):
            attrs[f"{name}.{field.name}"] = float(flat[0]) if flat.size else float("nan")
        else:
            dims = _dims_for(name, a.ndim, layout, members)
            variables[f"{name}.{field.name}"] = (
                dims,
                a,
                {
                    "units": PARAM_UNITS.get(field.name, ""),
                    "long_name": PARAM_NAMES.get(field.name, field.name),
                },
            )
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
    if not path.parent.is_dir():
        raise FileNotFoundError(
            f"rotorjax.save: the folder {path.parent} does not exist (nothing written to "
            f"{path}); create it first"
        )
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
    nothing is unpickled or executed. Every entry is checked as it is read (present, of its
    recorded kind, a valid value; a parameter shape that agrees with the data in the file),
    so a damaged or modified file is refused before anything is built from it.

    **Arguments:** `path`: a file written by `rotorjax.save` (or the CLI).

    **Returns:** the result (`Response`, `Sweep`, ...), equal to the saved one field by
    field.

    **Raises:** `FileNotFoundError` for a missing file; `ValueError` for a file that is not
    a rotorjax result file, or one with a missing or invalid entry (the message names the
    file and the entry).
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


class FileError(ValueError):
    """A result file that `load` refuses; the message names the file and the entry."""


class _Entry:
    """Context of reading one entry (attribute, variable or group) of a file: any error
    inside becomes a `FileError` naming the file and the entry ("the attribute params.kc
    is missing"); a `FileError` from a nested entry passes unchanged."""

    def __init__(self, path, key: str, what: str = "attribute"):
        self.path, self.key, self.what = path, key, what

    def __enter__(self):
        return self

    def fail(self, problem: str) -> FileError:
        return FileError(
            f"rotorjax.load: {self.path}: the {self.what} {self.key} {problem} (a damaged or "
            "modified file?)"
        )

    def __exit__(self, kind, error, trace):
        if error is None or isinstance(error, FileError) or not isinstance(error, Exception):
            return False
        if isinstance(error, KeyError):
            raise self.fail("is missing") from None
        raise self.fail(f"is invalid ({type(error).__name__}: {error})") from None


def _attr(attrs, path, key: str):
    """The attribute `key`, a `FileError` naming it when it is missing."""
    if key not in attrs:
        raise _Entry(path, key).fail("is missing")
    return attrs[key]


def _text(attrs, path, key: str) -> str:
    value = _attr(attrs, path, key)
    if not isinstance(value, str):
        raise _Entry(path, key).fail(f"must be text, got {value!r}")
    return value


def _number(attrs, path, key: str, kind: type = float):
    """The attribute `key` as a float or an int (an int only from an integral value)."""
    value = _attr(attrs, path, key)
    if isinstance(value, str | bytes | bool) or np.ndim(value) != 0:
        raise _Entry(path, key).fail(f"must be one {kind.__name__}, got {value!r}")
    with _Entry(path, key):
        number = float(value)
        if kind is int:
            if number != int(number) or isinstance(value, float | np.floating):
                raise ValueError(f"not an integer: {value!r}")
            return int(value)
        return number


def _json_attr(attrs, path, key: str, kind: type, tuples: bool = True):
    """The JSON attribute `key`, which must decode to a `kind` (dict, list, ...)."""
    with _Entry(path, key):
        value = _unjson(_text(attrs, path, key), tuples=tuples)
    if not isinstance(value, kind):
        raise _Entry(path, key).fail(f"must hold a JSON {kind.__name__}, got {value!r}")
    return value


def _required(field: dataclasses.Field) -> bool:
    """Whether a result's constructor needs `field` (it has no default)."""
    no_factory = field.default_factory is dataclasses.MISSING
    return field.init and field.default is dataclasses.MISSING and no_factory


_KINDS = ("params", "contact", "array", "arrays", "module", "str", "int", "float", "json")


def _field_kinds(attrs, path, cls) -> dict[str, str]:
    """`rotorjax.fields`: field -> how it is stored; every field `cls` needs is listed,
    every kind known."""
    key = "rotorjax.fields"
    kinds = _json_attr(attrs, path, key, dict)
    for name, kind in kinds.items():
        known = isinstance(kind, str) and (kind in _KINDS or kind.startswith("modules:"))
        if not known:
            raise _Entry(path, key).fail(f"stores {name} as an unknown kind {kind!r}")
    missing = [f.name for f in dataclasses.fields(cls) if _required(f) and f.name not in kinds]
    if missing:
        raise _Entry(path, key).fail(f"does not list the field(s) {missing} of a {cls.__name__}")
    return kinds


def _header(attrs, path) -> None:
    """Check a file's root: its format, and a version this rotorjax reads."""
    if attrs.get("rotorjax.format") != FORMAT:
        raise ValueError(
            f"rotorjax.load: {path} is not a rotorjax result file (its attribute "
            f"rotorjax.format is {attrs.get('rotorjax.format', 'missing')!r}, not {FORMAT!r})"
        )
    version = _number(attrs, path, "rotorjax.format_version", int)
    if version > FORMAT_VERSION:
        raise ValueError(
            f"rotorjax.load: {path} has format version {version}, newer than this rotorjax "
            f"reads ({FORMAT_VERSION}); upgrade rotorjax"
        )


def _read(path: Path, group: str | None):
    try:
        ds = open_dataset(path, group)
    except (OSError, ValueError) as error:
        if group is not None:
            raise _Entry(path, group, "group").fail(f"cannot be read ({error})") from None
        raise ValueError(f"rotorjax.load: {path} is not a readable netCDF file ({error})") from None
    attrs = ds.attrs
    if group is None:
        _header(attrs, path)
    type_name = _text(attrs, path, "rotorjax.type")
    with _Entry(path, "rotorjax.type"):
        cls, _ = _layout(type_name)
    values = {}
    for name, kind in _field_kinds(attrs, path, cls).items():
        values[name] = _read_field(path, group, ds, name, kind)
    fields = {f.name for f in dataclasses.fields(cls) if f.init}
    with _Entry(path, f"{group + ' ' if group else ''}rotorjax.fields", "result of"):
        return cls(**{k: v for k, v in values.items() if k in fields})


def _read_field(path: Path, group: str | None, ds, name: str, kind: str):
    """The field `name` of the result in `ds` (a file's root or its `group`), stored as
    `kind`."""
    attrs = ds.attrs
    sub = name if group is None else f"{group}/{name}"
    if kind == "params":
        return _decode_params(name, ds, path)
    if kind == "contact":
        return _decode_contact(name, attrs, path)
    if kind == "array":
        return _variable(ds, path, name)
    if kind == "arrays":
        keys = _json_attr(attrs, path, f"{name}.arrays", tuple)
        return tuple(_variable(ds, path, str(key)) for key in keys)
    if kind == "module":
        return _read(path, sub)
    if kind.startswith("modules:"):
        with _Entry(path, "rotorjax.fields"):
            count = int(kind.split(":")[1])
        return tuple(_read(path, f"{sub}/{i}") for i in range(count))
    if kind == "str":
        return _text(attrs, path, name)
    if kind in ("int", "float"):
        return _number(attrs, path, name, int if kind == "int" else float)
    with _Entry(path, name):
        return _unjson(_text(attrs, path, name))


def _variable(ds, path, name: str):
    if name not in ds.variables:
        raise _Entry(path, name, "variable").fail("is missing")
    with _Entry(path, name, "variable"):
        return _decode_array(ds[name])


def _decode_array(var):
    a = var.values
    if var.attrs.get("rotorjax.complex") or var.encoding.get("rotorjax.complex"):
        a = a[..., 0] + 1j * a[..., 1]
    if var.attrs.get("rotorjax.numpy"):
        return np.asarray(a)
    return jnp.asarray(a)


def _params_shape(name: str, ds, path) -> tuple[int, ...]:
    """`<name>.shape`: non-negative integers that agree with the data in the file: no shape,
    the shape of a parameter stored as a variable, or that of the result's `success` (one
    parameter set per member). Checked before any array of that shape is made."""
    key = f"{name}.shape"
    shape = _json_attr(ds.attrs, path, key, tuple)
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape):
        raise _Entry(path, key).fail(f"must be a list of integers >= 0, got {list(shape)}")
    stored = {tuple(ds[k].shape) for k in ds.variables if k.startswith(f"{name}.")}
    if "success" in ds.variables:
        stored.add(tuple(ds["success"].shape))
    if shape and shape not in stored:
        found = ", ".join(str(list(s)) for s in sorted(stored)) or "none"
        raise _Entry(path, key).fail(
            f"is {list(shape)}, which agrees with no data in the file (member shapes {found})"
        )
    return shape


def _decode_params(name: str, ds, path) -> RotorParams:
    shape = _params_shape(name, ds, path)
    fields = {}
    for field in dataclasses.fields(RotorParams):
        key = f"{name}.{field.name}"
        if key in ds.variables:
            with _Entry(path, key, "variable"):
                fields[field.name] = np.asarray(ds[key].values, dtype=np.float64)
        else:
            fields[field.name] = np.full(shape, _number(ds.attrs, path, key))
    try:
        return RotorParams(**fields)
    except ParameterError as error:
        where = "variable" if f"{name}.{error.name}" in ds.variables else "attribute"
        raise _Entry(path, f"{name}.{error.name}", where).fail(f"is invalid ({error})") from None


# ----------------------------------------------------------------------------------------
# Contact laws: equinox modules nested in a result, e.g.
# SmoothContact(width, law=HertzContact(exponent, alpha, friction=SlipFriction(radius))).
#
# Each module is a flat block of attributes under its field's name: `<prefix>.type` (the
# class name), `<prefix>.fields` (JSON: field -> how it is stored) and one entry per field,
# a nested module being the block `<prefix>.<field>.*`:
#
#   contact.type = "SmoothContact"          contact.width = 0.05
#   contact.law.type = "HertzContact"       contact.law.exponent = 1.5
#   contact.law.alpha = 0.3                 contact.law.friction.type = "SlipFriction"
#   contact.law.friction.radius = 0.02
#
# Python numbers and strings are attributes of their own type ("float", "int", "str");
# arrays (a fitted parameter, a batch's broadcast field) JSON with their dtype and shape
# ("array": jax, "ndarray": numpy); None, booleans and tuples JSON ("json"). A file from
# before the `.fields` entry (flat laws, every field JSON) reads as before.

_LAW_META = ("type", "fields")


def _encode_law(prefix: str, module, attrs: dict) -> None:
    cls = type(module)
    if _module_types().get(cls.__name__) is not cls:
        raise TypeError(
            f"rotorjax.save: cannot save the contact-law module {cls.__module__}."
            f"{cls.__qualname__}: a file names a law by its class name, which must be a "
            "subclass of AbstractContact, AbstractFriction or AbstractRegularisation and "
            "unique among them"
        )
    attrs[f"{prefix}.type"] = cls.__name__
    kinds = {}
    for f in (f for f in dataclasses.fields(module) if f.init):
        if f.name in _LAW_META:
            raise TypeError(f"rotorjax.save: a law field may not be named {f.name!r}")
        key, value = f"{prefix}.{f.name}", getattr(module, f.name)
        if isinstance(value, eqx.Module):
            kinds[f.name] = "module"
            _encode_law(key, value, attrs)
        elif isinstance(value, (jax.Array, np.ndarray, np.generic)):
            a = np.asarray(value)
            data = (np.stack([a.real, a.imag], axis=-1) if np.iscomplexobj(a) else a).tolist()
            if isinstance(value, jax.Array):
                kinds[f.name] = "array"
            else:
                kinds[f.name] = "ndarray" if isinstance(value, np.ndarray) else "numpy_scalar"
            attrs[key] = json.dumps({"dtype": a.dtype.str, "shape": list(a.shape), "data": data})
        elif isinstance(value, str):
            kinds[f.name] = "str"
            attrs[key] = value
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            kinds[f.name] = type(value).__name__ if type(value) in (int, float) else "json"
            attrs[key] = value if kinds[f.name] != "json" else _json(value)
        else:
            kinds[f.name] = "json"
            attrs[key] = _json(value)
    attrs[f"{prefix}.fields"] = json.dumps(kinds)


def _law_array(text: str, kind: str):
    spec = json.loads(text)
    dtype = np.dtype(spec["dtype"])
    if dtype.kind not in "biufc":
        raise ValueError(f"dtype {dtype} is not numeric")
    if dtype.kind == "c":
        parts = np.asarray(spec["data"], dtype=np.zeros((), dtype).real.dtype)
        a = (parts[..., 0] + 1j * parts[..., 1]).astype(dtype)
    else:
        a = np.asarray(spec["data"], dtype=dtype)
    a = a.reshape(spec["shape"])  # the data's own size: a shape that disagrees fails here
    if kind == "array":
        return jnp.asarray(a)
    return a if kind == "ndarray" else a[()]


def _decode_contact(name: str, attrs, path) -> AbstractContact:
    law = _decode_law(name, attrs, path)
    if not isinstance(law, AbstractContact):
        raise _Entry(path, f"{name}.type").fail(
            f"names {type(law).__name__}, which is not a contact law"
        )
    return law


def _law_kinds(prefix: str, attrs, path, names) -> dict:
    """`<prefix>.fields` of a law block: field -> how it is stored. A file from before
    nested laws has no such entry (every field JSON) and no nested block either: a block
    with nested entries but no `.fields` has lost it."""
    key = f"{prefix}.fields"
    if key in attrs:
        kinds = _json_attr(attrs, path, key, dict)
    else:
        block = [k[len(prefix) + 1 :] for k in attrs if k.startswith(f"{prefix}.")]
        nested = sorted(f"{prefix}.{k}" for k in block if "." in k)
        if nested:
            raise _Entry(path, key).fail(f"is missing (the file has the entries {nested})")
        kinds = {n: "json" for n in names if f"{prefix}.{n}" in attrs}
    unknown = sorted(set(kinds) - names)
    if unknown:
        raise _Entry(path, key).fail(
            f"lists field(s) {unknown} that the law {prefix}.type = {attrs[prefix + '.type']!r} "
            "has not"
        )
    return kinds


def _decode_law(prefix: str, attrs, path):
    type_key = f"{prefix}.type"
    type_name = _text(attrs, path, type_key)
    types = _module_types()
    cls = types.get(type_name)
    if cls is None:
        known = ", ".join(sorted(k for k, v in types.items() if v is not None))
        raise _Entry(path, type_key).fail(
            f"names the law {type_name!r}"
            f"{' (a name two classes share)' if type_name in types else ''}, unknown to "
            f"this rotorjax (known: {known})"
        )
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for field, kind in _law_kinds(prefix, attrs, path, names).items():
        key = f"{prefix}.{field}"
        if kind == "module":
            kwargs[field] = _decode_law(key, attrs, path)
        elif kind in ("array", "ndarray", "numpy_scalar"):
            with _Entry(path, key):
                kwargs[field] = _law_array(_text(attrs, path, key), kind)
        elif kind == "str":
            kwargs[field] = _text(attrs, path, key)
        elif kind in ("int", "float"):
            kwargs[field] = _number(attrs, path, key, int if kind == "int" else float)
        elif kind == "json":
            with _Entry(path, key):
                kwargs[field] = _unjson(_text(attrs, path, key))
        else:
            raise _Entry(path, f"{prefix}.fields").fail(f"stores {field} as unknown kind {kind!r}")
    try:
        return cls(**kwargs)
    except Exception as error:
        # The law's own check names its field: name the entry that holds it.
        named = [f for f in kwargs if f in str(error)]
        key = f"{prefix}.{named[0]}" if named else type_key
        raise _Entry(path, key).fail(f"is invalid ({type(error).__name__}: {error})") from None


# ----------------------------------------------------------------------------------------
# The layouts of the result types.

_TAU = "tau: shaft angle n t (rad)"
_REVOLUTION_ATTRS = {"long_name": "shaft revolution k (the state at tau = 2 pi k)", "units": "1"}


def _response_coords(response) -> dict:
    tau = np.asarray(response.tau)
    speed = np.asarray(response.speed)
    keep = np.shape(response.poincare)[-2]
    first = round(float(tau.ravel()[0]) / (2 * math.pi)) if tau.size else 0
    dims = ("tau",) if tau.ndim == 1 else _dims_for("tau", tau.ndim, _LAYOUTS["Response"][1])
    return {
        # The Response's own t (jax's division), so that the coordinate equals response.t.
        "time": (
            dims,
            np.asarray(response.tau / jnp.asarray(speed)[..., None]),
            {"long_name": "time t = tau / n", "units": "s"},
        ),
        "revolution": (("revolution",), first + np.arange(keep), _REVOLUTION_ATTRS),
    }


_SWEEP_FIELDS = (
    "name",
    "values",
    "params",
    "speed",
    "direction",
    "poincare",
    "final_state",
    "success",
    "result",
    "num_steps",
    "num_rejected",
    "revolutions",
    "mode",
    "max_radius",
    "lyapunov",
    "lyapunov_stderr",
    "lyapunov_tolerance_error",
    "order",
    "spectrum",
    "solver",
    "rtol",
    "atol",
    "max_steps",
    "revolution",
    "component",
    "classification",
)


def _axis_name(control: str) -> str:
    """The dimension of a grid sweep's control axis: the control's name, netCDF-safe
    (`"kxx/kyy"` -> `"kxx_over_kyy"`: a `/` separates groups), and `<name>_axis` where that
    would clash with a variable of the sweep (`"speed"`)."""
    safe = control.replace("/", "_over_")
    return f"{safe}_axis" if safe in _SWEEP_FIELDS else safe


def _sweep_members(sweep) -> tuple[str, ...]:
    """A grid sweep's member dimensions are its control axes; a 1-D sweep's is `member`;
    a sweep reshaped otherwise (the grid of a `Basins`) has `member_0, member_1, ...`."""
    if isinstance(sweep.name, tuple):
        return tuple(_axis_name(n) for n in sweep.name)
    ndim = np.ndim(sweep.success)
    return ("member",) if ndim == 1 else tuple(f"member_{i}" for i in range(ndim))


def _control_units(control: str) -> str:
    if control == "speed":
        return "rad/s"
    return PARAM_UNITS.get(control, "1")  # speed_ratio and the stiffness ratios: 1


def _sweep_axes(sweep) -> dict:
    if not isinstance(sweep.name, tuple):
        return {}
    keys = tuple(_axis_name(n) for n in sweep.name)
    each = tuple(
        {"long_name": f"control {n} (axis {i} of the grid)", "units": _control_units(n)}
        for i, n in enumerate(sweep.name)
    )
    return {"values": (keys, each)}


def _sweep_coords(sweep) -> dict:
    keep = np.shape(sweep.poincare)[-2]
    revolutions = _total_revolutions(sweep)
    members = _sweep_members(sweep)
    out = {}
    if "speed_ratio" not in members:  # else that axis is the speed ratio already
        out["speed_ratio"] = (
            members,
            np.asarray(sweep.speed_ratio),
            {"long_name": "speed ratio n / omega_bar", "units": "1"},
        )
    if revolutions is not None:
        out["revolution"] = (
            ("revolution",),
            revolutions - keep + np.arange(keep),
            _REVOLUTION_ATTRS,
        )
    if sweep.lyapunov is not None or isinstance(sweep.name, tuple):
        out["classification"] = (
            members,
            np.asarray(sweep.classification, dtype=str),
            {
                "long_name": "verdict of each member (rotorjax.classify's defaults): P<k>, "
                "quasiperiodic, chaotic, unresolved, no contact, failed"
            },
        )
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
    from ._maps import Basins
    from ._orbit import Orbit
    from ._periodic import PeriodicOrbit
    from ._solve import Response
    from ._spectrum import FullSpectrum, Spectrum
    from ._sweep import Sweep

    register(
        Response,
        dims={
            **_scalars("params", "speed", "success", "result", "num_steps", "num_rejected"),
            "tau": ("tau",),
            "waveform": ("tau", "component"),
            "poincare": ("revolution", "component"),
            "final_state": ("component",),
        },
        units={
            "tau": "rad",
            "waveform": "m",
            "poincare": "m",
            "final_state": "m",
            "speed": "rad/s",
            "num_steps": "1",
            "num_rejected": "1",
        },
        long_names={
            "tau": _TAU,
            "waveform": "state (ux, ux', uy, uy') over the kept revolutions; primes are d/dtau",
            "poincare": "state at tau = 2 pi k",
            "final_state": "state at the end of the last revolution",
            "speed": "shaft speed n",
            "success": "the solve succeeded",
            "result": "failure code (0: success)",
        },
        coords=("tau",),
        derived=_response_coords,
    )
    register(
        Sweep,
        dims={
            "values": ("member",),
            "speed": ("member",),
            "direction": ("member",),
            "poincare": ("member", "revolution", "component"),
            "final_state": ("member", "component"),
            "success": ("member",),
            "result": ("member",),
            "num_steps": ("member",),
            "num_rejected": ("member",),
            "params": ("member",),
            "max_radius": ("member",),
            "lyapunov": ("member",),
            "lyapunov_stderr": ("member",),
            "lyapunov_tolerance_error": ("member",),
            "order": ("order",),
            "spectrum": ("member", "order"),
        },
        units={
            "speed": "rad/s",
            "poincare": "m",
            "final_state": "m",
            "direction": "1",
            "order": "1",
            "spectrum": "m",
            "num_steps": "1",
            "num_rejected": "1",
            "max_radius": "m",
            "lyapunov": "1/revolution",
            "lyapunov_stderr": "1/revolution",
            "lyapunov_tolerance_error": "1/revolution",
        },
        long_names={
            "values": "control value of each member",
            "speed": "shaft speed n",
            "direction": "0 independent, +1 upward, -1 downward continuation",
            "poincare": "Poincare return points, state at tau = 2 pi k",
            "order": "frequency / shaft speed (< 0: backward whirl)",
            "spectrum": "full-spectrum whirl amplitude of ux + i uy",
            "max_radius": "largest r over one revolution after the end",
            "lyapunov": "largest Lyapunov exponent of the once-per-revolution map",
            "lyapunov_stderr": "standard error of the exponent by batch means",
            "lyapunov_tolerance_error": "estimated tolerance error of the exponent",
        },
        coords=("values", "speed", "direction", "order"),
        derived=_sweep_coords,
        members=_sweep_members,
        axes=_sweep_axes,
    )
    register(
        Basins,
        dims={
            "ux": ("ux",),
            "uy": ("uy",),
            "velocity": ("velocity_component",),
            "labels": ("ux", "uy"),
            "attractors": ("attractor_{i}_point", "component"),
        },
        units={"ux": "m", "uy": "m", "velocity": "m", "labels": "1", "attractors": "m"},
        long_names={
            "ux": "initial ux of the grid",
            "uy": "initial uy of the grid",
            "velocity": "initial (ux', uy') of every member (d/dtau)",
            "labels": "attractor of each member (-1 aperiodic, -2 failed)",
            "attractors": "Poincare set of attractor",
        },
        coords=("ux", "uy"),
        derived=lambda basins: {
            "velocity_component": (("velocity_component",), np.array(["ux'", "uy'"]), {})
        },
    )
    register(
        PeriodicOrbit,
        dims={
            **_scalars(
                "params", "speed", "max_radius", "residual", "success", "result", "num_newton_steps"
            ),
            "state": ("component",),
            "poincare": ("revolution", "component"),
            "monodromy": ("component", "component_in"),
            "multipliers": ("multiplier",),
        },
        units={
            "state": "m",
            "poincare": "m",
            "speed": "rad/s",
            "monodromy": "1",
            "multipliers": "1",
            "max_radius": "1",
            "residual": "1",
        },
        long_names={
            "state": "fixed point of the period-fold map, state at tau = 0",
            "monodromy": "d P^k / d x at the fixed point",
            "multipliers": "Floquet multipliers",
            "max_radius": "max r / delta",
            "residual": "max |P^k(x) - x| / delta",
        },
    )
    register(
        BranchEvent,
        dims={
            **_scalars("value", "max_radius"),
            "state": ("component",),
            "multipliers": ("multiplier",),
        },
        units={"state": "m", "multipliers": "1", "max_radius": "1"},
    )
    register(
        Branch,
        dims={
            **_scalars("params", "speed", "success", "result"),
            "values": ("point",),
            "states": ("point", "component"),
            "poincare": ("point", "revolution", "component"),
            "multipliers": ("point", "multiplier"),
            "stable": ("point",),
            "max_radius": ("point",),
            "contacts": ("point",),
        },
        units={
            "states": "m",
            "poincare": "m",
            "multipliers": "1",
            "max_radius": "1",
            "contacts": "1",
            "speed": "rad/s",
        },
        long_names={
            "values": "control value along the branch (arclength order)",
            "max_radius": "max r / delta over the orbit",
            "contacts": "contact episodes per orbit",
        },
        coords=("values",),
    )
    register(
        Fit,
        dims={
            **_scalars("params", "start", "success", "result"),
            "covariance": ("fitted", "fitted_"),
            "loss_history": ("step",),
            "value_history": ("step", "fitted"),
            "revolution_history": ("step",),
            "t": ("sample",),
            "measured": ("sample", "probe"),
            "model": ("sample", "probe"),
            "window_states": ("window", "component"),
        },
        units={
            "t": "s",
            "measured": "m",
            "model": "m",
            "window_states": "m",
            "revolution_history": "1",
        },
        long_names={
            "t": "fitted sample times",
            "measured": "measured (x, y)",
            "model": "simulated (x, y) of the fitted model",
            "loss_history": "half the squared residual norm after each step",
        },
        coords=("t",),
    )
    register(
        Orbit,
        dims={"t": ("time",), "x": ("time",), "y": ("time",), "speed": ()},
        units={"t": "s", "x": "m", "y": "m", "speed": "rad/s"},
        long_names={
            "t": "time (keyphasor-aligned)",
            "x": "probe x",
            "y": "probe y",
            "speed": "shaft speed n",
        },
        coords=("t",),
    )
    register(
        Spectrum,
        dims={"order": ("order",), "ux": ("order",), "uy": ("order",)},
        units={"order": "1", "ux": "m", "uy": "m"},
        coords=("order",),
    )
    register(
        FullSpectrum,
        dims={"order": ("order",), "amplitude": ("order",)},
        units={"order": "1", "amplitude": "m"},
        coords=("order",),
    )
    _register_lyapunov()


def _register_lyapunov() -> None:
    try:
        from ._lyapunov import LyapunovExponent
    except ImportError:  # before the Lyapunov result type exists
        return
    register(
        LyapunovExponent,
        dims={
            **_scalars(
                "exponent", "stderr", "tolerance_error", "rtol", "atol", "success", "result"
            ),
            "final_state": ("component",),
        },
        units={
            "exponent": "1/revolution",
            "stderr": "1/revolution",
            "atol": "m",
            "rtol": "1",
            "final_state": "m",
            "tolerance_error": "1/revolution",
        },
        long_names={
            "exponent": "largest Lyapunov exponent of the once-per-revolution map",
            "stderr": "standard error by batch means",
            "tolerance_error": "estimated error from the integrator's tolerances "
            "(tangent map at rtol/100 beside it, same trajectory)",
            "final_state": "state after the last revolution",
        },
    )
