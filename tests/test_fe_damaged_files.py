"""Damaged and modified files of finite-element rotors: every entry of an `FERotor`'s layout
is checked against the others on load (the node lists against the unbalance masses, the
basis against M, K and `modes`, each leaf's shape against its member's, the states' width
against the model's state), so that a damaged file is a `FileError` naming the entry, never
a model that loads with other numbers.

The files are real `rotorjax.save` files of results built from their fields (no solve runs
here), edited with netCDF4-python in place or rewritten with xarray where a variable changes
its shape."""

import equinox as eqx
import jax
import jax.numpy as jnp
import netCDF4
import numpy as np
import pytest
import xarray as xr
from _responses import response_of
from test_fe import _beam_rotor_matrices

import rotorjax as rj

M1 = np.diag([10.0, 10, 0.1, 0.1])
K1 = np.diag([1e6, 1e6, 1e4, 1e4])
ONE_NODE = dict(rub_node=0, delta=1e-4, kc=1e7, mu=0.1, imbalance={0: (1e-3, 0.0)})
STATOR = dict(stator_mass=2.0, stator_kx=3e6, stator_ky=3e6)


def _beam(**kwargs):
    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)
    return rj.FERotor(
        M, K, C, G, rub_node=1, delta=2e-5, kc=1e6, mu=0.1, imbalance={1: (2e-4, 0.7)}, **kwargs
    )


def _response(rotor, members=None):
    """A `Response` of `rotor` built from its fields: one, or a batch of `members` whose kc
    differ (every leaf along `member`, as a sweep stores its rotor)."""
    lead = () if members is None else (members,)
    if members is not None:
        rotor = jax.tree.map(lambda a: jnp.broadcast_to(a, lead + a.shape), rotor)
        rotor = _with(rotor, kc=jnp.linspace(1e6, 3e6, members))

    return response_of(rotor, lead, state_size=rotor.state_size, states=True)


def _with(rotor, **leaves):
    names = list(leaves)
    return eqx.tree_at(lambda r: [getattr(r, k) for k in names], rotor, list(leaves.values()))


def _sweep(rotor, members=3):
    """A kc sweep of `rotor` built from its fields: `members` members."""
    batch = _response(rotor, members)
    return rj.Sweep(
        name="kc",
        values=batch.params.kc,
        params=batch.params,
        speed=batch.speed,
        direction=jnp.zeros(members, jnp.int32),
        poincare=batch.poincare,
        final_state=batch.final_state,
        success=batch.success,
        result=batch.result,
        num_steps=batch.num_steps,
        num_rejected=batch.num_rejected,
        revolutions=3,
        mode="independent",
    )


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fe_files")
    one_node = rj.FERotor(M1, K1, 1e-4 * K1, **ONE_NODE)
    results = {
        "full": _response(one_node),
        "reduced": _response(_beam(modes=2, probe_nodes=(0,))),
        "stator": _response(rj.FERotor(M1, K1, 1e-4 * K1, **ONE_NODE, **STATOR)),
        "batch": _response(one_node, members=3),
        "sweep": _sweep(one_node),
    }
    return {name: rj.save(result, folder / f"{name}.nc") for name, result in results.items()}


def test_intact_fe_files_load_as_saved(saved):
    reduced = rj.load(saved["reduced"]).params
    assert (
        reduced.modes == 2 and reduced.basis.shape == _beam(modes=2, probe_nodes=(0,)).basis.shape
    )
    np.testing.assert_array_equal(reduced.basis, _beam(modes=2, probe_nodes=(0,)).basis)
    assert rj.load(saved["stator"]).params.state_size == 12
    for name in ("batch", "sweep"):
        np.testing.assert_array_equal(rj.load(saved[name]).params.kc, np.linspace(1e6, 3e6, 3))


def _edited(source, tmp_path, attrs=None, variables=None):
    """A copy of `source` with attributes set (None: removed) and variables replaced by
    `(dims, values)` (None: dropped)."""
    path = tmp_path / f"damaged_{source.name}"
    ds = rj._io.open_dataset(source)
    for key, value in (variables or {}).items():
        ds = ds.drop_vars(key) if value is None else ds.assign({key: xr.Variable(*value)})
    for key, value in (attrs or {}).items():
        if value is None:
            del ds.attrs[key]
        else:
            ds.attrs[key] = value
    ds.to_netcdf(path)
    return path


def _basis(scale=1.0, columns=None, value=None):
    T = np.asarray(_beam(modes=2, probe_nodes=(0,)).basis) * scale
    if value is not None:
        T = np.full_like(T, value)
    return T if columns is None else T[:, :columns]


# (file, damaged attributes, damaged variables, the entry the refusal names)
DAMAGES = {
    "modes on a full-order file": ("full", {"params.modes": "2"}, {}, "params.modes"),
    "modes null on a reduced file": ("reduced", {"params.modes": "null"}, {}, "params.modes"),
    "unbalance nodes emptied": ("full", {"params.imbalance_nodes": "[]"}, {}, "imbalance_nodes"),
    "more unbalance nodes than masses": (
        "full",
        {"params.imbalance_nodes": "[0, 0]"},
        {},
        "params.imbalance_nodes",
    ),
    "basis of NaN": ("reduced", {}, {"params.basis": (("r", "c"), _basis(value=np.nan))}, "basis"),
    "basis of zeros": ("reduced", {}, {"params.basis": (("r", "c"), _basis(0.0))}, "params.basis"),
    "basis doubled": ("reduced", {}, {"params.basis": (("r", "c"), _basis(2.0))}, "params.basis"),
    "basis with columns missing": (
        "reduced",
        {},
        {"params.basis": (("r", "c"), _basis(columns=3))},
        "params.basis",
    ),
    "basis with wrong rows": (
        "reduced",
        {},
        {"params.basis": (("r", "c"), _basis()[:-4])},
        "params.basis",
    ),
    "basis dropped": ("reduced", {}, {"params.basis": None}, "params.modes"),
    "states of the wrong width": (
        "full",
        {},
        {"states": (("tau", "s"), np.zeros((4, 6)))},
        "states",
    ),
    "final state of the wrong width": (
        "reduced",
        {},
        {"final_state": (("s",), np.zeros(24))},
        "final_state",
    ),
    "sweep kc with 5 members for 3": (
        "sweep",
        {},
        {"params.kc": (("five",), np.linspace(1e6, 3e6, 5))},
        "params.kc",
    ),
    "batch kc with 5 members for 3": (
        "batch",
        {},
        {"params.kc": (("five",), np.linspace(1e6, 3e6, 5))},
        "params.kc",
    ),
    "sweep final states of the wrong width": (
        "sweep",
        {},
        {"final_state": (("member", "s"), np.zeros((3, 6)))},
        "final_state",
    ),
    "sweep M with 5 members for 3": (
        "sweep",
        {},
        {"params.M": (("five", "a", "b"), np.broadcast_to(M1, (5, 4, 4)))},
        "params.M",
    ),
    "flexible stator fields dropped": (
        "stator",
        {},
        {f"params.{k}": None for k in rj._model._fe._stator.STATOR_FIELDS},
        "final_state",
    ),
}


@pytest.mark.parametrize("case", list(DAMAGES))
def test_damaged_fe_file_is_a_file_error_naming_the_entry(saved, tmp_path, case):
    source, attrs, variables, entry = DAMAGES[case]
    path = _edited(saved[source], tmp_path, attrs, variables)
    with pytest.raises(rj._io.FileError) as error:
        rj.load(path)
    message = str(error.value)
    assert str(path) in message and entry in message, message


def test_a_basis_differing_by_the_eigensolvers_conventions_loads(saved, tmp_path):
    """Another machine's basis: signs flipped and the first pair of modes rotated (an
    isotropic shaft's x and y modes repeat, so an eigensolver may return any rotation of
    them). It spans what M, K and modes give, orthonormal in M: loaded as stored."""
    T = _basis()
    c, s = np.cos(0.3), np.sin(0.3)
    turned = T.copy()
    turned[:, 0], turned[:, 1] = c * T[:, 0] - s * T[:, 1], s * T[:, 0] + c * T[:, 1]
    turned[:, 2:] *= -1.0
    M = np.asarray(_beam().M)
    np.testing.assert_allclose(turned.T @ M @ turned, np.eye(T.shape[1]), atol=1e-10)
    path = _edited(saved["reduced"], tmp_path, variables={"params.basis": (("r", "c"), turned)})
    np.testing.assert_array_equal(rj.load(path).params.basis, turned)


def test_netcdf_edit_in_place_of_a_node_is_refused(saved, tmp_path):
    # The rub node moved to the probe's: a model the stored basis was not computed for.
    path = tmp_path / "moved.nc"
    path.write_bytes(saved["reduced"].read_bytes())
    with netCDF4.Dataset(path, "a") as ds:
        ds.setncattr("params.rub_node", "2")
    with pytest.raises(rj._io.FileError, match="params.basis"):
        rj.load(path)
