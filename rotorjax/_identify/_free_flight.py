r"""Can any contact law fit the record? The free-flight test.

Between rubs the rotor flies free: its equations of motion hold no contact term, so they
are linear, $z' = A z + b(\tau)$, with $A$ and the forcing $b$ (imbalance at 1X, gravity)
from the fixed parameters alone. On each arc of the record that stays clear of the
stator, the state is then

$$z(\tau) = \Phi(\tau - \tau_0)\,w + z_p(\tau), \qquad \Phi(s) = e^{As},$$

$z_p$ the steady response to $b$ and $w$ the arc's free initial state (whatever the
rubs before left). Fitting $w$ arc by arc is linear least squares, and it is what
multiple shooting does out of contact with its free window states. If the arcs' best
residuals are inconsistent with the probe noise, no contact parameter and no window
state can make the model follow the record there: a fixed input is wrong (the probe
angles, the units, the speed, the imbalance phase, the rotor's own parameters).

**The test** is `_verdict`'s misfit ratio $T = \sqrt{\mathrm{RSS}/(N - k)}/\hat\sigma$ over
the arcs' $N$ residuals, $k$ = the state size times the arcs, against the same
threshold $T^*$ (`misfit_threshold`, significance `SIGNIFICANCE`), the model's floor
`MISFIT_FLOOR` allowed for as in `misfit_verdict`: a right model is flagged with
probability about $\alpha$ = 1e-3. An arc is a run of at least `MIN_ARC` samples whose
measured radius (the given probe offset removed) stays below `1 - FREE_MARGIN` of delta;
radii do not depend on the probes' angles, so a misread angle does not move the arcs. The
test is taken only for a record of the rub node (`observes_rub`: elsewhere the radius
does not say where the rub is) and a model whose free forcing is constant plus 1X.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._model._contact import HardContact
from ._estimate import FREE_MARGIN
from ._verdict import MISFIT_FLOOR, misfit_ratio, misfit_threshold

# The shortest arc tested (samples): at 4 states it leaves 4 residuals an arc.
MIN_ARC = 4


def _free_arcs(radius: np.ndarray) -> list[np.ndarray]:
    """The sample indices of each run of at least `MIN_ARC` samples clear of the stator
    (`radius` in delta below 1 - `FREE_MARGIN`)."""
    free = np.concatenate([[False], radius < 1.0 - FREE_MARGIN, [False]])
    edges = np.flatnonzero(np.diff(free.astype(int)))
    return [np.arange(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= MIN_ARC]


def _linear_part(model, speed: float):
    """$A$, the forcing's constant, cos and sin parts $b_0, b_c, b_s$ of the model's free
    vector field, and the output's x, y rows; None when the forcing is not constant plus
    1X."""
    field = model.vector_field(HardContact(), speed, False)
    zero = jnp.zeros(model.state_size)
    a = np.asarray(jax.jacfwd(lambda z: field(0.0, z))(zero))
    b = {t: np.asarray(field(t, zero)) for t in (0.0, 0.5 * math.pi, math.pi, 0.25 * math.pi)}
    b0 = (b[0.0] + b[math.pi]) / 2
    bc, bs = b[0.0] - b0, b[0.5 * math.pi] - b0
    expected = b0 + (bc + bs) / math.sqrt(2)
    if not np.allclose(b[0.25 * math.pi], expected, rtol=1e-9, atol=1e-12 * np.abs(b0).max()):
        return None
    rows = np.asarray(jax.jacfwd(lambda z: model.output(z))(zero))[jnp.array([0, 2])]
    return a, b0, bc, bs, rows


def free_flight_verdict(orbit, model, phase: float, offset, noise: float) -> dict | None:
    """The free-flight test (module docstring) of the record `orbit` against the rotor
    `model` (a model observed at the record's node) turned by the imbalance `phase` (rad;
    `with_imbalance_phase`), the probe `offset` (m) and the noise `noise` (delta). Returns
    `ratio`, `threshold`, `rms` (delta), `samples` and `arcs`; None where the test cannot be
    taken (no record of the rub node, no arc leaving residuals, a forcing not constant plus
    1X)."""
    if not model.observes_rub:
        return None
    delta = float(model.clearance)
    model = model.with_imbalance_phase(phase)
    data = (np.stack([np.asarray(orbit.x), np.asarray(orbit.y)], -1) - np.asarray(offset)) / delta
    tau = np.asarray(orbit.tau)
    n = model.state_size
    # An arc of fewer residuals than states is fitted exactly: it tests nothing.
    arcs = [arc for arc in _free_arcs(np.hypot(data[:, 0], data[:, 1])) if 2 * arc.size > n]
    if not arcs:
        return None
    residuals = sum(2 * arc.size for arc in arcs)
    linear = _linear_part(model, float(orbit.speed))
    if linear is None:
        return None
    a, b0, bc, bs, rows = linear
    mean = -np.linalg.solve(a, b0)
    harmonic = np.linalg.solve(1j * np.eye(n) - a, bc - 1j * bs)
    step = np.asarray(jax.scipy.linalg.expm(jnp.asarray(a * (tau[1] - tau[0]))))
    rss = 0.0
    for arc in arcs:
        particular = mean + np.real(harmonic[None, :] * np.exp(1j * tau[arc])[:, None])
        phis = [np.eye(n)]
        for _ in range(arc.size - 1):
            phis.append(step @ phis[-1])
        design = np.concatenate([rows @ phi for phi in phis]) / delta
        target = (data[arc] - particular @ rows.T / delta).reshape(-1)
        w, *_ = np.linalg.lstsq(design, target, rcond=None)
        r = target - design @ w
        rss += float(r @ r)
    k = n * len(arcs)
    base = misfit_threshold(tau.size, residuals, k)
    threshold = base * math.sqrt(1.0 + (MISFIT_FLOOR / noise) ** 2) if noise > 0 else math.inf
    return {
        "ratio": misfit_ratio(rss, residuals, k, noise),
        "threshold": threshold,
        "rms": math.sqrt(rss / residuals),
        "samples": residuals // 2,
        "arcs": len(arcs),
    }
