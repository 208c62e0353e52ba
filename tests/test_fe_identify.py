"""Identification on the finite-element rotor (`identify(orbit, rotor, node=k)`): records
simulated at known kc, mu, observed at a bearing probe or at the rub node, fitted back by
the periodic method and by multiple shooting (a transient record, which does not repeat);
the one-node rotor shot as the Jeffcott rotor it is; the derivatives the fit uses against
central differences; and the refusals of what an FE rotor does not support."""

import dataclasses

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest
from test_fe import _jeffcott
from test_fe_periodic import M_E, PHASE, SPEED, _beam_rotor

import rotorjax as rj
from rotorjax._identify import _steady
from rotorjax._integrate._settings import default_solver

DELTA = 2e-5  # m: the three-node rotor rubs at its disc (node 1) at SPEED
PROBE = 0  # a bearing node
KC, MU = 1e6, 0.1  # the truth (`_beam_rotor`'s)
NOISE = 0.01  # probe noise, in delta
TOLERANCES = dict(rtol=1e-10, atol=1e-15)


@pytest.fixture(scope="module")
def truth():
    return _beam_rotor(DELTA)


def _simulated(rotor, node, revolutions=80, keep=4, **tolerances) -> rj.Response:
    """The last `keep` of `revolutions` revolutions (32 samples each) from rest at `node`
    (by default four of the settled response), keyphasor-aligned ($\\tau = 0$ at the
    pulses): one compiled program for every rotor, node and tolerance of the same counts
    (the tolerances are traced)."""
    tolerances = tolerances or dict(rtol=1e-11, atol=1e-16)
    return rj.simulate(
        rotor.observed_at(node),
        speed=SPEED,
        revolutions=revolutions,
        keep=keep,
        samples_per_revolution=32,
        **tolerances,
    ).check()


def _noisy(response: rj.Response, noise: float, seed: int = 0) -> rj.Orbit:
    """The record of `response` (`_simulated`) with Gaussian noise of `noise` delta on x
    and y."""
    w = np.asarray(response.waveform)
    rng = np.random.default_rng(seed)
    x, y = (w[:, k] + noise * DELTA * rng.standard_normal(len(w)) for k in (0, 2))
    return rj.Orbit(np.asarray(response.t), x, y, SPEED)


def _record(rotor, node, noise: float, seed: int = 0, revolutions=80, keep=4) -> rj.Orbit:
    """`_simulated` at `node` with Gaussian noise of `noise` delta on x and y (`_noisy`)."""
    return _noisy(_simulated(rotor, node, revolutions, keep), noise, seed)


def _guess(rotor):
    """The rotor with kc 50 % high and mu twice the truth."""
    return eqx.tree_at(lambda r: (r.kc, r.mu), rotor, (jnp.asarray(1.5 * KC), jnp.asarray(2 * MU)))


def _check_fitted_back(exact, noisy, rel: float) -> None:
    """The fit of the exact record gives back kc and mu to `rel`; the 95 % intervals of
    the noisy record's hold them and rule out the guess (`_guess`)."""
    assert float(exact.params.kc) == pytest.approx(KC, rel=rel)
    assert float(exact.params.mu) == pytest.approx(MU, rel=rel)
    for name, value, start in (("kc", KC, 1.5 * KC), ("mu", MU, 2 * MU)):
        low, high = noisy.interval(name)
        assert low < value < high, (name, low, high)
        # The interval is informative: the record rules out the guess.
        assert not low < start < high, (name, low, high)


@pytest.fixture(scope="module")
def probe_records(truth):
    """The exact and the noisy bearing-probe record: one simulation, two noise levels."""
    response = _simulated(truth, PROBE)
    return _noisy(response, 0.0), _noisy(response, NOISE, seed=3)


@pytest.mark.slow
def test_a_bearing_probe_record_is_fitted_back(truth, probe_records):
    """At the probe (not the rub node): the exact record gives back kc and mu to the
    shooting's accuracy, the noisy one within its 95 % intervals, which hold the truth."""
    exact, noisy = probe_records
    fits = [
        rj.identify(record, _guess(truth), node=PROBE, search="guess", progress=False, **TOLERANCES)
        for record in (exact, noisy)
    ]
    for fit in fits:
        assert bool(fit.success), fit.reason
        assert fit.method == "periodic" and fit.period == 1
        assert fit.params.probe_node == PROBE
    _check_fitted_back(*fits, rel=1e-6)
    fit = fits[1]
    assert fit.misfit_ratio < fit.misfit_threshold
    # The model's columns are the probe node's, fitted to the noise.
    assert np.asarray(fit.model).shape == (len(noisy.t), 2)
    assert float(fit.rms) == pytest.approx(NOISE, rel=0.3)


def _reduced(truth, probe_nodes=()):
    """The rotor reduced to two modes (`modes=2`) with the static correction at its rub
    and unbalance node and at `probe_nodes`."""
    return rj.FERotor(
        truth.M,
        truth.K,
        truth.C,
        truth.G,
        rub_node=truth.rub_node,
        delta=truth.delta,
        kc=KC,
        mu=MU,
        imbalance={1: (M_E, PHASE)},
        modes=2,
        probe_nodes=probe_nodes,
    )


@pytest.mark.slow
def test_a_reduced_model_is_fitted_back_at_a_bearing_probe(truth):
    """A reduced model (`modes`), whose node's (x, y) combine its coordinates: its exact
    bearing-probe record gives back kc and mu to the shooting's accuracy."""
    reduced = _reduced(truth, probe_nodes=(PROBE,))
    record = _record(reduced, PROBE, 0.0)
    fit = rj.identify(
        record, _guess(reduced), node=PROBE, search="guess", progress=False, **TOLERANCES
    )
    assert bool(fit.success), fit.reason
    assert float(fit.params.kc) == pytest.approx(KC, rel=1e-6)
    assert float(fit.params.mu) == pytest.approx(MU, rel=1e-6)


@pytest.mark.slow
def test_a_rub_node_record_is_fitted_back_with_node_none(truth):
    record = _record(truth, truth.rub_node, NOISE, seed=5)
    fit = rj.identify(record, _guess(truth), search="guess", progress=False, **TOLERANCES)
    assert bool(fit.success), fit.reason
    assert fit.params.probe_node == truth.rub_node
    for name, value in (("kc", KC), ("mu", MU)):
        low, high = fit.interval(name)
        assert low < value < high, (name, low, high)


@pytest.mark.slow
def test_steady_jacobian_of_an_fe_rotor_is_the_implicit_function_theorem(truth, probe_records):
    """The steady-state problem at the probe: (1) the forward-mode Jacobian of the orbit at
    the sample phases in (log kc, log mu) and in the start state against central
    differences; (2) the residuals' Jacobian through the fixed point (implicit function
    theorem) against central differences of the residuals, each with its own Newton
    solve."""
    exact, _ = probe_records
    fit = ("kc", "mu")
    guess = _guess(truth).observed_at(PROBE)
    problem, index, data, z0 = _steady.steady_problem(
        exact,
        guess,
        fit,
        1,
        solver=default_solver(),
        max_steps=4000,
        phase0=0.0,
        offset0=(0.0, 0.0),
        **TOLERANCES,
    )
    law = rj.HardContact()
    theta = jnp.array([0.1, -0.2])
    z = jnp.asarray(z0)

    def orbit(theta, z):
        return problem.orbit(theta, z, law)[0]

    j_theta, j_z = jax.jacfwd(orbit, argnums=(0, 1))(theta, z)
    assert j_z.shape == (len(problem.phases) + 1, truth.state_size, truth.state_size)
    h = 1e-5
    for k in range(2):
        e = jnp.zeros(2).at[k].set(h)
        fd = (orbit(theta + e, z) - orbit(theta - e, z)) / (2 * h)
        np.testing.assert_allclose(j_theta[..., k], fd, atol=1e-6 * float(jnp.max(jnp.abs(fd))))
    direction = jnp.asarray(np.random.default_rng(0).standard_normal(truth.state_size))
    fd = (orbit(theta, z + h * direction) - orbit(theta, z - h * direction)) / (2 * h)
    np.testing.assert_allclose(j_z @ direction, fd, atol=1e-6 * float(jnp.max(jnp.abs(fd))))

    x = np.array([0.1, -0.2])
    ev = _steady.SteadyEvaluations(problem, index, data, law, z0, x)
    r, jac, ok = ev.residual_and_jacobian(x)
    assert ok and jac.shape == (r.size, 2)
    step = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = step
        plus = _steady.SteadyEvaluations(problem, index, data, law, z0, x)
        minus = _steady.SteadyEvaluations(problem, index, data, law, z0, x)
        fd = (plus.residual(x + e)[0] - minus.residual(x - e)[0]) / (2 * step)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-5 * np.max(np.abs(fd)))


@pytest.mark.slow
def test_fe_rotor_map_derivatives_forward_and_reverse(truth):
    """The map the fit differentiates, one revolution of the rubbing FE rotor from a
    state, in kc, mu and the start: forward mode (`diffrax.ForwardMode`) and reverse mode
    (`RecursiveCheckpointAdjoint`) against central differences."""
    start = rj.simulate(truth, speed=SPEED, revolutions=40, keep=1).check().final_state

    def end(values, x0, adjoint):
        rotor = eqx.tree_at(lambda r: (r.kc, r.mu), truth, (values[0], values[1]))
        response = rj.simulate(
            rotor,
            speed=SPEED,
            x0=x0,
            revolutions=1,
            keep=1,
            samples_per_revolution=4,
            adjoint=adjoint,
            **TOLERANCES,
        )
        return rotor.rub_output(response.final_state) / DELTA

    values = jnp.array([KC, MU])
    forward = jax.jacfwd(end, argnums=(0, 1))(values, start, diffrax.ForwardMode())
    reverse = jax.jacrev(end, argnums=(0, 1))(values, start, diffrax.RecursiveCheckpointAdjoint())
    adjoint = diffrax.RecursiveCheckpointAdjoint()
    steps = (1e-3 * KC, 1e-4)
    for k in range(2):
        e = jnp.zeros(2).at[k].set(steps[k])
        fd = (end(values + e, start, adjoint) - end(values - e, start, adjoint)) / (2 * steps[k])
        scale = float(jnp.max(jnp.abs(fd)))
        assert scale > 0
        for jac in forward, reverse:
            np.testing.assert_allclose(jac[0][:, k], fd, atol=1e-5 * scale)
    direction = jnp.zeros(truth.state_size).at[4].set(DELTA)  # the disc's x
    fd = end(values, start + 1e-3 * direction, adjoint) - end(
        values, start - 1e-3 * direction, adjoint
    )
    fd = fd / 2e-3
    for jac in forward, reverse:
        np.testing.assert_allclose(jac[1] @ direction, fd, atol=1e-5 * float(jnp.max(jnp.abs(fd))))


def _circular_record() -> rj.Orbit:
    """Four revolutions of a circular orbit at 1.2 delta, 32 samples a revolution: a
    record for the refusals, which come before any fit (nothing is simulated)."""
    t = np.arange(4 * 32) * (2 * np.pi / 32) / SPEED
    radius = 1.2 * DELTA
    return rj.Orbit(t, radius * np.cos(SPEED * t), radius * np.sin(SPEED * t), SPEED)


def test_what_an_fe_rotor_does_not_support_is_refused(truth):
    exact = _circular_record()
    guess = _guess(truth)
    options = dict(progress=False)
    with pytest.raises(ValueError, match=r"FERotor is fitted by Levenberg-Marquardt.*optimizer="):
        rj.identify(exact, guess, node=PROBE, method="shooting", optimizer=optax.adam(1e-2))
    with pytest.raises(ValueError, match=r"for an FERotor its fields.*got 'kxx'"):
        rj.identify(exact, guess, ("kc", "kxx"), node=PROBE, **options)
    with pytest.raises(ValueError, match=r"for an FERotor its fields.*got 'probe_offset'"):
        rj.identify(exact, guess, ("kc", "probe_offset"), node=PROBE, **options)
    with pytest.raises(ValueError, match="imbalance_phase must be 0"):
        rj.identify(exact, guess, node=PROBE, imbalance_phase=0.3, **options)
    with pytest.raises(ValueError, match=r"node must be in \[0, 2\]"):
        rj.identify(exact, guess, node=3, **options)
    with pytest.raises(ValueError, match="node is for an FERotor.*RotorParams has one node"):
        rj.identify(exact, rj.presets.symmetric(1, c=3943.6), node=0, **options)
    with pytest.raises(TypeError, match="guess must be RotorParams or an FERotor"):
        rj.identify(exact, {"kc": 1e6}, **options)


@pytest.mark.slow
def test_fe_equilibrium_derivatives_forward_and_reverse():
    """`FERotor.equilibrium_solve` (the condensed Newton solve with contact, optimistix's
    implicit adjoint) differentiated in kc, mu, delta and g: forward and reverse mode
    against central differences of the solve itself. The clearance is half the static
    deflection, so that the stator carries part of the weight and each field acts."""
    heavy = _beam_rotor(1e-2, g=9.81)  # a clearance it does not reach: the static deflection
    delta = 0.5 * abs(float(heavy.rub_output(heavy.initial_state())[2]))
    rotor = _beam_rotor(delta, g=9.81)
    state, found, _ = rotor.equilibrium_solve(rj.HardContact())
    ux, _, uy, _ = np.asarray(rotor.rub_output(state))
    assert bool(found) and np.hypot(ux, uy) > delta  # in contact

    @jax.jit
    def equilibrium(theta):
        fields = (jnp.asarray(v) for v in (theta[0], theta[1], theta[2], theta[3]))
        r = eqx.tree_at(lambda r: (r.kc, r.mu, r.delta, r.g), rotor, tuple(fields))
        return r.equilibrium_solve(rj.HardContact())[0][: rotor.M.shape[0]]

    theta = jnp.array([KC, MU, delta, 9.81])
    forward = np.asarray(jax.jit(jax.jacfwd(equilibrium))(theta))
    reverse = np.asarray(jax.jit(jax.jacrev(equilibrium))(theta))
    for i, name in enumerate(("kc", "mu", "delta", "g")):
        h = 1e-4 * float(theta[i])
        step = jnp.zeros(4).at[i].set(h)
        central = np.asarray(equilibrium(theta + step) - equilibrium(theta - step)) / (2 * h)
        scale = np.max(np.abs(central))
        assert scale > 0, name
        np.testing.assert_allclose(forward[:, i], central, rtol=0, atol=1e-6 * scale, err_msg=name)
        np.testing.assert_allclose(reverse[:, i], central, rtol=0, atol=1e-6 * scale, err_msg=name)


@pytest.mark.slow
def test_compare_contact_laws_on_a_full_annular_rub_sees_one_force(truth, probe_records):
    """`compare_contact_laws` takes an FERotor (its starts are the guess carried to each
    law's units, an FE rotor having no equation-error estimate). The beam rotor is
    axisymmetric and its rub at SPEED is a synchronous full annular rub: the rub node's
    orbit is a circle, its penetration d constant, so a record shows the contact force at
    that one penetration and nothing of the law's shape. On the noisy bearing-probe record
    of the linear law both laws fit to the noise with the same likelihood (BICs within 2),
    the linear fit's intervals hold kc and mu, and the two fitted laws give one force at
    the rub node's penetration of the fitted orbit: kc_hertz d^1.5 = kc_linear d."""
    _, noisy = probe_records
    # A small global search (the guess is near the record's orbit): 8 Halton starts, one
    # polished, for each law.
    comparison = rj.compare_contact_laws(
        noisy, _guess(truth), node=PROBE, method="periodic", starts=8, polish=1, **TOLERANCES
    )
    linear, hertz = comparison.fits["linear"], comparison.fits["hertz"]
    assert comparison.success and all(comparison.consistent.values()), comparison.reason
    assert abs(float(hertz.bic) - float(linear.bic)) < 2.0
    assert linear.params.probe_node == PROBE
    for name, value in (("kc", KC), ("mu", MU)):
        low, high = linear.interval(name)
        assert low < value < high, (name, low, high)
    # Four settled revolutions, as the rub-node record above: the same compiled simulation.
    at_rub = _simulated(linear.params, truth.rub_node, **TOLERANCES)
    w = np.asarray(at_rub.waveform)
    radius = np.hypot(w[:, 0], w[:, 2])
    assert np.ptp(radius) < 1e-3 * DELTA  # a circle: one penetration
    d = float(np.mean(radius)) - DELTA
    assert d > 0
    force_linear = float(linear.params.kc) * d
    force_hertz = float(hertz.params.kc) * d**1.5
    assert force_hertz == pytest.approx(force_linear, rel=1e-3)
    assert float(hertz.params.mu) == pytest.approx(float(linear.params.mu), rel=1e-3)


def _transient(rotor, node, revolutions: int, noise: float, seed: int = 0) -> rj.Orbit:
    """The first `revolutions` revolutions from rest (the static state: the rub starting,
    a record that does not repeat) at `node`, with noise of `noise` delta (`_record`)."""
    return _record(rotor, node, noise, seed, revolutions=revolutions, keep=revolutions)


SHOOTING = dict(window_revolutions=1.0, anneal=(), search="guess", progress=False, **TOLERANCES)


@pytest.mark.slow
def test_a_one_node_fe_rotor_is_shot_as_its_jeffcott_rotor():
    """The one-node FERotor of `RotorParams` (its state (x, y, x', y'), the disc's whole
    state, which the record gives): multiple shooting of the same noisy record fits the
    same kc and mu, with the same standard errors, as the RotorParams fit (another
    formulation of the same residual: the join rows permuted)."""
    p = rj.presets.symmetric(1, c=4820.0)
    orbit = rj.synthetic_orbit(
        p, 1.54, revolutions=104, keep=3, samples_per_revolution=32, noise=0.01, seed=1
    )
    guess = dataclasses.replace(p, kc=1.3 * p.kc, mu=0.12)
    options = dict(method="shooting", search="guess", progress=False, anneal=(), ftol=1e-12)
    reference = rj.identify(orbit, guess, **options)
    fit = rj.identify(orbit, _jeffcott(guess, extra_dofs=False), **options)
    for f in (reference, fit):
        assert bool(f.success), f.reason
        assert f.method == "shooting"
    assert np.asarray(fit.window_states).shape == np.asarray(reference.window_states).shape
    for name in ("kc", "mu"):
        value = float(getattr(reference.params, name))
        assert float(getattr(fit.params, name)) == pytest.approx(value, rel=1e-5), name
        error = float(reference.stderr[name])
        assert float(fit.stderr[name]) == pytest.approx(error, rel=1e-3), name
    assert float(fit.rms) == pytest.approx(float(reference.rms), rel=1e-6)


@pytest.mark.slow
def test_a_reduced_rotors_transient_at_the_rub_node_is_shot_back(truth):
    """A reduced model (`modes`): three revolutions from rest at the rub node, which do not
    repeat, so that `method="auto"` shoots; from kc 50 % high and mu twice the truth the
    exact record gives back kc and mu."""
    reduced = _reduced(truth)
    record = _transient(reduced, truth.rub_node, 3, 0.0)
    fit = rj.identify(record, _guess(reduced), **SHOOTING)
    assert bool(fit.success), fit.reason
    assert fit.method == "shooting" and fit.period == 0
    assert np.asarray(fit.window_states).shape == (2, reduced.state_size)
    assert float(fit.params.kc) == pytest.approx(KC, rel=1e-4)
    assert float(fit.params.mu) == pytest.approx(MU, rel=1e-4)


@pytest.mark.slow
def test_a_transient_at_a_bearing_probe_is_shot_back(truth):
    """Three revolutions from rest at the bearing probe (not the rub node; the record does
    not repeat): multiple shooting (`method="auto"`) from kc 50 % high and mu twice the
    truth gives back kc and mu on the exact record, and holds them inside the 95 %
    intervals of the noisy one, which rule out the guess. (Three revolutions, as the late
    record below: the same shapes and settings, so one compiled shooting problem.)"""
    exact, noisy = (_transient(truth, PROBE, 3, noise, seed=3) for noise in (0.0, NOISE))
    fits = [rj.identify(record, _guess(truth), node=PROBE, **SHOOTING) for record in (exact, noisy)]
    for fit in fits:
        assert bool(fit.success), fit.reason
        assert fit.method == "shooting" and fit.period == 0
        assert fit.params.probe_node == PROBE
        assert np.asarray(fit.window_states).shape == (2, truth.state_size)
    _check_fitted_back(*fits, rel=1e-3)
    assert float(fits[1].rms) == pytest.approx(NOISE, rel=0.3)


@pytest.mark.slow
def test_a_transient_recorded_late_is_shot_back_by_the_default_search(truth):
    """Revolutions 3 to 6 from rest at the bearing probe: still a transient (`"auto"`
    shoots), and the first window's hidden state is no longer the static one that the
    window starts are tracked from. The default search (`"global"`: the guess and the
    Halton points, screened) on the exact record gives back kc and mu to 1e-4; the
    guess's search on the noisy one holds them inside its 95 % intervals, which rule out
    the guess."""
    response = _simulated(truth, PROBE, revolutions=6, keep=3)  # one simulation, two records
    exact, noisy = (_noisy(response, noise, seed=3) for noise in (0.0, NOISE))
    options = dict(node=PROBE, window_revolutions=1.0, anneal=(), progress=False, **TOLERANCES)
    fits = [
        rj.identify(exact, _guess(truth), **options),
        rj.identify(noisy, _guess(truth), search="guess", **options),
    ]
    for fit in fits:
        assert bool(fit.success), fit.reason
        assert fit.method == "shooting" and fit.period == 0
    _check_fitted_back(*fits, rel=1e-4)


def test_one_node_fe_shooting_residual_is_the_jeffcott_rotors():
    """`multiple_shooting` of an FERotor (the problem `identify(method="shooting")` fits):
    for the one-node rotor of `RotorParams`, whose state is the disc's (x, y, x', y'), the
    start, the residual and its block Jacobian (the observation map's data rows, the join
    rows over the whole state) are the RotorParams problem's with the state components
    permuted, to the integration's accuracy."""
    p = rj.presets.symmetric(1, c=4820.0)
    orbit = rj.synthetic_orbit(p, 1.54, revolutions=10, keep=3, samples_per_revolution=32)
    guess = dataclasses.replace(p, kc=1.2 * p.kc, mu=0.15)
    options = dict(window_revolutions=1.0, rtol=1e-12, atol=1e-17)
    reference = rj.multiple_shooting(orbit, guess, **options)
    problem = rj.multiple_shooting(orbit, _jeffcott(guess, extra_dofs=False), **options)
    perm = np.array([0, 2, 1, 3])  # the FE state (x, y, x', y') of the disc's (x, x', y, y')
    windows = reference.windows
    assert problem.windows == windows and problem.labels == reference.labels
    z = np.asarray(reference.x0)[2:].reshape(windows, 4)
    np.testing.assert_allclose(
        np.asarray(problem.x0)[2:].reshape(windows, 4), z[:, perm], atol=1e-12
    )
    x = np.asarray(reference.x0) + np.random.default_rng(0).normal(0, 0.02, reference.x0.shape)
    x_fe = np.concatenate([x[:2], x[2:].reshape(windows, 4)[:, perm].ravel()])
    contact = rj.SmoothContact(width=0.05)
    r_ref, j_ref, ok_ref = (np.asarray(a) for a in reference.residual_and_jacobian(x, contact))
    r, j, ok = (np.asarray(a) for a in problem.residual_and_jacobian(x_fe, contact))
    assert ok_ref and ok
    n_data = reference.problem.data.size
    rows = np.concatenate(
        [np.arange(n_data), n_data + (4 * np.arange(windows - 1)[:, None] + perm).ravel()]
    )
    columns = np.concatenate([[0, 1], 2 + (4 * np.arange(windows)[:, None] + perm).ravel()])
    assert r.shape == r_ref.shape and j.shape == j_ref.shape
    np.testing.assert_allclose(r, r_ref[rows], atol=1e-8 * np.max(np.abs(r_ref)))
    np.testing.assert_allclose(j, j_ref[rows][:, columns], atol=1e-6 * np.max(np.abs(j_ref)))
