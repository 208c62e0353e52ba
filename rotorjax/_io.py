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
- any other model (`AbstractModel`): `<field>.type`, its class name, and its file layout
  (`AbstractModel.file_entries`): each static entry a JSON attribute `<field>.<entry>`,
  each array entry a variable `<field>.<entry>` (`params.fields`, `params.k_1`,
  `params.rubs.0.delta` for the default layout; `params.M`, `params.rub_node` for an
  `FERotor`'s); `load` finds the class among the defined model classes and rebuilds the
  model with its `from_file_entries`;
- a contact law, and the equinox modules nested in it (a smoothed law's hard `law`, a
  friction law): a block of attributes per module, its class name, how each field is
  stored and the fields, a nested module as a block of its own
  (`contact.type = "SmoothContact"`, `contact.width = 0.05`,
  `contact.law.type = "HertzContact"`, `contact.law.friction.radius = 0.02`; see
  `_dataset.encode_law`);
- strings and numbers: attributes of their own type; tuples, dicts, None, booleans:
  attributes holding JSON (netCDF has no type for them);
- nested results (the events and children of a `Branch`, the sweep of a `Basins`):
  groups of the file (`events/0`, `children/1`, `sweep`, ...), each laid out the same way.

The attribute `rotorjax.fields` lists every field with how it was stored; `load` reads
exactly those back and constructs the result with them. Loading never unpickles and never
runs code from the file: types are looked up by name among the registered result types,
the already imported subclasses of `AbstractModel` and of the classes a model may hold
(force elements, `Stator`, `AbstractContact`, `AbstractFriction`, `AbstractRegularisation`;
nothing is imported by name: a model class must be defined before `load`), values are
numbers, strings and JSON.

**Why netCDF4-python (engine "netcdf4") and not h5netcdf.** xarray writes netCDF-4
through either; the files are the same format (HDF5 underneath) and each reads the
other's (`benchmarks/files.py` checks both ways). netCDF4-python writes and reads a
sweep-sized result faster than h5netcdf (the numbers are in that benchmark's section of
docs/benchmarks.md). It is the binding of
Unidata's reference netCDF-C library, which every netCDF tool (ncdump, Panoply, MATLAB's
ncread) is built on, and xarray's default engine, so `xarray.open_dataset(path)` with no
arguments reads these files through the library that wrote them. Its wheels (Linux,
macOS, Windows) carry netCDF-C and HDF5. The files stay strict netCDF-4 (complex arrays
split, booleans as bytes).

**Adding a result type.** Beside the class, call `rotorjax._layout.register(MyResult,
Layout(dims={...}, units={...}))` and give the class the base `AbstractSavable`
(`rotorjax._model._dataset`); fields not named in `dims` get dimensions of their own
(`field_0`, ...). This module imports no result module: types are looked up in the
registry.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from ._layout import layout_of, type_named
from ._model._contact import AbstractContact
from ._model._dataset import (
    FORMAT,
    FORMAT_VERSION,
    dataset,
    encode,
    file_attrs,
    module_types,
)
from ._model._dataset import to_xarray as to_xarray
from ._model._entries import EntryError
from ._model._interface import model_type
from ._model._params import ParameterError, RotorParams
from ._model._rigid import as_model

ENGINE = "netcdf4"


def _unjson(text: str, tuples: bool = True):
    def back(v):
        if isinstance(v, list):
            items = [back(x) for x in v]
            return tuple(items) if tuples else items
        if isinstance(v, dict):
            return {k: back(x) for k, x in v.items()}
        return v

    return back(json.loads(text))


def save(result, path, *, attrs: dict | None = None) -> Path:
    """Write a result to a netCDF-4 file (netCDF4-python) that `load` reads back exactly.

    The file is written under a temporary name and moved into place, so an interrupted
    save never leaves a truncated file under `path`.

    **Arguments:**

    - `result`: a rotorjax result (see `to_xarray`).
    - `path`: the file; `.nc` is the usual suffix. An existing file is replaced; a folder
      is not (`IsADirectoryError` naming it), nor a path in a missing folder
      (`FileNotFoundError`).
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
    if path.is_dir():
        raise IsADirectoryError(
            f"rotorjax.save: {path} is a folder, not a file name (nothing written); give "
            f"the file to write, e.g. {path / 'result.nc'}"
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
    variables, coords, attrs, nested = encode(result)
    ds = dataset(variables, coords, attrs)
    if group is None:
        ds.attrs.update(file_attrs(type(result).__name__))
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
    a rotorjax result file, and its subclass `FileError` for one with a missing or invalid
    entry, a model class that is not defined, or entries that contradict each other (a
    reduced rotor's basis that its M, K and modes do not give, states wider than its
    state): the message names the file and the entry.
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


_KINDS = ("params", "model", "contact", "array", "arrays", "module", "str", "int", "float", "json")


def _field_kinds(attrs, path, cls) -> dict[str, str]:
    """`rotorjax.fields`: field -> how it is stored; every field of `cls` is listed (`save`
    writes them all, defaults included), every kind known."""
    key = "rotorjax.fields"
    kinds = _json_attr(attrs, path, key, dict)
    for name, kind in kinds.items():
        known = isinstance(kind, str) and (kind in _KINDS or kind.startswith("modules:"))
        if not known:
            raise _Entry(path, key).fail(f"stores {name} as an unknown kind {kind!r}")
    missing = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in kinds]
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
        cls = type_named(type_name)
    values = {}
    for name, kind in _field_kinds(attrs, path, cls).items():
        values[name] = _read_field(path, group, ds, name, kind)
    _check_states(path, layout_of(cls), values)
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
    if kind == "model":
        return _decode_model(name, ds, path)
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


def _decode_model(name: str, ds, path):
    """The model written by `_dataset._encode_model`: its class (`<name>.type`) found among
    the defined model classes (nothing is imported by name), rebuilt from its entries
    (`<name>.<entry>`: the JSON attributes, the variables) by the class's
    `from_file_entries`, which checks them; a refusal names the file and the entry."""
    type_key = f"{name}.type"
    prefix = f"{name}."
    try:
        cls = model_type(_text(ds.attrs, path, type_key), f"{name}.type")
    except EntryError as error:
        raise _Entry(path, type_key).fail(error.problem) from None
    static = {}
    for key, text in ds.attrs.items():
        if key.startswith(prefix) and key != type_key:
            with _Entry(path, key):
                static[key[len(prefix) :]] = _unjson(_text(ds.attrs, path, key))
    arrays = {}
    for key in ds.variables:
        if key.startswith(prefix):
            with _Entry(path, key, "variable"):
                arrays[key[len(prefix) :]] = ds[key].values
    members = tuple(ds["success"].shape) if "success" in ds.variables else None
    try:
        return cls.from_file_entries(static, arrays, members)
    except (EntryError, ParameterError) as error:
        entry = error.entry if isinstance(error, EntryError) else error.name
        kind = error.kind if isinstance(error, EntryError) else None
        if kind is None:
            kind = "attribute" if entry in static else "variable" if entry in arrays else "entry"
        problem = error.problem if isinstance(error, EntryError) else f"is invalid ({error})"
        raise _Entry(path, f"{name}.{entry}", kind).fail(problem) from None


def _check_states(path, layout, values: dict) -> None:
    """The fields that hold the model's whole state (`Layout.states`) as wide as the state
    of the result's `params` (its matrices, basis and stator fields)."""
    if not layout.states or "params" not in values:
        return
    size = as_model(values["params"]).state_size
    for field in layout.states:
        value = values.get(field)
        if value is None:
            continue
        width = np.shape(value)[-1] if np.ndim(value) else None
        if width != size:
            raise _Entry(path, field, "variable").fail(
                f"holds states of {width} entries, but the model in params has a state of "
                f"{size} (from its stored matrices, modes, basis and stator fields)"
            )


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
    """`<prefix>.fields` of a law block (`save` writes it for every law): field -> how it
    is stored."""
    key = f"{prefix}.fields"
    kinds = _json_attr(attrs, path, key, dict)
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
    types = module_types()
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
