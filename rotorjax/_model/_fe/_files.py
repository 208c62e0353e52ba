"""An `FERotor`'s file layout: its entries (`FERotor.file_entries`) and the rotor rebuilt
from them (`FERotor.from_file_entries`).

Static entries: `imbalance_nodes`, `probe_node`, `modes`, `probe_nodes` and either the
one-rub shorthand's `rub_node` or `elements` (each element's type, name, node, whether its
stator is flexible and whether it carries its own law). Array entries: `M`, `K`, `C`, `G`,
`imbalance_mass`, `imbalance_phase`, `g`, a reduced rotor's `basis`, and the rub's leaves:
the shorthand's `delta`, `kc`, `mu`, `stator_offset`, `stator_*` (a flexible stator's), or
each element's `"<name>.<field>"` (another element's: its parameters). An element's own contact law is the default layout's
block `"<name>.contact"` (`rotorjax._model._entries`).

The rotor is rebuilt by its constructor, member by member of a batch (a sweep's), and every
entry is checked against the others: the node lists against the unbalance masses, each
leaf's shape against its member's, the member axes against the result's, a basis against
M, K and `modes`.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._contact import AbstractContact
from .._elements._base import AbstractElement
from .._elements._rub import Rub, Stator
from .._entries import EntryError, file_type, module_entries, nested_from_entries
from .._params import ParameterError
from ._stator import STATOR_FIELDS

STATIC = ("imbalance_nodes", "probe_node", "modes", "probe_nodes")
MATRICES = ("M", "K", "C", "G", "imbalance_mass", "imbalance_phase", "g", "basis")
ONE_RUB = ("delta", "kc", "mu", "stator_offset", *STATOR_FIELDS)
RUB = ("delta", "kc", "mu", "stator_offset")
RUB_STATOR = ("stator_mass", "stator_kx", "stator_ky", "stator_cx", "stator_cy")
ELEMENT = ("type", "name", "node", "stator", "contact")


def rotor_file_entries(rotor) -> tuple[dict, dict]:
    """`rotor`'s (static entries, array entries) (module docstring), None for an array it
    has not."""
    static = dict(
        imbalance_nodes=rotor.imbalance_nodes,
        probe_node=rotor.probe_node,
        modes=rotor.modes,
        probe_nodes=rotor.probe_nodes,
    )
    arrays = _own_arrays(rotor)
    elements = rotor.elements
    if _is_shorthand(rotor):
        return dict(rub_node=elements[0].node, **static), arrays
    static["elements"] = [
        dict(
            type=type(e).__name__,
            name=e.name,
            node=e.node,
            stator=e.state_size > 0,
            contact=e.own_law() is not None,
        )
        for e in elements
    ]
    for e in elements:
        if e.own_law() is not None:
            law_static, law_arrays = module_entries(e.own_law(), f"{e.name}.contact")
            static.update(law_static)
            arrays.update(law_arrays)
    return static, arrays


def _is_shorthand(rotor) -> bool:
    """Whether the file writes the one-rub shorthand: a rotor of one `Rub` without its own
    law (the layout is the rub's, so the test is of its type)."""
    one = rotor.elements[0]
    return len(rotor.elements) == 1 and isinstance(one, Rub) and one.own_law() is None


def _own_arrays(rotor) -> dict:
    """The rotor's array entries but its elements' laws': each the leaf itself (None where
    absent), so that `eqx.tree_at` can replace it."""
    arrays = {k: getattr(rotor, k) for k in ("M", "K", "C", "G")}
    arrays.update(imbalance_mass=rotor.imbalance_mass, imbalance_phase=rotor.imbalance_phase)
    arrays.update(g=rotor.g, basis=rotor.basis)
    if _is_shorthand(rotor):
        rub = rotor.elements[0]
        arrays.update(delta=rub.delta, kc=rub.kc, mu=rub.mu, stator_offset=rub.stator_offset)
        flexible = rub.stator is not None
        arrays.update({k: rub.parameter(k) if flexible else None for k in STATOR_FIELDS})
        return arrays
    for e in rotor.elements:
        arrays.update({f"{e.name}.{local}": leaf for local, leaf in e.file_arrays().items()})
    return arrays


def _static(static: dict, key: str):
    if key not in static:
        raise EntryError(key, "is missing", "attribute")
    return static[key]


def _layout(static: dict, arrays: dict):
    """(static names, array names, optional array names, the elements' descriptions or
    None) of the file's rotor. An element other than a `Rub` is its parameters'
    `"<name>.<parameter>"` entries (the arrays that `arrays` holds under its name)."""
    if "elements" not in static:
        return ("rub_node", *STATIC), MATRICES + ONE_RUB, ("basis", *STATOR_FIELDS), None
    elements = static["elements"]
    if (
        not isinstance(elements, (list, tuple))
        or not elements
        or not all(isinstance(e, dict) and set(e) == set(ELEMENT) for e in elements)
    ):
        raise EntryError(
            "elements",
            f"must be a non-empty list of {{{', '.join(ELEMENT)}}}, got {elements!r}",
            "attribute",
        )
    names = list(MATRICES)
    for e in elements:
        if not isinstance(e["name"], str):
            raise EntryError("elements", f"names an element {e!r} without a name")
        if e["type"] != "Rub":
            file_type(e["type"], "elements", AbstractElement)
            names += sorted(k for k in arrays if k.startswith(f"{e['name']}."))
            continue
        extra = RUB_STATOR if e["stator"] else ()
        names += [f"{e['name']}.{field}" for field in RUB + extra]
    return (*STATIC, "elements"), tuple(names), ("basis",), elements


def rotor_from_file_entries(cls, static: dict, arrays: dict, members=None):
    """The `FERotor` (class `cls`) of a file's entries (module docstring), every leaf the
    stored one; `members`: the result's member axes, or None. **Raises:** `EntryError`
    naming the entry, `ParameterError` naming the constructor's argument."""
    static_names, array_names, optional, elements = _layout(static, arrays)
    given = {field: _static(static, field) for field in static_names}
    leaves = {}
    for field in array_names:
        if field not in optional or field in arrays:
            if field not in arrays:
                raise EntryError(field, "is missing", "variable")
            leaves[field] = jnp.asarray(arrays[field], dtype=jnp.float64)
    _check_entries(given, leaves, members)
    nodes = tuple(given["imbalance_nodes"] or ())
    lead = leaves["M"].ndim - 2  # a sweep's member axes

    def build(a, index):
        imbalance = {
            node: (a["imbalance_mass"][k], a["imbalance_phase"][k]) for k, node in enumerate(nodes)
        }
        matrices = {k: a[k] for k in ("M", "K", "C", "G")}
        options = dict(
            probe_node=given["probe_node"],
            modes=given.get("modes"),
            probe_nodes=tuple(given.get("probe_nodes") or ()),
        )
        if elements is None:
            scalars = {k: a[k] for k in ("delta", "kc", "mu", "stator_offset")}
            # A rigid stator's fields are None, not in the file: the constructor's defaults.
            scalars.update({k: a[k] for k in STATOR_FIELDS if k in a})
            model = cls(
                **matrices,
                **scalars,
                g=a["g"],
                imbalance=imbalance,
                rub_node=given["rub_node"],
                **options,
            )
        else:
            member = {k: np.asarray(v)[index] for k, v in arrays.items()}
            rubs = tuple(_element(e, a, static, member) for e in elements)
            model = cls(**matrices, elements=rubs, g=a["g"], imbalance=imbalance, **options)
        # A reduced model's basis: computed by the constructor from M and K, the stored one
        # put in place (bit for bit) once it is checked to be that basis.
        return model.with_basis(a["basis"]) if "basis" in a else model

    shape = leaves["M"].shape[:lead]
    # Each member checked by the constructor; a batch takes the stored leaves as they are.
    models = [build({k: v[index] for k, v in leaves.items()}, index) for index in np.ndindex(shape)]
    _check_shapes(models[0], given, leaves, shape)
    if not lead:
        return models[0]
    names = list(leaves)
    batch = eqx.tree_at(
        lambda m: [_own_arrays(m)[k] for k in names], models[0], list(leaves.values())
    )
    for k, e in enumerate(elements or ()):
        if e["contact"]:  # the law batched as stored
            law = nested_from_entries(
                AbstractContact, static, arrays, f"{e['name']}.contact", tuple(shape)
            )
            batch = eqx.tree_at(lambda m, k=k: m.elements[k].contact, batch, law)
    return batch


def _element(element: dict, a: dict, static: dict, member: dict) -> AbstractElement:
    """A file's element from its description in `elements` and its leaves in `a`: a `Rub`
    (`_rub`), or another element class built as `cls(node, **parameters, name=name)`. A
    value its constructor refuses is an `EntryError` naming the entry."""
    prefix = element["name"]
    try:
        if element["type"] == "Rub":
            return _rub(element, a, static, member)
        cls = file_type(element["type"], "elements", AbstractElement)
        given = {
            k.removeprefix(f"{prefix}."): v for k, v in a.items() if k.startswith(f"{prefix}.")
        }
        try:
            return cls(element["node"], **given, name=prefix)
        except TypeError as error:
            raise EntryError("elements", f"cannot rebuild {element!r} ({error})") from None
    except ParameterError as error:
        key = f"{prefix}.{error.name}"
        raise EntryError(key if key in a else "elements", f"is invalid ({error})") from None


def _rub(element: dict, a: dict, static: dict, member: dict) -> Rub:
    """A file's `Rub` from its description in `elements`, its leaves in `a` and its law's
    block (`<name>.contact`) in `static` and `member` (one member's arrays)."""
    prefix = element["name"]
    law = None
    if element["contact"]:
        law = nested_from_entries(AbstractContact, static, member, f"{prefix}.contact")
    stator = None
    if element["stator"]:
        stator = Stator(*(a[f"{prefix}.{field}"] for field in RUB_STATOR))
    return Rub(
        element["node"],
        a[f"{prefix}.delta"],
        a[f"{prefix}.kc"],
        a[f"{prefix}.mu"],
        contact=law,
        stator=stator,
        stator_offset=a[f"{prefix}.stator_offset"],
        name=prefix,
    )


def _check_entries(static: dict, leaves: dict, members) -> None:
    """What the constructor cannot see: a basis stored for a full-order model or missing
    from a reduced one, node lists that do not match the unbalance masses, member axes
    that are not the result's."""
    modes = static.get("modes")
    if modes is None and "basis" in leaves:
        raise EntryError("modes", "is null (full order), but the file holds its basis")
    if modes is not None and "basis" not in leaves:
        raise EntryError("modes", f"is {modes!r} (reduced), but the file holds no basis")
    nodes = static.get("imbalance_nodes")
    if not isinstance(nodes, tuple | type(None)):
        raise EntryError("imbalance_nodes", f"must be a list of nodes, got {nodes!r}")
    for field in ("imbalance_mass", "imbalance_phase"):
        count = leaves[field].shape[-1] if leaves[field].ndim else None
        if count != len(nodes or ()):
            raise EntryError(
                "imbalance_nodes",
                f"lists {len(nodes or ())} node(s), but the array {field} holds {count} "
                "unbalance(s) per member",
            )
    lead = leaves["M"].shape[:-2]
    if lead and members is not None and lead != tuple(members):
        raise EntryError(
            "M",
            f"has member axes {list(lead)}, but the result's members are {list(members)}",
            "variable",
        )


def _check_shapes(model, static: dict, leaves: dict, lead) -> None:
    """Each stored leaf of the shape of the rebuilt member's (after the member axes `lead`),
    and the static fields as the constructor reads them (sorted nodes, no duplicates)."""
    static_entries, arrays = rotor_file_entries(model)[0], _own_arrays(model)
    for field, value in leaves.items():
        want = tuple(lead) + tuple(np.shape(arrays[field]))
        if tuple(value.shape) != want:
            raise EntryError(
                field,
                f"has shape {list(value.shape)}, but the model's other entries give "
                f"{list(want)} (member axes {list(lead)})",
                "variable",
            )
    for field, value in static.items():
        if field == "elements":  # what the model was built from
            continue
        rebuilt = static_entries[field]
        if (tuple(value) if isinstance(value, tuple | list) else value) != rebuilt:
            raise EntryError(
                field, f"is {value!r}, which the model reads as {rebuilt!r} (unsorted or repeated?)"
            )
