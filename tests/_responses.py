"""A small `rotorjax.Response` built from its fields, without a solve: what the file tests
save and load (tests/test_files.py, tests/test_fe_damaged_files.py, tests/test_model_files.py)."""

import jax.numpy as jnp
import numpy as np

import rotorjax as rj


def response_of(
    params, lead=(), *, contact=None, speed=300.0, state_size=4, states=False
) -> rj.Response:
    """A `Response` of `params` (one, or a batch with leading shape `lead`): 4 samples of a
    revolution, one Poincaré point, a final state of `state_size`, a successful solve of 10
    steps; with `states`, the model's whole state at the samples too."""

    def full(shape, value=0.0, dtype=jnp.float64):
        return jnp.full(lead + shape, value, dtype=dtype)

    return rj.Response(
        params=params,
        contact=rj.HardContact() if contact is None else contact,
        speed=full((), speed),
        tau=full((4,)) + jnp.arange(4) * (np.pi / 2),
        waveform=full((4, 4), 1e-5),
        poincare=full((1, 4), 1e-5),
        final_state=full((state_size,), 2e-5),
        success=full((), True, bool),
        result=full((), 0, jnp.int32),
        num_steps=full((), 10, jnp.int32),
        num_rejected=full((), 1, jnp.int32),
        samples_per_revolution=4,
        solver="Tsit5()",
        rtol=1e-9,
        atol=1e-13,
        max_steps=4000,
        **({"states": full((4, state_size), 1e-5)} if states else {}),
    )
