"""Damaged and modified result files: every refusal a `ValueError` naming the file and the
attribute, fast, without a large allocation; `rotorjax plot` of such a file exits 2 in one
line; `save` into a folder that does not exist says so.

The files are real `rotorjax.save` files edited in place with netCDF4-python, attribute by
attribute: removed, set to garbage, set to a value of the wrong type, or (for shapes)
given an absurd shape. No solve runs here: the results are built from their fields.
"""

import json
import time
import tracemalloc

import jax
import jax.numpy as jnp
import netCDF4
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import _cli
from _responses import response_of

P = rj.presets.symmetric(1, c=4820.0)
# A smoothed Hertzian law: the contact block has nested modules and fields of each kind.
LAW = rj.SmoothContact(width=0.05, law=rj.HertzContact(exponent=1.5))


def _response(params=P, members=None):
    """A small `Response` built from its fields (one, or a batch of `members`)."""
    lead = () if members is None else (members,)

    return response_of(params, lead, contact=LAW, speed=500.0)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """Two intact files: one response, and a batch of three whose kc differs (so that
    params.kc is a variable along `member`)."""
    folder = tmp_path_factory.mktemp("files")
    single = rj.save(_response(), folder / "single.nc")
    batch_params = jax.tree.map(lambda v: jnp.full((3,), v), P)
    batch_params = rj.RotorParams(
        **{
            **{f: getattr(batch_params, f) for f in rj._model._controls.PARAM_FIELDS},
            "kc": jnp.array([7e8, 8e8, 9e8]),
        }
    )
    batch = rj.save(_response(batch_params, members=3), folder / "batch.nc")
    return {"single": single, "batch": batch}


def test_intact_files_load(saved):
    assert rj.load(saved["single"]).contact == LAW
    assert np.asarray(rj.load(saved["batch"]).params.kc).tolist() == [7e8, 8e8, 9e8]


REMOVED = object()
GARBAGE = "#! not @ value {["
# attribute -> {damage kind: value}; REMOVED deletes the attribute.
DAMAGES = {
    "rotorjax.type": {"removed": REMOVED, "garbage": GARBAGE, "wrong type": 7},
    "rotorjax.fields": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": "[1, 2]",
        "wrong kind": '{"poincare": 5}',
        "missing field": '{"poincare": "array"}',
        "unknown kind": '{"poincare": "pickle"}',
    },
    "rotorjax.format_version": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": np.array([1, 2]),
    },
    "params.shape": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": "7",
        "absurd shape": "[100000, 100000]",
        "negative": "[-3]",
        "other shape": "[3]",
        "not integers": "[2.5]",
    },
    "params.kc": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": np.array([1.0, 2.0]),
        "not finite": np.nan,
        "out of range": -1.0,
    },
    "params.m": {"removed": REMOVED, "garbage": GARBAGE, "out of range": 0.0},
    "contact.type": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": 7,
        "not a contact law": "Coulomb",
    },
    "contact.fields": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": "[1]",
        "unknown field": '{"stiffness": "float"}',
    },
    "contact.width": {
        "removed": REMOVED,
        "garbage": GARBAGE,
        "wrong type": np.array([1.0, 2.0]),
        "out of range": 5.0,
    },
    "contact.law.type": {"removed": REMOVED, "garbage": GARBAGE},
    "contact.law.exponent": {"garbage": GARBAGE},
    "contact.law.alpha": {"garbage": GARBAGE},
    "samples_per_revolution": {"removed": REMOVED, "garbage": GARBAGE, "wrong type": 2.5},
    "rtol": {"removed": REMOVED, "garbage": GARBAGE, "wrong type": np.array([1.0, 2.0])},
    "max_steps": {"removed": REMOVED, "garbage": GARBAGE, "wrong type": "4000 steps"},
}
CASES = [(name, kind, value) for name, kinds in DAMAGES.items() for kind, value in kinds.items()]


def _damaged(source, tmp_path, name, value):
    path = tmp_path / f"damaged_{source.name}"
    path.write_bytes(source.read_bytes())
    with netCDF4.Dataset(path, "a") as ds:
        if name in ds.variables:
            if value is REMOVED:
                raise AssertionError("a variable cannot be removed in place")
            ds[name][...] = value
        elif value is REMOVED:
            ds.delncattr(name)
        else:
            ds.setncattr(name, value)
    return path


def _refused(path, name):
    """`load(path)` raises a ValueError naming the file and `name`, in under a second and
    without a large allocation."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(ValueError) as error:
            rj.load(path)
    finally:
        elapsed = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    message = str(error.value)
    assert str(path) in message and name in message, message
    assert elapsed < 1.0
    assert peak < 50e6
    return message


@pytest.mark.parametrize("name, kind, value", CASES, ids=[f"{n}-{k}" for n, k, _ in CASES])
def test_damaged_attribute_is_a_value_error_naming_it(saved, tmp_path, name, kind, value):
    _refused(_damaged(saved["single"], tmp_path, name, value), name)


@pytest.mark.parametrize("value", ["[100000, 100000]", "[2]", "[3, 1]"])
def test_params_shape_must_agree_with_the_data(saved, tmp_path, value):
    # The batch holds three members: any other shape contradicts its variables.
    _refused(_damaged(saved["batch"], tmp_path, "params.shape", value), "params.shape")


def test_missing_variable_is_named(saved, tmp_path):
    path = tmp_path / "no_poincare.nc"
    ds = rj._io.open_dataset(saved["single"])
    ds.drop_vars("poincare").to_netcdf(path)
    _refused(path, "poincare")


def test_missing_nested_group_is_named(saved, tmp_path):
    # A field listed as a nested result (a group of the file) that the file lacks.
    fields = json.loads(rj._io.open_dataset(saved["single"]).attrs["rotorjax.fields"])
    fields["params"] = "module"
    _refused(_damaged(saved["single"], tmp_path, "rotorjax.fields", json.dumps(fields)), "params")


@pytest.mark.parametrize(
    "name, value",
    [("rotorjax.type", REMOVED), ("params.shape", "[9999999]"), ("contact.type", GARBAGE)],
)
def test_plot_of_a_damaged_file_is_exit_2_in_one_line(saved, tmp_path, capsys, name, value):
    path = _damaged(saved["single"], tmp_path, name, value)
    assert _cli.main(["plot", str(path)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotorjax plot: error: "), err
    assert name in err and "Traceback" not in err


def test_save_into_a_missing_folder_says_so(tmp_path):
    target = tmp_path / "missing" / "dir" / "x.nc"
    with pytest.raises(FileNotFoundError, match="does not exist") as error:
        rj.save(_response(), target)
    assert str(target.parent) in str(error.value)
    assert not (tmp_path / "missing").exists()


def test_plot_replaces_earlier_figures_only_with_force(saved, tmp_path, capsys):
    argv = ["plot", str(saved["single"]), "--out", str(tmp_path / "figures"), "--dpi", "20"]
    assert _cli.main(argv) == 0
    figures = sorted((tmp_path / "figures").iterdir())
    assert figures and all(p.name.startswith("single_") for p in figures)
    capsys.readouterr()
    assert _cli.main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--force" in err, err
    assert _cli.main([*argv, "--force"]) == 0


def test_save_onto_a_folder_names_it(tmp_path):
    target = tmp_path / "runs"
    target.mkdir()
    with pytest.raises(IsADirectoryError, match="is a folder") as error:
        rj.save(_response(), target)
    assert str(target) in str(error.value)
    assert target.is_dir() and not any(target.iterdir())
