"""Continuation of periodic branches against a brute-force simulation sweep."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._results import RESULTS

RATIO = 1.54
SETTLE_REVOLUTIONS = 600  # of the sweeps from a fold's orbit (_settle_from)


def _c(zeta):
    return float(rj.presets.symmetric(1, zeta=zeta).c)


def _brute_force_sweep(zetas, revolutions=300, keep=4):
    """Long simulations over c from the static deflection: a sweep of c."""
    base = rj.presets.symmetric(1, zeta=0.5)
    sweep = rj.sweep(
        base,
        "c",
        [_c(z) for z in zetas],
        speed_ratio=RATIO,
        revolutions=revolutions,
        keep=keep,
        progress=False,
    )
    assert np.all(np.asarray(sweep.success))
    return sweep


def _brute_force_poincare(zetas, revolutions=300, keep=4):
    """Poincaré points of `_brute_force_sweep`, in units of delta."""
    sweep = _brute_force_sweep(zetas, revolutions, keep)
    return np.asarray(sweep.poincare) / float(sweep.params.delta[0])


@pytest.fixture(scope="module")
def branch():
    start = rj.periodic_orbit(rj.presets.symmetric(1, zeta=0.48), RATIO).check()
    return rj.continuation(
        rj.presets.symmetric(1, zeta=0.48),
        "c",
        _c(0.48),
        _c(0.46),
        speed_ratio=RATIO,
        x0=start.state,
    )


@pytest.mark.slow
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
    i = len(branch.values) // 2
    p = dataclasses.replace(branch.params, c=branch.values[i])
    orbit = rj.periodic_orbit(p, RATIO, x0=branch.states[i]).check()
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


@pytest.mark.slow
def test_branches_figure(branch):
    import matplotlib

    matplotlib.use("Agg")
    from rotorjax.plot import branches_figure

    sweep = _brute_force_sweep([0.48, 0.46])
    fig = branches_figure(branch, sweep)
    ax = fig.axes[0]
    labels = {line.get_label() for line in ax.lines}
    assert {"P1 stable", "P1 unstable", "P2 stable", "period doubling"} <= labels
    with pytest.raises(ValueError, match="varies"):
        branches_figure(branch, dataclasses.replace(sweep, name="kc"))


# The P1 branch from zeta = 0.55 down to 0.44. Two P1 orbits coexist for 0.5002 < zeta <
# 0.5429: the one a simulation from the static deflection settles on at zeta = 0.55 (one
# contact episode per revolution) and the one it settles on below zeta = 0.535 (two
# episodes), which period-doubles at zeta = 0.470. They are joined by an unstable orbit
# through two folds.


@pytest.fixture(scope="module")
def from_055():
    p = rj.presets.symmetric(1, zeta=0.55)
    return rj.continuation(p, "c", _c(0.55), _c(0.44), speed_ratio=RATIO)


def _zeta(c):
    return float(c) / _c(1.0)


def test_from_055_period_doubling_matches_sweep(from_055):
    branch = from_055
    # Four members over SETTLE_REVOLUTIONS: the sweep program of _settle_from (its size),
    # compiled once for both tests of the branch.
    sweep = _brute_force_poincare([0.48, 0.46, 0.45, 0.44], revolutions=SETTLE_REVOLUTIONS)
    assert np.ptp(sweep[0], axis=0).max() < 1e-5  # P1 at zeta = 0.48
    for s in sweep[1:]:  # P2 at 0.46, 0.45 and 0.44
        assert np.abs(s[0] - s[2]).max() < 1e-5 < np.abs(s[0] - s[1]).max()

    doublings = branch.events_of("period_doubling")
    assert len(doublings) == 1
    assert _c(0.46) < float(doublings[0].value) < _c(0.48)
    assert np.min(np.abs(np.asarray(doublings[0].multipliers) + 1.0)) < 1e-3
    np.testing.assert_allclose(float(branch.values[-1]), _c(0.44), rtol=1e-10)

    assert len(branch.children) == 1
    doubled = branch.children[0]
    assert doubled.period == 2 and bool(doubled.stable[-1])
    np.testing.assert_allclose(float(doubled.values[-1]), _c(0.44), rtol=1e-10)
    points = np.asarray(doubled.poincare[-1]) / float(branch.params.delta)
    sim = sweep[3, -2:]
    assert min(np.abs(sim - points).max(), np.abs(sim - points[::-1]).max()) < 1e-5


def _settle_from(zetas, states, revolutions=SETTLE_REVOLUTIONS):
    """Last Poincaré point of simulations at `zetas` from `states` (m), scaled."""
    base = rj.presets.symmetric(1, zeta=0.5)
    sweep = rj.sweep(
        base,
        "c",
        [_c(z) for z in zetas],
        speed_ratio=RATIO,
        revolutions=revolutions,
        keep=4,  # as _brute_force_sweep's
        x0=np.asarray(states),
        progress=False,
    )
    assert np.all(np.asarray(sweep.success))
    points = np.asarray(sweep.poincare) / float(base.delta)
    assert np.all(np.abs(points[:, 0] - points[:, 1]).max(axis=1) < 1e-5)  # settled on P1
    return points[:, -1]


def test_from_055_folds_match_simulation_hysteresis(from_055):
    """Both folds of the branch, against simulation: 0.002 in zeta inside a fold, a
    simulation from the fold's orbit stays near it; 0.002 beyond, the orbit is gone and
    the simulation leaves for the other P1 orbit."""
    branch = from_055
    folds = branch.events_of("fold")
    assert len(folds) == 2
    low, high = sorted(folds, key=lambda e: float(e.value))
    assert 0.49 < _zeta(low.value) < 0.51 and 0.53 < _zeta(high.value) < 0.55
    for e in folds:
        assert np.min(np.abs(np.asarray(e.multipliers) - 1.0)) < 5e-3

    # The branch turns exactly twice: down, up the unstable part, down again.
    zetas = np.asarray(branch.values) / _c(1.0)
    direction = np.sign(np.diff(zetas))
    direction = direction[direction != 0]
    turns = np.flatnonzero(np.diff(direction))
    assert len(turns) == 2 and direction[0] < 0
    values = np.asarray(branch.values)
    stable = np.asarray(branch.stable)
    index = np.arange(len(values))
    # Stable down to the lower fold, unstable between the folds, stable from the upper
    # fold down to the period doubling, unstable below it; 1e-3 margins at the folds.
    inside = (values > float(low.value) * (1 + 1e-3)) & (values < float(high.value) * (1 - 1e-3))
    middle = (index > turns[0] + 1) & (index <= turns[1]) & inside
    last = index > turns[1] + 1
    assert np.all(stable[(index <= turns[0]) & inside])
    assert np.sum(middle) > 5 and not np.any(stable[middle])
    assert np.all(stable[last & (values > _c(0.475))])
    assert not np.any(stable[last & (values < _c(0.465))])

    delta = float(branch.params.delta)
    z_low, z_high = _zeta(low.value), _zeta(high.value)
    states = [low.state, low.state, high.state, high.state]
    settled = _settle_from([z_low + 0.002, z_low - 0.002, z_high - 0.002, z_high + 0.002], states)
    distance = np.abs(settled - np.asarray(states) / delta).max(axis=1)
    assert distance[0] < 0.05 and distance[2] < 0.05  # inside: the orbit is still there
    assert distance[1] > 0.1 and distance[3] > 0.1  # beyond: gone


def test_from_055_grazing_of_a_second_contact(from_055):
    """The lower fold sits where a second contact episode appears (the orbit's radius has a
    second maximum reaching the clearance): the stable orbit from zeta = 0.55 touches once
    per revolution, the orbit that period-doubles twice."""
    branch = from_055
    contacts = np.asarray(branch.contacts)
    assert contacts[0] == 1 and contacts[-1] == 2
    grazings = branch.events_of("grazing")
    assert len(grazings) >= 1
    low_fold = min(float(e.value) for e in branch.events_of("fold"))
    assert any(abs(float(g.value) - low_fold) < 1e-4 * low_fold for g in grazings)
    # Independently of the continuation: a fine simulation of one revolution from the
    # grazing orbit has a second maximum of r at the clearance.
    g = grazings[0]
    p = rj.presets.symmetric(1, c=float(g.value))
    one = rj.simulate(
        p,
        RATIO,
        revolutions=1,
        keep=1,
        samples_per_revolution=8192,
        x0=g.state,
        rtol=1e-12,
        atol=1e-18,
    )
    r = np.asarray(one.r) / float(p.delta)
    peaks = np.sort(r[(r > np.roll(r, 1)) & (r > np.roll(r, -1))])
    assert len(peaks) == 2 and abs(peaks[0] - 1.0) < 1e-4 and peaks[1] > 1.04


@pytest.mark.slow
def test_neimark_sacker_matches_torus_onset_in_simulation():
    """PS3: the P1 orbit loses stability to a complex pair between n = 2.225 and 2.25
    omega_n (Fig. 7 at 2.25 is quasiperiodic). Against simulation: just below the event a
    perturbation decays onto the orbit; just above, it settles on an invariant circle about
    it whose rotation per revolution is the pair's argument and whose radius grows as the
    square root of the distance from onset (a supercritical Neimark-Sacker bifurcation)."""
    p = rj.presets.symmetric(3)
    branch = rj.continuation(p, "speed_ratio", 2.2, 2.26, switch=0)
    events = branch.events_of("neimark_sacker")
    assert len(events) == 1 and not branch.events_of("period_doubling")
    ns = events[0]
    onset = float(ns.value)
    assert 2.225 < onset < 2.25
    mu = np.asarray(ns.multipliers)
    assert abs(abs(mu[0]) - 1.0) < 1e-3 and abs(mu[0].imag) > 0.1
    rotation = abs(np.angle(mu[0]))

    delta = float(p.delta)
    radii = []
    for offset in (-0.0015, 0.001, 0.004):
        orbit = rj.periodic_orbit(p, onset + offset, x0=ns.state).check()
        eigenvalues, vectors = np.linalg.eig(np.asarray(orbit.monodromy))
        k = int(np.argmax(np.abs(eigenvalues)))
        mode = np.linalg.inv(vectors)[k]  # the critical mode's left eigenvector
        kick = orbit.state + 1e-3 * delta * jnp.asarray(np.real(vectors[:, k]))
        response = rj.simulate(
            p, onset + offset, revolutions=3000, keep=300, x0=kick, samples_per_revolution=2
        )
        w = ((np.asarray(response.poincare) - np.asarray(orbit.state)) / delta) @ mode
        radii.append(np.abs(w))
        if offset > 0:
            turn = np.abs(np.angle(w[1:] / w[:-1]))
            assert abs(turn.mean() - rotation) < 0.05
    # Decayed onto the stable orbit (to the simulation's own accuracy, rtol = 1e-9).
    assert radii[0].max() < 1e-2 * radii[1].min()
    assert radii[1].min() > 0.01 and np.ptp(radii[1]) < 0.5 * radii[1].mean()  # a circle
    np.testing.assert_allclose(radii[2].mean() / radii[1].mean(), 2.0, rtol=0.2)  # sqrt(4)


def test_from_055_grazing_fold_orbits_are_orbits_of_a_resolved_integration(from_055):
    """At the grazing and fold points the second contact episode is ~1e-6 delta deep and
    lasts ~3e-3 in tau, shorter than the integrator's steps. A SciPy DOP853 integration of
    an independent right-hand side with steps capped at 2 pi / 20000 returns to each
    point after one revolution. (Without the forced steps around the shallow episode the
    map misses it: P(x) - x ~ 3e-6 to 8e-6 there.)"""
    from _oracle import rhs, row
    from scipy.integrate import solve_ivp

    branch = from_055
    low_fold = min(branch.events_of("fold"), key=lambda e: float(e.value))
    for event in (branch.events_of("grazing")[0], low_fold):
        p = rj.presets.symmetric(1, c=float(event.value))
        x = np.asarray(event.state)
        sol = solve_ivp(
            rhs,
            [0.0, 2 * np.pi],
            x,
            method="DOP853",
            rtol=1e-12,
            atol=1e-20,
            max_step=2 * np.pi / 20000,
            args=(row(p, p.speed(RATIO)),),
        )
        assert sol.success
        assert np.abs(sol.y[:, -1] - x).max() / float(p.delta) < 2e-8


def test_first_contact_grazing_matches_closed_form():
    """PS1 (zeta = 0.5) in speed: before contact the orbit is the linear one, a circle of
    radius e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2) about the static deflection mg/k, so
    contact begins where the two add up to the clearance."""
    from scipy.optimize import brentq

    p = rj.presets.symmetric(1, zeta=0.5)
    e, delta = float(p.e), float(p.delta)
    sag = float(p.m * p.g / p.kyy)

    def radius(r):
        return e * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * 0.5 * r) ** 2)

    onset = brentq(lambda r: sag + radius(r) - delta, 0.1, 1.0)
    branch = rj.continuation(p, "speed_ratio", 0.5, 0.58, switch=0)
    grazings = branch.events_of("grazing")
    assert len(grazings) == 1
    assert abs(float(grazings[0].value) - onset) < 1e-6
    contacts = np.asarray(branch.contacts)
    assert contacts[0] == 0 and contacts[-1] == 1


@pytest.mark.slow
def test_branch_success_reason_and_check():
    """On the contact-free rotor (clearance 1 m) the P1 orbit exists for every c. Traced
    as a period-3 branch, `max_steps` is per revolution: half the ~222 steps a revolution
    needs at these tolerances finds no orbit at all (reported in the Branch, not raised);
    300 succeeds, although 3 revolutions need 666."""
    p = rj.presets.symmetric(1, c=4820.0, delta=1.0)
    common = dict(speed_ratio=RATIO, x0=jnp.zeros(4), period=3, switch=0)
    with pytest.warns(RuntimeWarning, match="no period-3 orbit"):
        lost = rj.continuation(p, "c", 4820.0, 4900.0, max_steps=111, **common)
    assert not bool(lost.success) and lost.values.shape == (0,) and lost.states.shape == (0, 4)
    assert lost.reason.startswith("no period-3 orbit found at c = 4820")
    with pytest.raises(RuntimeError, match="no period-3 orbit"):
        lost.check()

    branch = rj.continuation(p, "c", 4820.0, 4900.0, max_steps=300, **common)
    assert branch.check() is branch and branch.reason == "success"
    np.testing.assert_allclose(np.asarray(branch.values)[[0, -1]], [4820.0, 4900.0], rtol=1e-12)
    assert np.all(np.asarray(branch.stable)) and branch.events == ()

    # Stopped short of the range by max_points: the points found are kept.
    short = rj.continuation(p, "c", 4820.0, 9000.0, max_steps=300, max_points=2, **common)
    assert not bool(short.success) and short.reason == "max_points=2 reached"
    assert len(short.values) == 2 and float(short.values[-1]) < 9000.0
    with pytest.raises(RuntimeError, match="stopped short: max_points=2 reached"):
        short.check()


def test_branch_result_codes_name_why_it_stopped(tmp_path):
    """`Branch.result` is the code of its outcome in `Branch.outcomes`: the three stops of
    the branch above (no orbit at the start, the end of the range, max_points), and the
    code survives a file."""
    p = rj.presets.symmetric(1, c=4820.0, delta=1.0)
    common = dict(speed_ratio=RATIO, x0=jnp.zeros(4), period=3, switch=0)
    with pytest.warns(RuntimeWarning, match="no period-3 orbit"):
        lost = rj.continuation(p, "c", 4820.0, 4900.0, max_steps=111, **common)
    branch = rj.continuation(p, "c", 4820.0, 4900.0, max_steps=300, **common)
    short = rj.continuation(p, "c", 4820.0, 9000.0, max_steps=300, max_points=2, **common)
    outcomes = [rj.Branch.outcomes[b.result] for b in (lost, branch, short)]
    assert outcomes[0] is RESULTS.no_start_orbit
    assert outcomes[1] is RESULTS.successful
    assert outcomes[2] is RESULTS.max_points_reached
    rj.save(short, tmp_path / "short.nc")
    assert rj.load(tmp_path / "short.nc").result == short.result
