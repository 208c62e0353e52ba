"""File layouts: how each result type is laid out in a dataset, as data.

A result module registers its type's `Layout` where the class is defined
(`register(Response, Layout(...))`); the file writer and reader look a layout up by type
(`layout_of`), and `load` maps the type name a file records back to the class
(`type_named`). Importing `rotorjax` imports every result module, so every layout is
registered before a user saves or loads. This module imports no result module and no
xarray: it holds records only.
"""

import dataclasses
from collections.abc import Callable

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

REVOLUTION_ATTRS = {"long_name": "shaft revolution k (the state at tau = 2 pi k)", "units": "1"}
"""The attributes of a `revolution` coordinate."""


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
    - `states`: fields whose last axis is the model's whole integrated state, as long as
      the `state_size` of the result's `params` (an `FERotor`'s $(q, q')$ and stator
      states); `load` checks their width against the model it reads.
    """

    dims: dict = dataclasses.field(default_factory=dict)
    units: dict = dataclasses.field(default_factory=dict)
    long_names: dict = dataclasses.field(default_factory=dict)
    coords: tuple = ()
    derived: Callable | None = None
    members: Callable | None = None
    axes: Callable | None = None
    states: tuple = ()


_TYPES: dict[str, type] = {}
_LAYOUTS: dict[type, Layout] = {}


def register(cls: type, layout: Layout) -> None:
    """Make `cls` (an `equinox.Module` result type) savable and loadable with `layout`."""
    if _TYPES.get(cls.__name__, cls) is not cls:
        raise TypeError(f"register: another type named {cls.__name__} is registered")
    _TYPES[cls.__name__] = cls
    _LAYOUTS[cls] = layout


def registered() -> tuple[str, ...]:
    """The names of the registered types, sorted."""
    return tuple(sorted(_TYPES))


def type_named(name: str) -> type:
    """The registered type called `name`; `TypeError` naming the registered ones if none."""
    if name not in _TYPES:
        raise TypeError(
            f"rotorjax: {name} is not a result type that can be saved; registered: "
            f"{', '.join(registered())}"
        )
    return _TYPES[name]


def layout_of(cls: type) -> Layout:
    """The `Layout` registered for `cls`."""
    return _LAYOUTS[type_named(cls.__name__)]


def scalars(*names) -> dict:
    """Fields that are one value per result: a batch of results stacks them along
    `member`."""
    return dict.fromkeys(names, ())


def dims_for(name: str, ndim: int, layout: Layout, members=("member",)) -> tuple[str, ...]:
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
