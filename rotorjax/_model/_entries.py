r"""A model's file layout: the entries of an equinox module, and the module rebuilt from them.

A file (`rotorjax.save`) holds a model (a result's `params`) as its class name and its entries
(`AbstractModel.file_entries`): static entries, JSON values (nodes, names, the layout), and
array entries, netCDF variables kept bit for bit. This module writes the default layout of
any equinox module and rebuilds the module from it (`AbstractModel.from_file_entries`).

**The default layout** of a module at the prefix `p` (`""` for the model itself; keys are
joined by `"."`), e.g. a model with a tuple of `Rub`s:

    fields = {"k_1": "array", "rubs": ["module", "module"]}
    k_1                                  (array entry)
    rubs.0.type = "Rub"
    rubs.0.fields = {"delta": "array", ..., "stator": "value", "node": "value", ...}
    rubs.0.delta                         (array entry)
    rubs.0.node = 0,  rubs.0.stator = null

- `p.fields` (static): each field -> how it is stored: `"array"` (a JAX array),
  `"ndarray"` (a NumPy array), `"numpy_scalar"` (a NumPy scalar), `"value"` (a static
  JSON entry: None, a bool, a number, a string or a tuple of them), `"module"` (an
  equinox module, a block of its own at `p.<field>`), or a list of these (a tuple, item
  `i` at `p.<field>.<i>`);
- `p.type` (static, for a nested module): its class name;
- `p.<field>`: the field's value, an array entry (real numbers, integers or floats) or a
  static entry.

**Types** are looked up by class name among the imported subclasses of the classes marked
`file_root` (the model interface, force elements, `Stator`, the contact laws), never
imported by name; a name two such classes share is refused.

**Validation** on rebuilding: a module whose constructor takes its fields by name (an
equinox dataclass's own `__init__`, `Rub`'s, `Stator`'s, a contact law's) is built by
it, for each member of a batch, and must give back the stored fields; any other (a model
whose constructor takes other arguments) is put together field by field and its
`__check_init__` run. The model is returned put together from the stored values
themselves, so that every leaf is the file's (a NumPy array stays one). A failure is an
`EntryError` naming the entry.
"""

import dataclasses
import inspect
import re

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._params import ParameterError

_ROOTS: list[type] = []
_META = ("type", "fields")
_ARRAYS = ("array", "ndarray", "numpy_scalar")


class EntryError(ValueError):
    """A model's file entry that cannot be rebuilt: `entry` (its key, without the model's
    prefix), `problem` (what is wrong, e.g. "is missing") and `kind` ("attribute" for a
    static entry, "variable" for an array entry, None where the entry says)."""

    def __init__(self, entry: str, problem: str, kind: str | None = None):
        super().__init__(f"{entry} {problem}")
        self.entry, self.problem, self.kind = entry, problem, kind


def file_root(cls: type) -> type:
    """Mark `cls` (a class decorator) as a root of the types a file may name: its imported
    subclasses, at any depth, are looked up by class name (`file_types`)."""
    _ROOTS.append(cls)
    return cls


def file_types(root: type | None = None) -> dict[str, type | None]:
    """The types a file may name, by class name: `root` and its imported subclasses (at any
    depth), or every `file_root`'s, but abstract classes; None marks a name two of them
    share."""
    found, seen = {}, set()
    todo = list(_ROOTS if root is None else [root])
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.add(cls)
        if not inspect.isabstract(cls):
            found[cls.__name__] = cls if found.get(cls.__name__, cls) is cls else None
        todo.extend(cls.__subclasses__())
    return found


def file_type(name, key: str, root: type | None = None) -> type:
    """The registered class named `name` (the entry `key` holds it), a subclass of `root`
    (every `file_root` when None); an `EntryError` naming `key` otherwise, which says that
    the class must be defined, its module imported, before `load`."""
    types = file_types(root)
    cls = types.get(name) if isinstance(name, str) else None
    if cls is None:
        what = (
            "a class a model may hold (a force element, a Stator, a contact law)"
            if root is None
            else f"a subclass of {root.__name__}"
        )
        shared = " (a name two classes share)" if isinstance(name, str) and name in types else ""
        raise EntryError(
            key,
            f"names {name!r}{shared}, which is not {what} defined in this process: define "
            "the class (import the module that defines it) before load",
            "attribute",
        )
    return cls


def _key(prefix: str, name) -> str:
    return f"{prefix}.{name}" if prefix else str(name)


def _plain(value) -> bool:
    """Whether `value` is a static JSON value of the default layout."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    return isinstance(value, tuple) and all(_plain(v) for v in value)


def check_file_type(cls: type, where: str) -> None:
    """Refuse (`TypeError`) to save `where`, of class `cls`, unless a file can name it: a
    registered type (`file_types`) whose name no other shares."""
    if file_types().get(cls.__name__) is not cls:
        raise TypeError(
            f"{where} is a {cls.__module__}.{cls.__qualname__}, which a file names by its class "
            "name: it must be a subclass of AbstractModel, AbstractElement, Stator or a "
            "contact-law class, and its name unique among them"
        )


def module_entries(module: eqx.Module, prefix: str = "") -> tuple[dict, dict]:
    """The default layout's (static entries, array entries) of `module` at `prefix` (module
    docstring): with `<prefix>.type` unless `prefix` is "" (a model, whose class name the
    file holds beside). A nested module's class must be a registered type. **Raises:**
    `TypeError` naming the field for a value the layout does not hold (a list, a dict, a
    complex or boolean array, a function)."""
    static, arrays = {}, {}
    if prefix:  # a nested module's block: its class name too
        check_file_type(type(module), prefix)
        static[_key(prefix, "type")] = type(module).__name__
    static[_key(prefix, "fields")] = _fields_entries(module, prefix, static, arrays)
    return static, arrays


def _fields_entries(module, prefix: str, static: dict, arrays: dict) -> dict:
    kinds = {}
    for f in dataclasses.fields(module):
        if f.name in _META:
            raise TypeError(f"the field {_key(prefix, f.name)} has a name a file reserves")
        kinds[f.name] = _entries_of(getattr(module, f.name), _key(prefix, f.name), static, arrays)
    return kinds


def _entries_of(value, key: str, static: dict, arrays: dict):
    """Put `value` at `key`; its kind."""
    if isinstance(value, (jax.Array, np.ndarray, np.generic)):
        if np.asarray(value).dtype.kind not in "iuf":
            raise TypeError(
                f"the field {key} is a {np.asarray(value).dtype} array; the default file "
                "layout holds real arrays (floats or integers)"
            )
        arrays[key] = value
        if isinstance(value, jax.Array):
            return "array"
        return "ndarray" if isinstance(value, np.ndarray) else "numpy_scalar"
    if isinstance(value, eqx.Module):
        check_file_type(type(value), key)
        static[_key(key, "type")] = type(value).__name__
        static[_key(key, "fields")] = _fields_entries(value, key, static, arrays)
        return "module"
    if _plain(value):
        static[key] = value
        return "value"
    if isinstance(value, tuple):
        return [_entries_of(v, _key(key, i), static, arrays) for i, v in enumerate(value)]
    raise TypeError(
        f"the field {key} is a {type(value).__name__}; the default file layout holds "
        "arrays, numbers, strings, None, equinox modules and tuples of them (a model "
        "holding others defines file_entries and from_file_entries)"
    )


def batch_axes(arrays: dict, members) -> tuple[int, ...]:
    """The member axes that lead every array entry of a batched model (a sweep's), or ()
    for one model: `members` (the result's member axes, or None) where any entry leads
    with them, in which case every entry must (an `EntryError` naming the one that does
    not)."""
    members = tuple(members or ())
    if not members or not any(np.shape(a)[: len(members)] == members for a in arrays.values()):
        return ()
    for key, a in arrays.items():
        if np.shape(a)[: len(members)] != members:
            raise EntryError(
                key,
                f"has shape {list(np.shape(a))}, but the result's members are {list(members)}, "
                "which lead the model's other arrays",
                "variable",
            )
    return members


def module_from_entries(
    cls: type,
    static: dict,
    arrays: dict,
    prefix: str = "",
    lead: tuple = (),
    placed: dict | None = None,
) -> eqx.Module:
    """The module of class `cls` at `prefix` from its default layout's entries (module
    docstring): validated (by its constructor, for each member of the batch `lead`, the
    member axes that lead its arrays; else by its `__check_init__`), then put together from
    the stored values. `placed`, where given, receives the key of each array leaf by its
    id. **Raises:** `EntryError` naming the entry that is missing, of the wrong kind, or
    refused."""
    placed = {} if placed is None else placed
    if not lead:
        return _build(cls, prefix, static, arrays, True, placed)
    for index in np.ndindex(*lead):
        member = {k: np.asarray(a)[index] for k, a in arrays.items()}
        _build(cls, prefix, static, member, True, {})
    return _build(cls, prefix, static, arrays, False, placed)


def nested_from_entries(root: type, static: dict, arrays: dict, prefix: str, lead=()):
    """The module at `prefix` whose class (`<prefix>.type`) is a registered subclass of
    `root` (a contact law's block in an element, say), as `module_from_entries`."""
    key = _key(prefix, "type")
    if key not in static:
        raise EntryError(key, "is missing", "attribute")
    return module_from_entries(file_type(static[key], key, root), static, arrays, prefix, lead)


def _kinds(cls: type, prefix: str, static: dict) -> dict:
    key = _key(prefix, "fields")
    if key not in static:
        raise EntryError(key, "is missing", "attribute")
    kinds = static[key]
    names = [f.name for f in dataclasses.fields(cls)]
    if not isinstance(kinds, dict) or sorted(kinds) != sorted(names):
        raise EntryError(
            key,
            f"must list the fields {names} of a {cls.__name__} with how each is stored, "
            f"got {kinds!r}",
            "attribute",
        )
    return kinds


def _value(kind, key: str, static: dict, arrays: dict, check: bool, placed: dict):
    """The value of kind `kind` at `key`; an array's key recorded in `placed` by its id."""
    if isinstance(kind, (list, tuple)):
        return tuple(
            _value(k, _key(key, i), static, arrays, check, placed) for i, k in enumerate(kind)
        )
    if kind in _ARRAYS:
        if key not in arrays:
            raise EntryError(key, "is missing", "variable")
        a = arrays[key]
        if np.asarray(a).dtype.kind not in "iuf":
            raise EntryError(key, f"must hold real numbers, got {np.asarray(a).dtype}", "variable")
        if kind == "array":
            a = a if isinstance(a, jax.Array) else jnp.asarray(a)
        else:
            a = np.asarray(a) if kind == "ndarray" else np.asarray(a)[()]
        placed[id(a)] = key
        return a
    if kind == "value":
        if key not in static:
            raise EntryError(key, "is missing", "attribute")
        value = static[key]
        if not _plain(value):
            raise EntryError(key, f"must be a JSON number, string, null or list, got {value!r}")
        return value
    if kind == "module":
        type_key = _key(key, "type")
        if type_key not in static:
            raise EntryError(type_key, "is missing", "attribute")
        cls = file_type(static[type_key], type_key)
        return _build(cls, key, static, arrays, check, placed)
    raise EntryError(_key(key.rpartition(".")[0], "fields"), f"stores {key} as unknown {kind!r}")


def _takes_fields(cls: type) -> bool:
    """Whether `cls(**fields)` is its constructor called with its fields: each init field
    a parameter of `__init__`, each required parameter a field."""
    try:
        parameters = list(inspect.signature(cls.__init__).parameters.values())[1:]
    except (TypeError, ValueError):
        return False
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    if any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in parameters):
        return False
    given = {p.name for p in parameters}
    required = {p.name for p in parameters if p.default is p.empty}
    return (
        names <= given and required <= names and names == {f.name for f in dataclasses.fields(cls)}
    )


def _assemble(cls: type, values: dict):
    module = object.__new__(cls)
    for name, value in values.items():
        object.__setattr__(module, name, value)
    return module


def _refusal(prefix: str, values: dict, error: Exception) -> EntryError:
    """The `EntryError` for `error`, raised by the checks of the module at `prefix`: naming
    the field it names (a `ParameterError`'s, possibly prefixed: `stator_mass`; or one its
    message mentions as a word), else the module's layout."""
    name = error.name if isinstance(error, ParameterError) else None
    if name is not None and name not in values:  # a Stator's "stator_mass" names its mass
        name = next((f for f in values if name.endswith(f"_{f}")), None)
    if name not in values:
        text = str(error)
        named = [f for f in values if re.search(rf"\b{re.escape(f)}\b", text)]
        name = max(named, key=len) if named else None
    key = _key(prefix, name) if name is not None else _key(prefix, "fields")
    return EntryError(key, f"is invalid ({type(error).__name__}: {error})")


def _same(a, b) -> bool:
    if jax.tree.structure(a) != jax.tree.structure(b):
        return False
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        numbers = all(
            isinstance(v, (jax.Array, np.ndarray, np.generic, int, float)) for v in (x, y)
        )
        if not numbers:
            if type(x) is not type(y) or x != y:
                return False
            continue
        x, y = np.asarray(x), np.asarray(y)
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=True):
            return False
    return True


def _build(cls: type, prefix: str, static: dict, arrays: dict, check: bool, placed: dict):
    kinds = _kinds(cls, prefix, static)
    values = {
        name: _value(kind, _key(prefix, name), static, arrays, check, placed)
        for name, kind in kinds.items()
    }
    module = _assemble(cls, values)
    if not check:
        return module
    try:
        if _takes_fields(cls):
            built = cls(**values)
        else:
            built = None
            for kls in reversed(cls.__mro__):
                if "__check_init__" in kls.__dict__:
                    kls.__dict__["__check_init__"](module)
    except Exception as error:
        raise _refusal(prefix, values, error) from None
    if built is not None:
        for name, value in values.items():
            if not _same(getattr(built, name), value):
                raise EntryError(
                    _key(prefix, name),
                    f"is {_short(value)}, which the constructor of {cls.__name__} makes "
                    f"{_short(getattr(built, name))} from the file's entries",
                )
    return module


def _short(value) -> str:
    text = repr(jax.tree.map(lambda a: np.asarray(a).tolist() if np.size(a) < 5 else a, value))
    return text if len(text) < 120 else text[:117] + "..."


def check_parameters(model, placed: dict, lead: tuple) -> None:
    """Refuse (an `EntryError` naming the entry, found in `placed`: array key by id) a
    rebuilt model's named parameter (`model.parameters`) out of its range or not one value
    per member of `lead`."""
    for name, parameter in model.parameters.items():
        value = model.parameter(name)
        key = placed.get(id(value), "fields")
        if tuple(np.shape(value)) != tuple(lead):
            raise EntryError(
                key,
                f"holds the parameter {name!r} of shape {list(np.shape(value))}, but the "
                f"model's members are {list(lead)}",
            )
        try:
            parameter.check("load", value)
        except ParameterError as error:
            raise EntryError(key, f"is invalid ({error})") from None
