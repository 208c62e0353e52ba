"""The labelled dataset of a result: the generic writer behind `to_xarray` and `save`.

It sits in the model layer (it encodes `RotorParams` and contact laws) below every result
module, so that `AbstractSavable.to_xarray`, written once here, is inherited by each result
type without an import reaching up to `_io`; the layouts come from the registry in
`_layout`, which each result module fills where its class is defined.
"""

import dataclasses
import datetime
import json

import equinox as eqx
import jax
import numpy as np

from .._layout import PARAM_NAMES, PARAM_UNITS, STATE, Layout, dims_for, layout_of
from ._contact import AbstractContact, AbstractFriction
from ._contact._regularise import AbstractRegularisation
from ._entries import check_file_type, file_types
from ._interface import AbstractModel
from ._misc import VERSION
from ._params import RotorParams

FORMAT = "rotorjax-result"
FORMAT_VERSION = 1


def module_types() -> dict[str, type]:
    """The equinox modules a file may name inside a contact law, by class name: every
    concrete subclass (at any depth) of `AbstractContact`, `AbstractFriction` and
    `AbstractRegularisation` that has been imported (`_entries.file_types`). Nothing else
    is ever constructed from a file; a name two such classes share is refused (`None`
    marks it)."""
    found = {}
    for root in (AbstractContact, AbstractFriction, AbstractRegularisation):
        for name, cls in file_types(root).items():
            found[name] = cls if found.get(name, cls) is cls else None
    return found


def json_text(value) -> str:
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


def encode(result) -> tuple[dict, dict, dict, dict]:
    """`(variables, coordinates, attrs, nested)` of one result; nested: group -> module."""
    import xarray as xr  # noqa: F401  (fail early with a clear ImportError)

    cls = type(result)
    layout = layout_of(cls)
    members = tuple(layout.members(result)) if layout.members else ("member",)
    axes = layout.axes(result) if layout.axes else {}
    variables, coords, attrs, nested, kinds = {}, {}, {}, {}, {}
    for field in dataclasses.fields(result):
        name, value = field.name, getattr(result, field.name)
        kind = _kind(value)
        kinds[name] = kind
        if isinstance(value, AbstractModel):
            # A model other than the paper's rotor: a result's `params`, or a fit's `start`.
            kind = kinds[name] = "model"
            _encode_model(name, value, variables, attrs)
            continue
        if kind == "params":
            _encode_params(name, value, variables, attrs, layout, members)
        elif kind == "contact":
            encode_law(name, value, attrs)
        elif kind == "arrays":
            _encode_arrays(name, value, axes.get(name), variables, coords, attrs, layout)
        elif kind == "array":
            a = np.asarray(value)
            dims = dims_for(name, a.ndim, layout, members)
            # A model's whole state (`Layout.states`) is no (ux, ux', uy, uy').
            dims = tuple(
                "state" if d == "component" and n != len(STATE) else d
                for d, n in zip(dims, a.shape, strict=True)
            )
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
            attrs[name] = json_text(value)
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
    attrs[f"{name}.arrays"] = json_text(list(keys))


def _encode_params(
    name, params: RotorParams, variables, attrs, layout: Layout, members=("member",)
) -> None:
    shape = np.shape(params.m)
    attrs[f"{name}.shape"] = json_text(list(shape))
    for field in dataclasses.fields(params):
        a = np.asarray(getattr(params, field.name), dtype=np.float64)
        flat = a.ravel()
        if a.ndim == 0 or np.all(flat == flat[0]):
            attrs[f"{name}.{field.name}"] = float(flat[0]) if flat.size else float("nan")
        else:
            dims = dims_for(name, a.ndim, layout, members)
            variables[f"{name}.{field.name}"] = (
                dims,
                a,
                {
                    "units": PARAM_UNITS.get(field.name, ""),
                    "long_name": PARAM_NAMES.get(field.name, field.name),
                },
            )
    attrs.setdefault("parameter_units", ", ".join(f"{k}: {v}" for k, v in PARAM_UNITS.items()))


def _encode_model(name, model, variables, attrs) -> None:
    """A model (maybe batched over members) by its file layout (`file_entries`):
    `<name>.type`, its class name; each static entry as the JSON attribute
    `<name>.<entry>`; each array entry as the variable `<name>.<entry>` with dimensions of
    its own (`<name>_<entry>_<i>`), bit for bit."""
    try:
        check_file_type(type(model), "the model")
        static, arrays = model.file_entries()
    except TypeError as error:
        raise TypeError(f"rotorjax.save: cannot save the field {name}: {error}") from None
    attrs[f"{name}.type"] = type(model).__name__
    for key, value in static.items():
        attrs[f"{name}.{key}"] = json_text(value)
    for key, value in arrays.items():
        if key in static:
            raise TypeError(f"rotorjax.save: {name}.{key} is both a static and an array entry")
        if value is not None:  # None: an array the model does not have (a basis)
            a = np.asarray(value)
            dims = tuple(f"{name}_{key}_{i}" for i in range(a.ndim))
            variables[f"{name}.{key}"] = (dims, a, {})


def dataset(variables, coords, attrs):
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
    variables, coords, attrs, _ = encode(result)
    ds = dataset(variables, coords, attrs)
    ds.attrs.update(file_attrs(type(result).__name__))
    return ds


def file_attrs(type_name: str) -> dict:
    return {
        "title": f"rotorjax {type_name}",
        "rotorjax.format": FORMAT,
        "rotorjax.format_version": FORMAT_VERSION,
        "rotorjax.version": VERSION,
        "source": "rotorjax, a JAX simulator of rotor-stator rub (Varney & Green 2015 model)",
        "history": f"written {datetime.datetime.now(datetime.UTC).isoformat()}",
    }


_LAW_META = ("type", "fields")


def encode_law(prefix: str, module, attrs: dict) -> None:
    cls = type(module)
    if module_types().get(cls.__name__) is not cls:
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
            encode_law(key, value, attrs)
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
            attrs[key] = value if kinds[f.name] != "json" else json_text(value)
        else:
            kinds[f.name] = "json"
            attrs[key] = json_text(value)
    attrs[f"{prefix}.fields"] = json.dumps(kinds)


class AbstractSavable(eqx.Module):
    """A result that `rotorjax.save` writes and `to_xarray` lays out, by its registered
    `Layout`."""

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        return to_xarray(self)
