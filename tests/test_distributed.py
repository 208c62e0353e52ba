"""A sweep across two JAX processes on localhost (CPU devices, gloo collectives) against a
one-process run; only process 0 writes the store; a run killed mid-way resumes, the missing
chunks recomputed."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _distributed_case import run

HERE = Path(__file__).resolve().parent
TIMEOUT = 600


def _port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _launch(tmp_path, store, out, kind, pause=None):
    port = _port()
    env = dict(os.environ)
    env.pop("XLA_FLAGS", None)  # one CPU device per process
    env["JAX_NUM_CPU_DEVICES"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(HERE.parent), str(HERE), env.get("PYTHONPATH", "")])
    procs = []
    for process in (0, 1):
        args = [
            sys.executable,
            str(HERE / "_distributed_worker.py"),
            str(process),
            str(port),
            str(store),
            str(out),
            kind,
        ] + ([] if pause is None else [str(pause)])
        log = open(tmp_path / f"{kind}-{process}-{time.monotonic_ns()}.log", "w")
        procs.append(
            (
                subprocess.Popen(
                    args, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
                ),
                log,
            )
        )
    return procs


def _wait(procs):
    for proc, log in procs:
        try:
            proc.wait(timeout=TIMEOUT)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            log.close()
    for proc, log in procs:
        if proc.returncode != 0:
            pytest.fail(
                f"a worker failed (exit {proc.returncode}):\n" + Path(log.name).read_text()[-3000:]
            )


def _compare(out, single, exponents, bound):
    with np.load(out) as data:
        assert np.all(data["success"])
        delta = float(np.asarray(single.params.delta).ravel()[0])
        # The same members on other devices round differently in the last bit now and then
        # (the sweep docstring), which adaptive steps carry on: to integration error. With
        # exponents, on the contracting members: where the exponent is positive such a bit
        # grows without bound, and no two integrations agree pointwise.
        apart = np.abs(data["poincare"] - np.asarray(single.poincare)).max(axis=(-2, -1))
        if exponents:
            apart = apart[np.asarray(single.lyapunov) < 0]
        assert apart.max() < bound * delta
        if exponents:
            np.testing.assert_allclose(
                data["lyapunov"], np.asarray(single.lyapunov), rtol=0, atol=1e-3
            )


@pytest.mark.slow
def test_map_across_two_processes_equals_one_process(tmp_path):
    store = tmp_path / "store"
    _wait(_launch(tmp_path, store, tmp_path / "map.npz", "map"))
    # Measured: the 9 contracting members' Poincaré points within 6.8e-8 delta (bound
    # 1e-6), exponents within 1e-3 (bound).
    _compare(tmp_path / "map.npz", run("map"), exponents=True, bound=1e-6)
    assert sorted(p.name for p in store.iterdir()) == [
        "chunk-000000.json",
        "chunk-000000.npz",
        "sweep.json",
    ]


@pytest.mark.slow
def test_killed_two_process_sweep_resumes(tmp_path):
    store = tmp_path / "store"
    procs = _launch(tmp_path, store, tmp_path / "killed.npz", "plain", pause=120)
    deadline = time.monotonic() + TIMEOUT
    while not (store / "chunk-000000.json").exists():
        assert time.monotonic() < deadline and all(p.poll() is None for p, _ in procs)
        time.sleep(0.5)
    for proc, log in procs:  # kill both mid-run (process 0 sleeps after chunk 0)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        log.close()
    assert not (tmp_path / "killed.npz").exists()
    assert not (store / "chunk-000001.json").exists()
    _wait(_launch(tmp_path, store, tmp_path / "resumed.npz", "plain"))
    assert all((store / f"chunk-00000{i}.json").exists() for i in range(4))
    # Measured: 1.1e-5 delta apart (the chunks of 4 members padded to 8 lanes per device
    # against the test's own device layout); bound 1e-4 delta.
    _compare(tmp_path / "resumed.npz", run("plain"), exponents=False, bound=1e-4)
