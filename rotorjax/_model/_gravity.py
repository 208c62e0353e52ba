r"""When gravity matters: the forcing terms of Eq. (13) against shaft speed (Section 3.2).

Divided by $m n^2$, the imbalance forcing of Eqs. (12)-(13) has amplitude $\epsilon$ at every
speed while the gravity term is $g/n^2$: gravity loses to inertia as the speed rises. The
paper (Fig. 14) compares the two and conjectures that gravity can be neglected once it is an
order of magnitude below imbalance, which for $\epsilon = 8\times10^{-5}$ m and PS2 is at
$n/\omega_n \approx 3$; Fig. 15 supports this by simulation.
"""

import jax.numpy as jnp
import numpy as np

from ._params import RotorParams, concrete_value
from ._rigid import as_model


def gravity_forcing(params: RotorParams, speed_ratio):
    r"""The gravity term $g/n^2$ of Eq. (13) (m), at $n = $ `speed_ratio` $\cdot\,\bar\omega_n$.

    Compare with the imbalance term's amplitude, `params.e` (m).
    """
    n = params.omega_bar * jnp.asarray(speed_ratio, dtype=jnp.float64)
    return jnp.abs(params.g) / n**2


def gravity_threshold(params: RotorParams, ratio: float = 0.1):
    r"""The speed ratio $n/\bar\omega_n$ above which gravity is below `ratio` times imbalance.

    Solves $g/n^2 = $ `ratio` $\cdot\,\epsilon$ (Section 3.2, Fig. 14):
    $n/\bar\omega_n = \sqrt{g/(\text{ratio}\,\epsilon)}/\bar\omega_n$. The paper's criterion
    is `ratio` = 0.1 (gravity an order of magnitude below imbalance).

    **Arguments:**

    - `params`: the `RotorParams` (uses `g`, `e` and $\bar\omega_n$).
    - `ratio`: the gravity-to-imbalance ratio, > 0.

    **Returns:** the speed ratio (0 when `g` = 0).

    **Raises:** `ValueError` when `ratio` <= 0, or `e` = 0 with gravity on (gravity then
    dominates at every speed); `TypeError` for `params` other than `RotorParams` (an
    `FERotor` has no one eccentricity to compare with).
    """
    model = as_model(params, "gravity_threshold")
    e = model.eccentricity
    if e is None:
        raise TypeError(
            "gravity_threshold: params must be RotorParams, the two-DOF rotor whose imbalance "
            f"is one eccentricity e (m), got {type(params).__name__}; an FERotor's unbalance "
            "masses sit at its nodes: compare its weight (gravity_force()) with each node's "
            "m_e n^2 instead"
        )
    r = concrete_value(ratio)
    if r is not None and not (np.all(np.isfinite(r)) and np.all(r > 0)):
        raise ValueError(f"gravity_threshold: ratio must be finite and > 0, got {ratio}")
    g = model.parameter("g")
    e_value, g_value = concrete_value(e), concrete_value(g)
    if e_value is not None and g_value is not None and np.any((e_value == 0) & (g_value != 0)):
        raise ValueError(
            "gravity_threshold: params.e must be > 0 m: with no imbalance, gravity "
            "dominates at every speed"
        )
    return jnp.sqrt(jnp.abs(g) / (ratio * e)) / model.omega_bar
