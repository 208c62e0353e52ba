"""Identification in the frequency domain (`identify(method="harmonic_balance")`): the
balance Jacobian against forward mode, the residual Jacobian by the implicit function theorem against central differences, the
refusals, and (slow) the fits of oracle records against the truth and against the
time-domain periodic method.

The records are the independent oracle's (`tests/_oracle.py`: SciPy's DOP853 on the
paper's equations, the hard law), never the model `identify` fits.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets
from rotorjax._analysis._harmonic import (
    balance_jacobian,
    balance_residual,
    default_samples,
    low_rank_solve,
    series,
)
from rotorjax._identify import _harmonic
from rotorjax._identify._optimise import levenberg_marquardt
from rotorjax._identify._run import Run
from rotorjax._identify._starts import polished
from rotorjax._identify._unknowns import search_box
from rotorjax._integrate._solve import default_solver
from rotorjax._model._rigid import as_model

import _oracle

PS1 = presets.symmetric(1, c=4820.0)  # Fig. 4: period 2 at n = 1.54 omega_bar


def _orbit(params, ratio, *, noise, seed, keep=10, samples=32):
    t, x, y, speed = _oracle.orbit_record(
        params,
        ratio * float(params.omega_bar),
        revolutions=40 + keep,
        keep=keep,
        samples_per_revolution=samples,
        noise=noise,
        seed=seed,
    )
    return rj.Orbit(t, x, y, speed)


@pytest.fixture(scope="module")
def ps1_record():
    return _orbit(PS1, 1.54, noise=0.01, seed=1)


def _run(contact):
    """The settings `identify` resolves, for a problem built by hand."""
    return Run(
        contact=contact,
        bounds={},
        starts=0,
        polish=1,
        search="guess",
        phase0=0.0,
        offset0=np.zeros(2),
        rtol=1e-10,
        atol=1e-15,
        solver=default_solver(),
        max_steps=20000,
        max_iterations=10,
        ftol=1e-8,
        anneal=(),
        window_revolutions=0.5,
        join_weight=10.0,
        optimizer=None,
        reseeds=0,
    )


def test_balance_jacobian_is_forward_mode_through_the_aft():
    """The balance Jacobian from the field's Jacobian at the samples (the AFT product as a
    discrete convolution) equals forward mode through the whole residual (an independent
    formulation: the dense series and DFT matrices), the hard law, period 1 and 2, to
    round-off."""
    model, law = as_model(PS1), rj.HardContact()
    speed = 1.54 * float(PS1.omega_bar)
    rng = np.random.default_rng(0)
    for harmonics, period in ((5, 1), (8, 2)):
        z = rng.standard_normal((2 * harmonics + 1, 4)) * 0.3
        z /= np.arange(1, 2 * harmonics + 2)[:, None]
        z[1, 0] = z[harmonics + 1, 2] = 1.0  # a whirl through the clearance: contact
        samples = default_samples(harmonics)
        scale = model.clearance

        @jax.jit
        def both(z, period=period, samples=samples):
            dense = jax.jacfwd(balance_residual, argnums=3)(
                model, speed, law, z, period, samples, scale
            )
            fast = balance_jacobian(model, speed, law, z, period, samples, scale)
            return dense.reshape(z.size, z.size), fast

        dense, fast = both(jnp.asarray(z))
        np.testing.assert_allclose(fast, dense, atol=1e-12 * float(jnp.max(jnp.abs(dense))))


def test_low_rank_solve_is_the_dense_solve():
    """The balance Jacobian's solve by its low-rank split (mean sample Jacobian, rank-2
    deviations: the two-DOF rub's force directions and node displacement; Woodbury's
    identity) equals the dense LU solve of `balance_jacobian`'s matrix to round-off, on a
    period-2 orbit through the clearance; a split of rank 1 leaves the deviations out and
    says so (`captured` false)."""
    model, law = as_model(PS1), rj.HardContact()
    speed = 1.54 * float(PS1.omega_bar)
    rng = np.random.default_rng(1)
    solve = jax.jit(low_rank_solve, static_argnums=(4, 5, 8))
    harmonics, period = 8, 2
    z = rng.standard_normal((2 * harmonics + 1, 4)) * 0.3
    z /= np.arange(1, 2 * harmonics + 2)[:, None]
    z[1, 0] = z[harmonics + 1, 2] = 1.0  # a whirl through the clearance: contact
    samples = default_samples(harmonics)
    args = (model, speed, law, jnp.asarray(z), period, samples, model.clearance)
    matrix = jax.jit(balance_jacobian, static_argnums=(4, 5))(*args)
    rhs = rng.standard_normal((z.size, 3))
    dense = np.linalg.solve(np.asarray(matrix), rhs)
    y, captured, finite = solve(*args, jnp.asarray(rhs), 2)
    assert bool(captured) and bool(finite)
    np.testing.assert_allclose(np.asarray(y), dense, atol=1e-11 * np.max(np.abs(dense)))
    _, captured, _ = solve(*args, jnp.asarray(rhs), 1)
    assert not bool(captured)


def test_harmonic_jacobian_is_the_implicit_function_theorem(ps1_record):
    """The residuals' Jacobian (dZ/dtheta by the implicit function theorem from the
    balance's own LU factors) against central differences of the residuals, each with its
    own Newton solve, for kc, mu and the imbalance phase; by the dense solves and by the
    low-rank split (rank 2, `low_rank_solve`), which give the same residuals. A smooth law
    and a small H keep it fast: the derivative's correctness does not depend on either."""
    fit = ("kc", "mu", "imbalance_phase")
    law = rj.SmoothContact(0.2)
    dense = _harmonic.harmonic_problem(ps1_record, as_model(PS1), fit, 2, 12, _run(law))
    assert dense.width is None  # four states: dense solves by default
    x = np.array([0.05, -0.1, 0.02])
    jacobians = []
    for setup in (dense, dense._replace(width=2)):
        jacobians.append(_implicit_jacobian_checked(setup, law, x))
    np.testing.assert_allclose(jacobians[1], jacobians[0], atol=1e-9 * np.max(np.abs(jacobians[0])))


def _implicit_jacobian_checked(setup, law, x):
    """The residuals' Jacobian at `x`, checked against central differences."""
    central = setup.evaluations(law, setup.z0, x)
    r, jac, ok = central.residual_and_jacobian(x)
    assert ok
    central.record(x, 0.5 * float(r @ r))

    def evaluations():
        # Newton's method from the central orbit, so that each point solves for its own
        # orbit on the same branch (a fresh evaluations object: nothing predicted).
        return setup.evaluations(law, central.z, x)

    h = 1e-6
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        (plus, ok_plus), (minus, ok_minus) = (
            evaluations().residual(x + step),
            evaluations().residual(x - step),
        )
        assert ok_plus and ok_minus
        fd = (plus - minus) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-5 * np.max(np.abs(fd)))
    if setup.width is not None:
        assert central.width == setup.width  # the split held throughout
    return jac


def _balance_fit(record, monkeypatch):
    """The balance fit of kc and mu (H = 12, `SmoothContact(0.2)`) from x0, with the
    correction's time-domain polish left out: (setup, law, box, x0, evaluations, end)."""
    monkeypatch.setattr(_harmonic, "CORRECTION_ITERATIONS", 0)
    fit = ("kc", "mu")
    law = rj.SmoothContact(0.2)
    setup = _harmonic.harmonic_problem(record, as_model(PS1), fit, 2, 12, _run(law))
    box = search_box(fit, as_model(PS1))
    x0 = np.array([0.1, 0.05])
    ev = setup.evaluations(law, setup.z0, x0)
    end = levenberg_marquardt(ev, x0, box, 20, 1e-10)
    assert end.converged, end.message
    return setup, law, box, x0, ev, end


def _is_the_time_domain_run(setup, law, ev, end, fixed, rtol):
    """Assert that run `fixed` is at `end.x` with the periodic method's residuals and
    Jacobian there (the k-revolution map's orbit from the balance orbit's state), to
    `rtol` = (residuals', Jacobian's) of their largest; returns those residuals."""
    np.testing.assert_array_equal(fixed["x"], end.x)
    state = np.asarray(series(ev.z, 0.0, 2))
    r_time, j_time, ok = setup.steady.evaluations(law, state, end.x).residual_and_jacobian(end.x)
    assert ok
    np.testing.assert_allclose(fixed["r"], r_time, atol=rtol[0] * np.max(np.abs(r_time)))
    np.testing.assert_allclose(fixed["jac"], j_time, atol=rtol[1] * np.max(np.abs(j_time)))
    return r_time


def test_the_correction_makes_the_residuals_the_time_domain_ones(ps1_record, monkeypatch):
    """Defect correction (`defect_corrected`, its time-domain polish left out): at the
    balance fit's optimum the corrected residuals and their Jacobian are the periodic
    method's there (the k-revolution map's orbit, solved here on its own from the balance
    orbit's state at tau = 0: at these parameters, far from the record's, the record's own
    start settles on another orbit) to the Newton tolerances, and the correction is what
    the truncation of the series leaves (nonzero)."""
    setup, law, box, x0, ev, end = _balance_fit(ps1_record, monkeypatch)
    corrected = _harmonic.defect_corrected(setup, law, polished(end, ev, x0), box, _run(law))
    assert corrected is not None
    fixed_setup, fixed, _, monodromy, revolutions = corrected
    assert revolutions > 0 and np.all(np.isfinite(monodromy))
    r_time = _is_the_time_domain_run(setup, law, ev, end, fixed, rtol=(1e-7, 1e-6))
    assert np.max(np.abs(fixed_setup.correction[0])) > 1e-4 * np.max(np.abs(r_time))


def test_without_a_balance_orbit_at_the_optimum_the_time_domain_fit_is_the_outcome(
    ps1_record, monkeypatch
):
    """Where the balance has no orbit at the corrected optimum (Newton's method cycling
    at the hard law's kink; here every balance solve after the fit fails), the run
    `defect_corrected` returns is the periodic method's own at x*: its residuals and
    Jacobian those of the k-revolution map's orbit there, the setup without a
    correction."""
    setup, law, box, x0, ev, end = _balance_fit(ps1_record, monkeypatch)
    monkeypatch.setattr(_harmonic.HarmonicEvaluations, "newton", lambda *args, **kw: None)
    corrected = _harmonic.defect_corrected(setup, law, polished(end, ev, x0), box, _run(law))
    assert corrected is not None
    fixed_setup, fixed, state, monodromy, _ = corrected
    assert fixed_setup.correction is None
    _is_the_time_domain_run(setup, law, ev, end, fixed, rtol=(1e-9, 1e-8))
    assert np.all(np.isfinite(state)) and np.all(np.isfinite(monodromy))


def test_bad_harmonics_and_records_are_refused(ps1_record):
    """A bad `harmonics` is refused naming the argument, before any work; so is
    `harmonics` for another method; a record that does not repeat (a 0.1 delta step in x
    half-way) is refused for method="harmonic_balance" as for "periodic"; and a fit is
    not differentiable (reverse mode through `identify` is refused)."""
    for bad, error in ((0, ValueError), (2.5, TypeError), (True, TypeError)):
        with pytest.raises(error, match="harmonics must be an integer >= 1"):
            rj.identify(ps1_record, PS1, method="harmonic_balance", harmonics=bad, progress=False)
    with pytest.raises(ValueError, match="harmonics is for method='harmonic_balance'"):
        rj.identify(ps1_record, PS1, method="periodic", harmonics=40, progress=False)
    x = np.array(ps1_record.x)
    x[x.size // 2 :] += 0.1 * float(PS1.delta)
    broken = rj.Orbit(ps1_record.t, x, ps1_record.y, ps1_record.speed)
    for method in ("periodic", "harmonic_balance"):
        with pytest.raises(ValueError, match=f"method='{method}' needs a record that repeats"):
            rj.identify(broken, PS1, method=method, progress=False)

    def rms(kc):
        guess = dataclasses.replace(PS1, kc=kc)
        return rj.identify(ps1_record, guess, method="harmonic_balance", progress=False).rms

    with pytest.raises(TypeError, match="not jittable or differentiable"):
        jax.grad(rms)(float(PS1.kc))


@pytest.mark.slow
def test_ps1_is_recovered_and_agrees_with_the_periodic_method(ps1_record):
    """Fig. 4's period-2 rub at 1 % noise from kc off by 2 and mu = 0.1: the
    frequency-domain fit is a success, holds the truth inside both 95 % intervals, each
    value lies inside the time-domain periodic fit's interval and vice versa, and the two
    agree to a hundredth of a standard error."""
    guess = dataclasses.replace(PS1, kc=2 * PS1.kc, mu=0.1)
    hb = rj.identify(ps1_record, guess, method="harmonic_balance", progress=False)
    periodic = rj.identify(ps1_record, guess, method="periodic", progress=False)
    assert bool(hb.success), hb.reason
    assert hb.method == "harmonic_balance" and hb.period == 2
    assert hb.misfit_ratio < hb.misfit_threshold
    for name in ("kc", "mu"):
        true = float(getattr(PS1, name))
        low, high = hb.interval(name)
        assert low < true < high, (name, low, high)
        p_low, p_high = periodic.interval(name)
        assert p_low < hb.value(name) < p_high
        assert low < periodic.value(name) < high
        # The defect correction ends at the time-domain fit's optimum, not at the series'
        # biased one (kc 2-3 % low at these harmonics: 2-3 standard errors).
        gap = abs(hb.value(name) - periodic.value(name))
        assert gap < 0.01 * float(periodic.stderr[name]), (name, gap, periodic.stderr[name])


@pytest.mark.slow
def test_a_reduced_fe_record_is_fitted_back():
    """A reduced FE rotor (`modes=2`, tests/test_fe_identify.py's) at its bearing probe, 1 %
    noise: the frequency-domain fit's unknowns are the modal coordinates' harmonics; it is
    a success and its 95 % intervals hold kc and mu and rule out the guess."""
    from test_fe_identify import KC, MU, NOISE, PROBE, _beam_rotor, _guess, _record, _reduced

    reduced = _reduced(_beam_rotor(2e-5), probe_nodes=(PROBE,))
    record = _record(reduced, PROBE, NOISE, seed=3)
    fit = rj.identify(
        record,
        _guess(reduced),
        node=PROBE,
        method="harmonic_balance",
        search="guess",
        progress=False,
    )
    assert bool(fit.success), fit.reason
    assert fit.method == "harmonic_balance" and fit.period == 1
    for name, value, start in (("kc", KC, 1.5 * KC), ("mu", MU, 2 * MU)):
        low, high = fit.interval(name)
        assert low < value < high, (name, low, high)
        assert not low < start < high, (name, low, high)
