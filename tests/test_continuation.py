"""Continuation of periodic branches against a brute-force simulation sweep."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._solve import _solve, default_solver

RATIO = 1.54


def _c(zeta):
    return float(rj.presets.symmetric(1, zeta=zeta).c)


def _brute_force_poincare(zetas, periods=300, keep=4):
    """Poincaré points of long simulations over c: vmap of the solve `simulate` uses."""
    base = rj.presets.symmetric(1, zeta=0.5)
    cs = jnp.asarray([_c(z) for z in zetas])

    def one(c):
        import dataclasses

        p = dataclasses.replace(base, c=c)
        r = _solve(p, p.speed(RATIO), rj.static_state(p), rj.HardContact(), default_solver(),
                   1e-9, 1e-13, periods, keep, 2, 4000 * periods,
                   rj._solve.diffrax.RecursiveCheckpointAdjoint())  # fmt: skip
        return r.poincare, r.success

    points, ok = jax.jit(jax.vmap(one))(cs)
    assert np.all(np.asarray(ok))
    return np.asarray(points) / float(base.delta)


@pytest.fixture(scope="module")
def branch():
    start = rj.periodic_orbit(rj.presets.symmetric(1, zeta=0.48), RATIO).check()
    return rj.continuation(
        rj.presets.symmetric(1, zeta=0.48), "c", _c(0.48), _c(0.46), speed_ratio=RATIO,
        guess=start.state,
    )  # fmt: skip


def test_period_doubling_between_sweep_p1_and_p2(branch):
    sweep = _brute_force_poincare([0.48, 0.46])
    spread = np.ptp(sweep, axis=1).max(axis=1)
    assert spread[0] < 1e-5  # the sweep shows P1 at zeta = 0.48
    assert np.abs(sweep[1, 0] - sweep[1, 2]).max() < 1e-5 < np.abs(sweep[1, 0] - sweep[1, 1]).max()

    doublings = branch.events_of("period_doubling")
    assert len(doublings) == 1
    pd = doublings[0]
    assert _c(0.46) < float(pd.value) < _c(0.48)
    mu = np.asarray(pd.multipliers)
    assert np.min(np.abs(mu + 1.0)) < 1e-3
    # Past the doubling the P1 orbit continues, unstable (kept, not dropped).
    values = np.asarray(branch.values)
    stable = np.asarray(branch.stable)
    assert np.all(stable[values > float(pd.value) + 1.0])
    assert np.all(~stable[values < float(pd.value) - 1.0])
    np.testing.assert_allclose(values[-1], _c(0.46), rtol=1e-10)

    # Branch switching: the doubled branch reaches zeta = 0.46 on the sweep's P2 orbit.
    assert len(branch.children) == 1
    doubled = branch.children[0]
    assert doubled.period == 2
    np.testing.assert_allclose(float(doubled.values[-1]), _c(0.46), rtol=1e-10)
    assert bool(doubled.stable[-1])
    points = np.asarray(doubled.poincare[-1]) / float(branch.params.delta)
    sim = sweep[1, -2:]
    distance = min(np.abs(sim - points).max(), np.abs(sim - points[::-1]).max())
    assert distance < 1e-5


def test_branch_points_are_fixed_points(branch):
    """Every point of the branch is an orbit: a plain shooting solve at its value agrees."""
    import dataclasses

    i = len(branch.values) // 2
    p = dataclasses.replace(branch.params, c=branch.values[i])
    orbit = rj.periodic_orbit(p, RATIO, guess=branch.states[i]).check()
    delta = float(p.delta)
    np.testing.assert_allclose(
        np.asarray(orbit.state) / delta, np.asarray(branch.states[i]) / delta, atol=1e-6
    )


def test_bad_input():
    p = rj.presets.symmetric(1, zeta=0.48)
    with pytest.raises(ValueError, match="name"):
        rj.continuation(p, "zeta", 0.4, 0.5, speed_ratio=RATIO)
    with pytest.raises(ValueError, match="differ"):
        rj.continuation(p, "c", 100.0, 100.0, speed_ratio=RATIO)
    with pytest.raises(ValueError, match="damping"):
        rj.continuation(p, "c", -1.0, 100.0, speed_ratio=RATIO)
    with pytest.raises(TypeError, match="control"):
        rj.continuation(p, "speed_ratio", 1.5, 1.6, speed_ratio=RATIO)


def test_branches_figure(branch):
    import matplotlib

    matplotlib.use("Agg")
    from types import SimpleNamespace

    from rotorjax.plot import branches_figure

    zetas = [0.48, 0.46]
    sweep = SimpleNamespace(
        name="c", values=np.array([_c(z) for z in zetas]),
        poincare=_brute_force_poincare(zetas) * float(branch.params.delta),
        success=np.array([True, True]),
    )  # fmt: skip
    fig = branches_figure(branch, sweep)
    ax = fig.axes[0]
    labels = {line.get_label() for line in ax.lines}
    assert {"P1 stable", "P1 unstable", "P2 stable", "period doubling"} <= labels
    with pytest.raises(ValueError, match="varies"):
        branches_figure(branch, SimpleNamespace(**{**vars(sweep), "name": "kc"}))
