r"""A model defined outside rotorjax is saved and loaded through the model interface's
default file layout (`AbstractModel.file_entries`, `from_file_entries`), with no code of
its own for files.

`Disc` (below) is a one-disc rotor on isotropic springs with a rub: JAX and NumPy arrays,
a tuple of static values, a string, and a `rotorjax.Rub` with a flexible `Stator` and its
own contact law (a smoothed Hertz law with a JAX-array field and a slip friction law), so
that every kind of the layout is in the file. Its constructor takes other arguments than
its fields (it is rebuilt field by field and checked by its `__check_init__` and its
parameters' ranges); the `Rub`, `Stator` and laws inside are rebuilt by their own
constructors. The results are built from their fields (no solve runs here).

The reference for "exactly" is the saved model itself: the same class, the same pytree
structure (static fields, nested types) and every leaf bit for bit, of the same type (a
NumPy array stays one).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import netCDF4
import numpy as np
import pytest

import rotorjax as rj
from _responses import response_of
from rotorjax._model._interface import AbstractModel, Parameter
from rotorjax._model._params import ParameterError

DELTA = 1e-4


class _DiscField(eqx.Module):
    r"""$u'' = -\frac{c}{m n} u' - \frac{k u - F}{m n^2}$ in $\tau = n t$, per direction,
    $F$ the rub's force (the stator's own states follow the disc's)."""

    model: "Disc"
    contact: rj.AbstractContact
    speed: jax.Array

    def __call__(self, tau, x, args=None):
        p, n = self.model, self.speed
        own = x[4:]
        fx, fy, rates = p.rub.force(p.rub.relative(x[:4], own), own, self.contact, n)
        ax = -p.c / (p.m * n) * x[1] + (fx - p.k * x[0]) / (p.m * n**2)
        ay = -p.c / (p.m * n) * x[3] + (fy - p.k * x[2]) / (p.m * n**2)
        return jnp.concatenate([jnp.stack([x[1], ax, x[3], ay]), rates])

    def switching(self, x):
        return None


class Disc(AbstractModel):
    """A disc (mass `m`, stiffness `k`, damping `c`) with a rub; `table` and `notes` are
    carried along (a NumPy array; static values)."""

    m: jax.Array
    k: jax.Array
    c: jax.Array
    rub: rj.Rub
    table: np.ndarray
    notes: tuple = eqx.field(static=True)
    label: str = eqx.field(static=True)
    state_size = 8

    def __init__(self, mass, stiffness, damping, rub, table, notes=(), label="disc"):
        self.m, self.k, self.c = (jnp.asarray(v, jnp.float64) for v in (mass, stiffness, damping))
        self.rub, self.table, self.notes, self.label = rub, np.asarray(table), notes, label

    def __check_init__(self):
        m = np.asarray(self.m)
        if not np.all(m > 0):
            raise ParameterError("m", f"Disc: m must be > 0, got {m}")

    def vector_field(self, contact, speed, fast_forcing=False):
        return _DiscField(self, contact, jnp.asarray(speed, jnp.float64))

    def initial_state(self):
        return jnp.zeros(8)

    def divergence_bound(self):
        return 100.0 * self.rub.clearance

    @property
    def omega_bar(self):
        return jnp.sqrt(self.k / self.m)

    def output(self, states):
        return jnp.asarray(states)[..., :4]

    @property
    def clearance(self):
        return self.rub.clearance

    @property
    def parameters(self):
        out = {"k": Parameter("k", 0.0, True, unit="N/m"), "c": Parameter("c", unit="N s/m")}
        for local, parameter in self.rub.parameters.items():
            out[f"rub.{local}"] = Parameter(f"rub.{local}", parameter.low, parameter.strict)
        return out

    def parameter(self, name):
        if name not in self.parameters:
            raise self.unknown_parameter("parameter", name)
        if name.startswith("rub."):
            return self.rub.parameter(name.removeprefix("rub."))
        return getattr(self, name)


def _disc():
    law = rj.SmoothContact(
        0.02, rj.HertzContact(1.5, alpha=jnp.asarray(0.3), friction=rj.SlipFriction(0.01))
    )
    rub = rj.Rub(
        0,
        DELTA,
        2e7,
        0.1,
        contact=law,
        stator=rj.Stator(3.0, 5e6, 6e6, cx=20.0),
        stator_offset=(1e-6, -2e-6),
        name="seal",
    )
    return Disc(12.0, 2e6, 150.0, rub, np.arange(6.0).reshape(2, 3), notes=(1, 2.5, "x"))


def _batch(model, members):
    """`members` copies of `model`, every leaf along a leading member axis (as a sweep's
    members are)."""
    return jax.tree.map(lambda a: np.broadcast_to(np.asarray(a), (members, *np.shape(a))), model)


def _response(model, members=None):
    """A `Response` of `model` built from its fields: one, or a batch of `members` (a
    `Disc`'s k differing between them)."""
    lead = () if members is None else (members,)
    size = model.state_size
    if members is not None:
        model = _batch(model, members)
        if isinstance(model, Disc):
            model = eqx.tree_at(lambda d: d.k, model, np.linspace(1e6, 3e6, members))

    return response_of(model, lead, state_size=size, states=True)


def _assert_same(a, b, kinds=True):
    """The same class, structure and leaves (values, dtype, shape), and with `kinds` each
    leaf a NumPy array where the other is."""
    assert type(a) is type(b)
    leaves_a, tree_a = jax.tree.flatten(a)
    leaves_b, tree_b = jax.tree.flatten(b)
    assert tree_a == tree_b  # static fields, nested types
    for x, y in zip(leaves_a, leaves_b, strict=True):
        if kinds:
            assert isinstance(x, jax.Array) == isinstance(y, jax.Array), (type(x), type(y))
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("model_files")
    results = {"one": _response(_disc()), "batch": _response(_disc(), members=3)}
    return {name: (rj.save(r, folder / f"{name}.nc"), r) for name, r in results.items()}


@pytest.mark.parametrize("name", ["one", "batch"])
def test_a_model_defined_here_loads_back_exactly(saved, name):
    """One model, and a batch of three (every leaf along the members, a NumPy leaf staying
    NumPy): the same class, structure and leaves; the file lays the model out by its
    fields, the rub's law and stator in blocks of their own."""
    path, result = saved[name]
    loaded = rj.load(path)
    _assert_same(loaded.params, result.params)
    _assert_same(loaded, result)
    ds = rj._io.open_dataset(path)
    assert ds.attrs["params.type"] == "Disc"
    assert ds.attrs["params.rub.contact.law.friction.type"] == '"SlipFriction"'
    assert "params.rub.stator.kx" in ds.variables and "params.rub.contact.law.alpha" in ds


def _two_rubs():
    """A two-node `FERotor` whose second rub has a flexible stator and its own law, with a
    JAX array among the law's fields."""
    M = np.diag([10.0, 10.0, 0.1, 0.1, 8.0, 8.0, 0.1, 0.1])
    K = np.diag([2e6, 2e6, 1e4, 1e4, 3e6, 3e6, 1e4, 1e4])
    K[0, 4] = K[4, 0] = K[1, 5] = K[5, 1] = -5e5
    law = rj.SmoothContact(0.02, rj.HertzContact(alpha=jnp.asarray(0.3)))
    elements = (
        rj.Rub(0, DELTA, 2e7, 0.1, name="seal_1"),
        rj.Rub(1, DELTA, 2e7, 0.2, contact=law, stator=rj.Stator(2.0, 1e7, 2e7), name="seal_2"),
    )
    return rj.FERotor(M, K, 1e-4 * K, elements=elements, imbalance={0: (1e-4, 0.5)})


@pytest.mark.parametrize("members", [None, 3])
def test_an_fe_rotors_own_law_loads_back_exactly(tmp_path, members):
    """`FERotor`'s own layout holds an element's law as the default layout's block
    (`params.seal_2.contact.*`): one rotor, and a batch of three (the law's fields along
    the members too, as a sweep's are). Its layout gives back JAX arrays."""
    result = _response(_two_rubs(), members)
    loaded = rj.load(rj.save(result, tmp_path / "two_rubs.nc"))
    _assert_same(loaded, result, kinds=members is None)
    ds = rj._io.open_dataset(tmp_path / "two_rubs.nc")
    assert ds.attrs["params.seal_2.contact.law.type"] == '"HertzContact"'
    assert "params.seal_2.contact.law.alpha" in ds.variables


def _edited(source, tmp_path, attrs=(), variables=()):
    """A copy of `source` with attributes set and variables' values replaced, in place
    with netCDF4-python."""
    path = tmp_path / f"edited_{source.name}"
    path.write_bytes(source.read_bytes())
    with netCDF4.Dataset(path, "a") as ds:
        for key, value in dict(attrs).items():
            ds.setncattr(key, value)
        for key, value in dict(variables).items():
            ds.variables[key][...] = value
    return path


def _refusal(path) -> str:
    with pytest.raises(rj._io.FileError) as error:
        rj.load(path)
    message = str(error.value)
    assert str(path) in message
    return message


def test_a_model_type_not_defined_is_refused_naming_the_entry(saved, tmp_path):
    """A file of a model class that this process has not defined (here: renamed), or of a
    nested module's: a `FileError` naming the entry and saying to define the class."""
    path = _edited(saved["one"][0], tmp_path, attrs={"params.type": "Bearing"})
    message = _refusal(path)
    assert "params.type" in message and "'Bearing'" in message
    assert "define the class" in message and "before load" in message
    nested = _edited(saved["one"][0], tmp_path, attrs={"params.rub.stator.type": '"Seal"'})
    message = _refusal(nested)
    assert "params.rub.stator.type" in message and "'Seal'" in message


# (file, attributes, variables, the entry the refusal names): each check of the rebuild.
MODIFIED = {
    # Disc's own __check_init__ (its constructor takes other arguments than its fields).
    "m <= 0": ("one", {}, {"params.m": -1.0}, "params.m"),
    # Disc's parameters' ranges.
    "k <= 0": ("one", {}, {"params.k": 0.0}, "params.k"),
    "one member's k <= 0": ("batch", {}, {"params.k": [1e6, -2e6, 3e6]}, "params.k"),
    # The constructors of the Rub, the Stator and the laws inside.
    "rub delta 0": ("one", {}, {"params.rub.delta": 0.0}, "params.rub.delta"),
    "rub node -1": ("one", {"params.rub.node": "-1"}, {}, "params.rub.node"),
    "stator mass 0": ("batch", {}, {"params.rub.stator.mass": [3.0, 0.0, 3.0]}, "stator.mass"),
    "law width < 0": ("one", {"params.rub.contact.width": "-0.1"}, {}, "params.rub.contact"),
    # The layout itself.
    "a field not listed": ("one", {"params.fields": '{"m": "array"}'}, {}, "params.fields"),
    "a value of another kind": ("one", {"params.label": "[1, {}]"}, {}, "params.label"),
}


@pytest.mark.parametrize("case", list(MODIFIED))
def test_a_modified_model_entry_is_refused_naming_it(saved, tmp_path, case):
    source, attrs, variables, entry = MODIFIED[case]
    message = _refusal(_edited(saved[source][0], tmp_path, attrs, variables))
    assert entry in message, message


def test_a_batch_entry_with_other_members_is_refused_naming_it(saved, tmp_path):
    """A batch's leaf with 5 members for the result's 3."""
    import xarray as xr

    ds = rj._io.open_dataset(saved["batch"][0])
    ds = ds.drop_vars("params.k").assign({"params.k": xr.Variable(("five",), np.ones(5))})
    path = tmp_path / "five.nc"
    ds.to_netcdf(path)
    message = _refusal(path)
    assert "params.k" in message and "[5]" in message


def test_save_refuses_a_field_the_layout_does_not_hold(tmp_path):
    """A dict is none of the layout's kinds: `save` refuses it naming the field, and
    writes nothing."""
    model = _disc()
    model = eqx.tree_at(lambda d: d.table, model, {"a": np.ones(2)})
    with pytest.raises(TypeError, match=r"params: the field table is a dict"):
        rj.save(_response(model), tmp_path / "dict.nc")
    assert not (tmp_path / "dict.nc").exists()
