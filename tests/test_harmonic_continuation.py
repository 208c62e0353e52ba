"""Continuation in the frequency domain (`continuation(..., method="harmonic_balance")`):
the forced response of a rotor against a ring stator, through the folds of the rub's
hysteresis, against the closed form of its circular whirl and against time-integrated
run-up and run-down sweeps."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

import rotorjax as rj

# An isotropic Jeffcott rotor (one node) against a ring stator, no friction, no gravity: its
# synchronous orbit is a circle of radius r, so harmonic balance with H >= 1 is exact and the
# response has a closed form.
M, K, ZETA, KC, DELTA, E = 10.0, 1e6, 0.05, 4e6, 1e-4, 5e-5  # kg, N/m, 1, N/m, m, m
C = 2 * ZETA * np.sqrt(K * M)


def _jeffcott() -> rj.FERotor:
    eye = np.eye(2)
    return rj.FERotor(
        M=M * eye,
        K=K * eye,
        C=C * eye,
        rub_node=0,
        delta=DELTA,
        kc=KC,
        mu=0.0,
        imbalance={0: (M * E, 0.0)},
        g=0.0,
    )


def _speeds(r):
    r"""The speeds (rad/s, ascending) of the circular whirl of radius r delta (r >= 1):
    $r\delta\,|k + k_e - m n^2 + i c n| = m e n^2$ with $k_e = k_c (1 - 1/r)$ is a quadratic
    in $s = n^2$."""
    ke = KC * (1.0 - 1.0 / r)
    a = (r * DELTA) ** 2
    coefficients = [a * M**2 - (M * E) ** 2, a * (C**2 - 2.0 * (K + ke) * M), a * (K + ke) ** 2]
    s = np.roots(coefficients)
    s = np.sort(s.real[(np.abs(s.imag) < 1e-9 * np.abs(s.real)) & (s.real > 0)])
    return np.sqrt(s)


def _closed_form():
    """(the upper fold's speed and radius, the two grazing speeds): the fold is the largest
    speed on the curve, found on a grid of radii and refined between its neighbours."""
    radii = np.geomspace(1.0, 100.0, 2001)
    top = np.array([(_speeds(r)[-1] if len(_speeds(r)) else 0.0) for r in radii])
    i = int(np.argmax(top))
    fold = minimize_scalar(
        lambda r: -_speeds(r)[-1],
        bounds=(radii[i - 1], radii[i + 1]),
        method="bounded",
        options=dict(xatol=1e-12),
    )
    return float(_speeds(fold.x)[-1]), float(fold.x), _speeds(1.0)


@pytest.fixture(scope="module")
def branch():
    return rj.continuation(
        _jeffcott(),
        "speed",
        200.0,
        1200.0,
        method="harmonic_balance",
        harmonics=3,
        switch=0,
        step=0.1,
        max_step=1.0,
        settle=100,
    )


def test_folds_and_grazing_of_a_ring_rub_match_the_closed_form(branch):
    fold_speed, fold_radius, grazing = _closed_form()
    assert 250.0 < grazing[0] < grazing[1] < fold_speed < 1200.0  # the loop is in range
    assert bool(branch.success), branch.termination
    folds = sorted(float(e.value) for e in branch.events_of("fold"))
    grazings = sorted(float(e.value) for e in branch.events_of("grazing"))
    # The upper fold (the run-up's jump down) is smooth; the lower (the run-down's jump up)
    # is the branch turning where the whirl grazes the stator.
    assert len(folds) == 2 and len(grazings) == 2, branch.events
    np.testing.assert_allclose(folds[1], fold_speed, rtol=1e-7)
    np.testing.assert_allclose(folds[0], grazing[1], rtol=1e-5)
    np.testing.assert_allclose(grazings, grazing, rtol=1e-6)
    upper = max(branch.events_of("fold"), key=lambda e: float(e.value))
    np.testing.assert_allclose(float(upper.max_radius), fold_radius, rtol=1e-3)

    # Every point of the branch is a circular whirl of the closed form.
    values = np.asarray(branch.values)
    radius = np.asarray(branch.max_radius)
    contact = radius > 1.0 + 1e-6
    for n, r in zip(values[contact], radius[contact]):
        assert np.min(np.abs(_speeds(r) - n)) < 1e-6 * n
    # Stable up to the upper fold, unstable back to the lower fold, stable beyond (one point
    # of margin either side of each fold, where a multiplier is 1 to rounding).
    stable = np.asarray(branch.stable)
    step = np.diff(values)
    turn = int(np.argmax(step < 0))  # the upper fold
    back = turn + int(np.argmax(step[turn:] > 0))  # the lower fold
    assert np.all(stable[:turn]) and np.all(stable[back + 2 :])
    assert back - turn > 5 and not np.any(stable[turn + 1 : back])

    # Hill's multipliers at a point of the unstable part, against shooting's from the same
    # state: an independent route (the monodromy of the integrated map).
    i = (turn + back) // 2
    orbit = rj.periodic_orbit(_jeffcott(), speed=values[i], x0=branch.states[i]).check()
    np.testing.assert_allclose(orbit.state, branch.states[i], rtol=0, atol=1e-8 * DELTA)
    np.testing.assert_allclose(
        np.sort_complex(np.asarray(branch.multipliers[i])),
        np.sort_complex(np.asarray(orbit.multipliers)),
        rtol=0,
        atol=1e-6,
    )
    assert max(abs(np.asarray(orbit.multipliers))) > 1.0


@pytest.mark.slow
def test_fe_ring_rub_folds_are_the_jumps_of_a_run_up_and_a_run_down():
    """The three-node beam rotor of tests/test_fe.py rubbing a ring at its disc (no
    friction, no gravity): its frequency-domain branch over speed turns at the upper fold,
    where a time-integrated run-up (`sweep(mode="follow")`) jumps down, and back at the
    grazing point, where the run-down jumps up; where both are stable the branch's radius
    is the settled simulation's."""
    from test_fe import _beam_rotor_matrices

    delta = 2e-5
    matrices = _beam_rotor_matrices(nodes=3, disk_node=1)
    rotor = rj.FERotor(
        *matrices,
        rub_node=1,
        delta=delta,
        kc=1e7,
        mu=0.0,
        imbalance={1: (2e-4, 0.7)},
        g=0.0,
        probe_node=1,
    )
    branch = rj.continuation(
        rotor,
        "speed",
        430.0,
        850.0,
        method="harmonic_balance",
        harmonics=3,
        switch=0,
        step=0.1,
        max_step=1.0,
        settle=100,
    )
    assert bool(branch.success), branch.termination
    values, radius = np.asarray(branch.values), np.asarray(branch.max_radius)
    stable = np.asarray(branch.stable)
    step = np.diff(values)
    turn = int(np.argmax(step < 0))  # the upper fold: the branch turns back
    back = turn + int(np.argmax(step[turn:] > 0))  # and forward again, at grazing
    upper_fold, lower_turn = values[turn], values[back]
    assert [float(e.value) for e in branch.events_of("fold")][0] == pytest.approx(upper_fold)
    assert radius[back] == pytest.approx(1.0, abs=1e-6)

    speeds = np.arange(440.0, 821.0, 10.0)
    sweep = rj.sweep(
        rotor,
        "speed",
        speeds,
        mode="follow",
        revolutions=40,
        keep=4,
        x0=np.asarray(branch.states[0]),
        progress=False,
    )
    assert np.all(np.asarray(sweep.success))
    points = np.asarray(sweep.poincare)
    r = np.hypot(points[..., 0], points[..., 2]) / delta  # (member, kept revolution)
    settled = np.ptp(r, axis=-1) < 1e-3 * r.mean(axis=-1)
    rubbing = r.min(axis=-1) > 1.0
    direction = np.asarray(sweep.direction)
    # Both by ascending speed: the run-up's members, and the run-down's reversed.
    up, down = (direction == 1), (direction == -1)
    r_up, r_down = r[up].max(-1), r[down][::-1].max(-1)
    rub_up, rub_down = rubbing[up], rubbing[down][::-1]
    settled_up, settled_down = settled[up], settled[down][::-1]
    # The run-up rubs up to its jump, the run-down is clear of the stator down to its jump:
    # each jumps once (the member after the last settled one may still be leaving).
    last_up = int(np.flatnonzero(rub_up & settled_up).max())
    first_down = int(np.flatnonzero(rub_down & settled_down).max())
    assert np.all(rub_up[: last_up + 1] & settled_up[: last_up + 1])
    assert not np.any(rub_up[last_up + 2 :])
    assert np.all(rub_down[: first_down + 1]) and not np.any(rub_down[first_down + 1 :])
    # The upper fold is smooth: the run-up leaves the branch within the sweep's step of it.
    assert speeds[last_up] < upper_fold < speeds[last_up + 1]
    # At the grazing turn the clear orbit's basin shrinks to nothing: the run-down jumps no
    # later than where the branch turns, and within one step of it.
    assert lower_turn < speeds[first_down + 1] and speeds[first_down] - lower_turn < 10.0

    # Where the branch is stable, away from the jumps, its radius is the simulation's: the
    # settled sweep (its speeds evenly spaced, its radius smooth on either side of a jump)
    # read by a spline at the branch's own points.
    for part, simulated, keep in (
        (slice(0, turn), r_up, np.arange(len(speeds)) < last_up),
        (slice(back + 1, None), r_down, np.arange(len(speeds)) > first_down + 1),
    ):
        assert np.all(stable[part][2:-2])
        inside = (values[part] >= speeds[keep][0]) & (values[part] <= speeds[keep][-1])
        assert np.sum(inside) >= 3
        expected = CubicSpline(speeds[keep], simulated[keep])(values[part][inside])
        np.testing.assert_allclose(radius[part][inside], expected, rtol=1e-3)


def test_a_frequency_domain_branch_saves_loads_and_draws_as_shootings(branch, tmp_path):
    """The branch is a `Branch`: it round-trips through a file bit for bit, and the branch
    figure draws its stable and unstable parts and its folds."""
    import matplotlib

    matplotlib.use("Agg")
    from rotorjax.plot import branches_figure

    rj.save(branch, tmp_path / "branch.nc")
    loaded = rj.load(tmp_path / "branch.nc")
    for field in ("values", "states", "poincare", "multipliers", "stable", "max_radius"):
        assert np.array_equal(
            np.asarray(getattr(loaded, field)), np.asarray(getattr(branch, field))
        )
    assert [e.kind for e in loaded.events] == [e.kind for e in branch.events]
    labels = {line.get_label() for line in branches_figure(loaded).axes[0].lines}
    assert {"P1 stable", "P1 unstable", "fold"} <= labels


def test_a_bad_method_is_refused():
    with pytest.raises(
        ValueError, match=r"method must be one of \('shooting', 'harmonic_balance'\)"
    ):
        rj.continuation(_jeffcott(), "speed", 200.0, 300.0, method="hb")
    with pytest.raises(ValueError, match="harmonics"):
        rj.continuation(_jeffcott(), "speed", 200.0, 300.0, method="harmonic_balance", harmonics=0)


def test_the_doubled_problem_holds_the_orbit_as_its_even_harmonics():
    """A period-k series written in the period-2k problem's unknowns (`embed_doubled`, how
    the frequency-domain continuation enters a period-doubled branch) is the same function
    of tau, with the same norm."""
    import jax.numpy as jnp

    from rotorjax._analysis._harmonic import series
    from rotorjax._analysis._harmonic_map import BalanceMap

    rotor = _jeffcott()
    harmonics, period = 4, 1
    setup = BalanceMap(rotor, jnp.asarray(300.0), rj.HardContact(), "speed", period, harmonics, 32)
    z = np.random.default_rng(0).normal(size=(2 * harmonics + 1) * rotor.state_size)
    doubled = setup.embed_doubled(z)
    assert doubled.shape == ((4 * harmonics + 1) * rotor.state_size,)
    assert np.linalg.norm(doubled) == pytest.approx(np.linalg.norm(z), rel=1e-15)
    tau = np.linspace(0.0, 4 * np.pi, 37)
    once = series(z.reshape(2 * harmonics + 1, -1), tau, period)
    twice = series(doubled.reshape(4 * harmonics + 1, -1), tau, 2 * period)
    np.testing.assert_allclose(twice, once, rtol=0, atol=1e-12)


@pytest.mark.slow
def test_a_period_doubling_in_the_frequency_domain_is_shootings_and_switched_onto():
    """The paper's rotor at 1.54 omega_n continued in c from zeta = 0.48 to 0.455 (a smooth
    law, H = 40): the P1 branch period-doubles where shooting's does, and the doubled child
    (2H harmonics of tau/2) ends on shooting's stable P2 orbit."""
    base = rj.presets.symmetric(1, zeta=0.48)
    law = rj.SmoothContact(0.05)
    per_zeta = float(rj.presets.symmetric(1, zeta=1.0).c)
    options = dict(speed_ratio=1.54, contact=law, switch=1)
    start, stop = 0.48 * per_zeta, 0.455 * per_zeta
    balanced = rj.continuation(
        base, "c", start, stop, method="harmonic_balance", harmonics=40, **options
    )
    shot = rj.continuation(base, "c", start, stop, **options)
    assert bool(balanced.success) and bool(shot.success)
    (hb_doubling,) = balanced.events_of("period_doubling")
    (shot_doubling,) = shot.events_of("period_doubling")
    # Measured 2.2e-5 in zeta apart (H = 40's truncation).
    assert abs(float(hb_doubling.value) - float(shot_doubling.value)) < 1e-4 * per_zeta
    assert np.min(np.abs(np.asarray(hb_doubling.multipliers) + 1.0)) < 1e-2
    (child,), (reference,) = balanced.children, shot.children
    assert child.period == 2 and bool(child.success) and bool(child.stable[-1])
    np.testing.assert_allclose(float(child.values[-1]), stop, rtol=1e-10)
    ours, theirs = np.asarray(child.poincare[-1]), np.asarray(reference.poincare[-1])
    delta = float(base.delta)
    # The two Poincaré points of P2, in either order: measured 2.0e-4 delta apart (the
    # velocities; H = 40 with this law).
    distance = min(np.abs(ours - theirs).max(), np.abs(ours - theirs[::-1]).max()) / delta
    assert distance < 1e-3
