"""One process of the two-process sweep test (tests/test_distributed.py); not a test.

Usage: python _distributed_worker.py PROCESS_ID PORT STORE OUT KIND [PAUSE]

Joins a two-process JAX cluster on localhost (CPU devices, gloo collectives), runs one
sweep across both processes with a store, and (process 0) saves the arrays to OUT. Process 1
refuses to write the store: its `SweepStore.write` raises. With PAUSE, process 0 sleeps
that many seconds after writing chunk 0, so that the test can kill the run mid-way.
"""

import sys
import time

import jax

jax.config.update("jax_cpu_collectives_implementation", "gloo")
process, port, store, out, kind = sys.argv[1:6]
pause = float(sys.argv[6]) if len(sys.argv) > 6 else 0.0
process = int(process)
jax.distributed.initialize(
    coordinator_address=f"localhost:{port}", num_processes=2, process_id=process
)

import numpy as np  # noqa: E402

from rotorjax._batch import _store  # noqa: E402

assert jax.process_count() == 2 and len(jax.devices()) == 2
write = _store.SweepStore.write


def guarded_write(self, index, arrays):
    if process != 0:
        raise AssertionError("process 1 wrote the store")
    write(self, index, arrays)
    if index == 0 and pause > 0:
        print("chunk 0 written", flush=True)
        time.sleep(pause)


_store.SweepStore.write = guarded_write

from _distributed_case import run  # noqa: E402

result = run(kind, store)
if process == 0:
    names = ["poincare", "final_state", "success", "max_radius"]
    if result.lyapunov is not None:
        names.append("lyapunov")
    np.savez(out, **{n: np.asarray(getattr(result, n)) for n in names})
print(f"process {process} done", flush=True)
