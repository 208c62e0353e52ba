"""The sweep store: resume after a kill, refuse a different sweep, distrust corrupt chunks."""

import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import rotorjax
from rotorjax import presets
from rotorjax._batch._store import SweepStore

ROOT = Path(__file__).resolve().parents[1]
VALUES = [1.3, 1.54, 1.8]
SETTINGS = dict(revolutions=8, keep=2, chunk_size=1, progress=False)


def _sweep(store=None, **overrides):
    settings = dict(SETTINGS, **overrides)
    return rotorjax.sweep(
        presets.symmetric(1, c=4820.0), "speed_ratio", VALUES, store=store, **settings
    )


def _assert_same(a, b):
    for field in ("poincare", "final_state", "success", "result", "num_steps", "num_rejected"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


@pytest.fixture(scope="module")
def uninterrupted():
    return _sweep()


@pytest.mark.slow
def test_killed_sweep_resumes_to_the_same_arrays(tmp_path, uninterrupted):
    store = tmp_path / "store"
    # The child writes chunk 0, then stalls inside the next write; we SIGKILL it there,
    # so it dies with no chance to clean up, as in a crash or a lost node.
    script = textwrap.dedent(
        f"""
        import time, rotorjax
        from rotorjax import presets
        from rotorjax._batch import _store
        write = _store.SweepStore.write
        def slow_write(self, index, arrays):
            write(self, index, arrays)
            time.sleep(600)
        _store.SweepStore.write = slow_write
        rotorjax.sweep(presets.symmetric(1, c=4820.0), "speed_ratio", {VALUES},
                       store={str(store)!r}, **{SETTINGS!r})
        """
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT), JAX_PLATFORMS="cpu")
    child = subprocess.Popen([sys.executable, "-c", script], env=env)
    try:
        deadline = time.monotonic() + 300
        while not (store / "chunk-000000.json").exists():
            assert child.poll() is None, "the sweep process ended before writing a chunk"
            assert time.monotonic() < deadline, "no chunk written in time"
            time.sleep(0.2)
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert not (store / "chunk-000001.json").exists()
    first = store / "chunk-000000.npz"
    stamp = first.stat().st_mtime_ns

    resumed = _sweep(store)
    _assert_same(resumed, uninterrupted)
    assert first.stat().st_mtime_ns == stamp, "the finished chunk was recomputed"
    assert (store / "chunk-000002.json").exists()

    # A second call computes nothing and returns the same arrays.
    again = _sweep(store)
    _assert_same(again, uninterrupted)


def test_a_different_sweep_is_refused(tmp_path, uninterrupted):
    store = tmp_path / "store"
    _sweep(store)
    with pytest.raises(ValueError, match=r"different sweep.*revolutions: store has 8"):
        _sweep(store, revolutions=9)
    with pytest.raises(ValueError, match="different sweep"):
        rotorjax.sweep(
            presets.symmetric(1, c=4000.0), "speed_ratio", VALUES, store=store, **SETTINGS
        )
    stranger = tmp_path / "not-a-store"
    stranger.mkdir()
    (stranger / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        _sweep(stranger)


def test_truncated_chunk_is_recomputed(tmp_path, uninterrupted):
    store = tmp_path / "store"
    _sweep(store)
    middle = store / "chunk-000001.npz"
    data = middle.read_bytes()
    middle.write_bytes(data[: len(data) // 2])  # a crash mid-write of the data file
    with pytest.warns(UserWarning, match="chunk 1 .*checksum mismatch"):
        resumed = _sweep(store)
    _assert_same(resumed, uninterrupted)
    assert middle.read_bytes() == data


def test_store_is_read_without_unpickling(tmp_path):
    store = SweepStore(tmp_path / "s", {"kind": "test"})
    buffer = io.BytesIO()
    np.savez(buffer, poincare=np.array([{"evil": 1}], dtype=object))
    data = buffer.getvalue()
    (tmp_path / "s" / "chunk-000000.npz").write_bytes(data)
    record = {"hash": store.hash, "index": 0, "sha256": hashlib.sha256(data).hexdigest()}
    (tmp_path / "s" / "chunk-000000.json").write_text(json.dumps(record))
    with pytest.warns(UserWarning, match="not usable"):
        assert store.read(0, {"poincare": (1,)}) is None
    # A well-formed chunk reads back exactly.
    arrays = {"poincare": np.arange(6.0).reshape(1, 2, 3)}
    store.write(1, arrays)
    back = store.read(1, {"poincare": (1, 2, 3)})
    np.testing.assert_array_equal(back["poincare"], arrays["poincare"])
    with pytest.warns(UserWarning, match="shape"):
        assert store.read(1, {"poincare": (2, 2, 3)}) is None


@pytest.mark.slow
def test_follow_sweep_resumes_from_the_stored_state(tmp_path):
    store = tmp_path / "store"

    def run(store=None):
        return rotorjax.sweep(
            presets.symmetric(1, c=4820.0),
            "speed_ratio",
            VALUES[:2],
            mode="follow",
            store=store,
            **SETTINGS,
        )

    full = run(store)
    # Lose the second chunk, as if the run had died after the first: the resumed run must
    # start its second members from the state stored with the first chunk.
    (store / "chunk-000001.json").unlink()
    (store / "chunk-000001.npz").unlink()
    _assert_same(run(store), full)
    _assert_same(run(), full)


@pytest.mark.slow
def test_balanced_sweep_orders_by_cost_and_resumes(tmp_path):
    """`balance=True`: the members run in the order of their step counts over a short
    solve (kept in the store), the results come back in the members' own order, equal to
    an unbalanced sweep's, and a store with a lost chunk resumes to the same arrays."""
    base = presets.symmetric(1, c=4820.0)
    # 0.5 and 0.6: off the stator (cheap); 1.3-1.54: rubbing (more steps per revolution).
    values = [1.54, 0.5, 1.3, 0.6, 1.45, 1.5, 0.55, 1.4]
    settings = dict(revolutions=6, keep=2, chunk_size=2, progress=False)
    plain = rotorjax.sweep(base, "speed_ratio", values, balance=False, **settings)
    store = tmp_path / "balanced"
    balanced = rotorjax.sweep(base, "speed_ratio", values, balance=True, store=store, **settings)
    np.testing.assert_array_equal(balanced.values, plain.values)
    delta = float(base.delta)
    # Other chunk neighbours round differently in the last bit: integration error.
    np.testing.assert_allclose(
        np.asarray(balanced.poincare), np.asarray(plain.poincare), rtol=0, atol=1e-6 * delta
    )
    with np.load(store / "order.npz") as npz:
        order = npz["order"]
    assert sorted(order.tolist()) == list(range(len(values)))
    # The three members off the stator take the fewest steps: they run first.
    assert set(np.asarray(values)[order[:3]]) == {0.5, 0.55, 0.6}
    # Lose a chunk: the resumed sweep recomputes it and places every member as before.
    (store / "chunk-000001.json").unlink()
    resumed = rotorjax.sweep(base, "speed_ratio", values, balance=True, store=store, **settings)
    _assert_same(resumed, balanced)
    # A store whose order is lost cannot place its chunks: refused, not mixed up.
    (store / "order.json").unlink()
    with pytest.raises(ValueError, match="member order"):
        rotorjax.sweep(base, "speed_ratio", values, balance=True, store=store, **settings)


def test_the_code_fingerprint_covers_every_module_of_the_batch_runner():
    """A store's `code` covers every module that takes part in a sweep's chunks: all of
    `_batch` but the maps and the result type, which read a finished sweep; and the digest
    is a function of the sources alone (the same tree, the same value)."""
    from rotorjax._batch import _fingerprint

    batch = Path(rotorjax.__file__).parent / "_batch"
    modules = {f"_batch/{p.name}" for p in batch.glob("*.py")}
    readers = {"_batch/__init__.py", "_batch/_maps.py", "_batch/_result.py"}
    assert modules - readers == {n for n in _fingerprint.ARITHMETIC if n.startswith("_batch/")}
    assert _fingerprint.code_fingerprint() == _fingerprint.code_fingerprint()
