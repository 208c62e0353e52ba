"""The sweep of the two-process test, shared by the test (one process) and its workers."""

import numpy as np

import rotorjax as rj

RATIOS = np.array([1.3, 1.45, 1.54, 1.6])
DAMPINGS = np.array([3943.6, 4309.5, 4381.8, 4820.0])


def run(kind: str, store=None):
    base = rj.presets.symmetric(1, c=4820.0)
    controls = {"speed_ratio": RATIOS, "c": DAMPINGS}
    if kind == "map":  # with exponents: 16 members, one chunk
        return rj.sweep(
            base, controls, revolutions=8, keep=4, lyapunov=True, progress=False, store=store
        )
    # "plain": 16 members in 4 chunks of 4
    return rj.sweep(
        base, controls, revolutions=6, keep=3, chunk_size=4, progress=False, store=store
    )
