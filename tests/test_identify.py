"""Identification of kc and mu (and other fields) from synthetic hard-law orbits."""

import dataclasses
import json

import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets
from rotorjax._identify import _estimate, _shooting, _verdict
from rotorjax._model._rigid import as_model
from rotorjax._results import RESULTS
from rotorjax._integrate._solve import default_solver


@pytest.fixture(scope="module")
def ps1():
    params = presets.symmetric(1, c=4820.0)
    orbit = rj.synthetic_orbit(params, 1.54, revolutions=210, keep=10, samples_per_revolution=32)
    return params, orbit


def _problem(params, orbit, windows=3, per_window=16):
    tau = np.asarray(orbit.tau)
    index = per_window * np.arange(windows)[:, None] + np.arange(per_window + 1)[None, :]
    delta = float(params.delta)
    data = np.stack([np.asarray(orbit.x)[index], np.asarray(orbit.y)[index]], -1) / delta
    mask = np.ones(index.shape)
    mask[:-1, -1] = 0.0
    return _shooting.ShootingProblem(
        guess=as_model(params),
        speed=orbit.speed,
        taus=jnp.asarray(tau[index]),
        data=jnp.asarray(data),
        mask=jnp.asarray(mask),
        join_weight=jnp.asarray(10.0),
        rtol=jnp.asarray(1e-12),
        atol=jnp.asarray(1e-17),
        fit=("kc", "mu", "c"),
        solver=default_solver(),
        max_steps=20000,
    )


def test_jacobian_matches_finite_differences(ps1):
    """The assembled multiple-shooting Jacobian (forward mode through diffrax and the
    smoothed law) against central differences of the residual."""
    params, orbit = ps1
    problem = _problem(params, orbit)
    contact = rj.SmoothContact(width=jnp.asarray(0.05))
    rng = np.random.default_rng(0)
    x = np.concatenate([[0.1, -0.2, 0.05], rng.normal(0, 0.5, 12)])
    _, jac, ok = _shooting.shooting_residual_and_jacobian(problem, jnp.asarray(x), contact)
    assert bool(ok)
    jac = np.asarray(jac)
    h = 1e-6
    for k in [0, 1, 2, 3, 6, 9, 14]:
        e = np.zeros_like(x)
        e[k] = h
        plus = np.asarray(_shooting.shooting_residual(problem, jnp.asarray(x + e), contact)[0])
        minus = np.asarray(_shooting.shooting_residual(problem, jnp.asarray(x - e), contact)[0])
        fd = (plus - minus) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-5 * np.max(np.abs(fd)) + 1e-9)


def test_identifies_kc_mu_noise_free_period2(ps1):
    """Fig. 4's period-2 orbit (PS1, c = 4820): from kc off by 2 and mu = 0.1."""
    params, orbit = ps1
    guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
    fit = rj.identify(orbit, guess)
    assert bool(fit.success), fit.reason
    assert fit.check() is fit
    assert float(fit.params.kc) == pytest.approx(float(params.kc), rel=5e-3)
    assert float(fit.params.mu) == pytest.approx(float(params.mu), rel=5e-3)
    # The known fields are untouched, the fitted orbit overlays the data.
    assert float(fit.params.c) == float(params.c)
    assert fit.rms < 1e-3
    assert fit.model.shape == fit.measured.shape
    assert set(fit.stderr) == {"kc", "mu"}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(fit=("kc", "spin")), "fit names RotorParams fields"),
        (dict(fit=("kc", "kc")), "twice"),
        (dict(fit=()), "at least one"),
        (dict(window_revolutions=-1.0), "window_revolutions"),
        (dict(window_revolutions=8.0), "two windows"),
        (dict(join_weight=0.0), "join_weight"),
        (dict(anneal=(1.5,)), "anneal"),
    ],
)
def test_identify_rejects_bad_arguments(ps1, kwargs, match):
    params, orbit = ps1
    with pytest.raises(ValueError, match=match):
        rj.identify(orbit, params, **kwargs)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(reseeds=-1), ValueError, "reseeds must be an integer >= 0"),
        (dict(reseeds=1.5), TypeError, "reseeds must be an integer"),
        (dict(optimizer="adam"), TypeError, "optimizer must be None .* optax"),
        (dict(max_iterations=10.5), TypeError, "max_iterations must be an integer >= 1"),
        (dict(max_iterations=0), ValueError, "max_iterations must be an integer >= 1"),
        (dict(max_steps=0), ValueError, "max_steps must be an integer >= 1"),
        (dict(window_revolutions="0.5"), TypeError, "window_revolutions must be a real"),
        (dict(rtol="1e-9"), TypeError, "rtol must be a real"),
        (dict(ftol=2.0), ValueError, "ftol must be in"),
        (dict(contact="hard"), TypeError, "contact must be a contact law"),
        (dict(anneal=0.05), TypeError, "anneal must be a sequence"),
    ],
)
def test_identify_rejects_bad_argument_types(ps1, kwargs, error, match):
    """Issue 15 item 6: a clear error naming the argument and what it allows, before any
    work starts."""
    params, orbit = ps1
    with pytest.raises(error, match=match):
        rj.identify(orbit, params, **kwargs)


@pytest.mark.slow
def test_max_steps_is_a_budget_per_revolution(ps1):
    """max_steps=1 a revolution cannot integrate a half-revolution window: the fit fails,
    reported (not raised), and check() raises with that reason."""
    params, orbit = ps1
    fit = rj.identify(orbit, params, max_steps=1, anneal=())
    assert not bool(fit.success)
    assert "solve failed" in fit.reason
    with pytest.raises(RuntimeError, match="solve failed"):
        fit.check()


def test_noise_level_estimated_from_the_record(ps1):
    """The probe noise identify judges the misfit against, from sixth differences of the
    record alone, against the standard deviation the synthetic record was made with
    (320 samples a probe: the estimate scatters by about 10 %, margin 2.5x), and far below
    the misfit floor on a noise-free record."""
    params, orbit = ps1
    delta = float(params.delta)
    assert _verdict.noise_level(orbit, delta) < 1e-2 * _verdict.MISFIT_FLOOR
    for seed in (0, 1):
        noisy = rj.synthetic_orbit(
            params,
            1.54,
            revolutions=210,
            keep=10,
            samples_per_revolution=32,
            noise=0.01,
            seed=seed,
        )
        assert _verdict.noise_level(noisy, delta) == pytest.approx(0.01, rel=0.25)


@pytest.mark.slow
def test_wrong_clearance_is_not_a_success(ps1):
    """Issue 15 item 2: the record simulated with delta, fitted with delta 10 % too large.
    The model's contact starts beyond most of the measured rub, kc runs away (to 2e30 +/-
    4e34 before this check) and the orbit cannot be matched: not a success, and the reason
    names the unidentified kc and the misfit. The record is periodic: the steady-state fit,
    its best start polished, is the one judged (the multiple-shooting fallback's verdict on
    this record is tested with a wrong speed)."""
    params, orbit = ps1
    wrong = dataclasses.replace(params, delta=1.1 * params.delta)
    fit = rj.identify(orbit, wrong, method="periodic", polish=1)
    assert not bool(fit.success)
    assert "kc is not determined by the data" in fit.reason
    assert "misfit is inconsistent with the noise" in fit.reason
    assert fit.misfit_ratio > fit.misfit_threshold
    with pytest.raises(RuntimeError, match="misfit"):
        fit.check()


@pytest.mark.slow
@pytest.mark.parametrize("factor", [1.02, 0.98])
def test_wrong_speed_is_not_a_success(ps1, factor):
    """Issue 15 item 2: the same noise-free record with its speed 2 % off (before this
    check: success with kc 25 times too small, rms misfit 0.25 delta). The misfit stands
    far above the noise estimated from the record: not a success."""
    params, orbit = ps1
    wrong = rj.Orbit(orbit.t, orbit.x, orbit.y, factor * orbit.speed)
    fit = rj.identify(wrong, params)
    assert not bool(fit.success)
    assert "misfit is inconsistent with the noise" in fit.reason
    assert fit.misfit_ratio > fit.misfit_threshold
    assert fit.rms > 100 * fit.noise


def test_identify_needs_positive_guess_for_log_fields(ps1):
    params, orbit = ps1
    with pytest.raises(ValueError, match="guess of mu must be > 0"):
        rj.identify(orbit, dataclasses.replace(params, mu=0.0))


@pytest.fixture(scope="module")
def chaotic():
    """Fig. 13's chaotic orbit (asymmetric set 2, n = 2 omega_bar): deep, short rubs."""
    params = presets.asymmetric(2)
    orbit = rj.synthetic_orbit(params, 2.0, revolutions=312, keep=12, samples_per_revolution=64)
    return params, orbit


def test_upsample_is_exact_for_cubics():
    """The 4-point Lagrange interpolation the equation-error estimate integrates on
    reproduces any cubic, the end intervals (one-sided stencils) included."""
    tau = np.linspace(0.3, 2.0, 11)
    cubic = np.polynomial.Polynomial([0.2, -1.0, 0.7, 0.4])
    fine_tau, fine = _estimate.upsample(tau, cubic(tau), 5)
    assert fine_tau.size == 5 * (tau.size - 1) + 1
    np.testing.assert_allclose(fine_tau[::5], tau)
    np.testing.assert_allclose(fine, cubic(fine_tau), rtol=1e-12, atol=1e-12)


def test_equation_error_estimate_against_the_true_values(chaotic):
    """The closed-form weak-form estimate from the hard-law record lands near the values
    that generated it; fitting only one of kc, mu uses the other's known value."""
    params, orbit = chaotic
    model = as_model(params)
    both = _estimate.equation_error_estimate(orbit, model, ("kc", "mu"))
    assert both["kc"] == pytest.approx(float(params.kc), rel=0.01)
    assert both["mu"] == pytest.approx(float(params.mu), rel=0.01)
    kc_only = _estimate.equation_error_estimate(orbit, model, ("kc", "c"))
    assert set(kc_only) == {"kc"}
    assert kc_only["kc"] == pytest.approx(float(params.kc), rel=0.01)
    mu_only = _estimate.equation_error_estimate(orbit, model, ("mu",))
    assert mu_only["mu"] == pytest.approx(float(params.mu), rel=0.01)
    # A record that never touches the stator says nothing about the contact.
    free = rj.synthetic_orbit(params, 0.5, revolutions=54, keep=4, samples_per_revolution=32)
    assert np.max(np.hypot(free.x, free.y)) < float(params.delta)
    assert _estimate.equation_error_estimate(free, model, ("kc", "mu")) == {}


def test_identify_rejects_bad_start(ps1):
    params, orbit = ps1
    with pytest.raises(ValueError, match="search must be"):
        rj.identify(orbit, params, search="truth")


def test_cli_identify_prints_fit_and_writes_figure(ps1, tmp_path, capsys):
    """`rotorjax identify` on a CSV written by Orbit.to_csv."""
    from rotorjax._cli import main

    params, orbit = ps1
    path = tmp_path / "orbit.csv"
    orbit.to_csv(path)
    code = main(
        [
            "identify",
            str(path),
            "--preset",
            "sym1",
            "--set",
            "c=4820",
            "--speed",
            repr(float(orbit.speed)),
            "--set",
            f"kc={2 * float(params.kc)!r}",
            "--set",
            "mu=0.1",
            "--out",
            str(tmp_path / "fits"),
        ]
    )
    (run,) = (tmp_path / "fits").iterdir()
    figure = run / "fit.png"
    out = capsys.readouterr().out
    assert code == 0, out
    values = {}
    for line in out.splitlines():
        name, _, rest = line.strip().partition(" = ")
        if name in ("kc", "mu"):
            values[name] = float(rest.split()[0])
    assert values["kc"] == pytest.approx(float(params.kc), rel=5e-3)
    assert values["mu"] == pytest.approx(float(params.mu), rel=5e-3)
    assert figure.stat().st_size > 10_000
    record = json.loads((run / "fit.json").read_text())
    assert record["success"] and record["values"]["kc"] == pytest.approx(values["kc"], rel=1e-4)
    assert run.name == f"sym1_c4820_mu0.1_kc1.6e+09_orbit_fit-kc-mu_speed{float(orbit.speed)!r}"


@pytest.mark.slow
@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_identifies_chaotic_record_of_40_revolutions(noise):
    """Fig. 13's chaotic case at full size (40 revolutions, 64 a revolution), from kc off
    by 2 and mu = 0.1: from the guess itself some windows settle in local minima (kc
    about 12 % high); from the equation-error start the fit recovers kc, mu, and with
    probe noise of 1 % of delta the truth lies within a few reported standard errors.
    The global search screens its starts as by default and polishes the best one only
    (the estimate wins the screen; polishing two more starts asserted nothing)."""
    params = presets.asymmetric(2)
    orbit = rj.synthetic_orbit(
        params, 2.0, revolutions=340, keep=40, samples_per_revolution=64, noise=noise
    )
    guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
    fit = rj.identify(orbit, guess, polish=1)
    assert bool(fit.success), fit.reason
    assert float(fit.start.kc) != float(guess.kc)  # the estimate, not the guess
    assert fit.value_history.shape == (fit.loss_history.size, 2)
    assert np.all(np.diff(np.asarray(fit.revolution_history)) > 0)
    np.testing.assert_allclose(fit.value_history[-1], [fit.params.kc, fit.params.mu])
    tolerance = {"kc": 5e-3, "mu": 5e-3} if noise == 0 else {"kc": 0.02, "mu": 0.05}
    for name, rel in tolerance.items():
        true = float(getattr(params, name))
        value = float(getattr(fit.params, name))
        assert value == pytest.approx(true, rel=rel)
        if noise > 0:
            assert abs(value - true) <= 3.5 * float(fit.stderr[name])


@pytest.mark.slow
def test_a_record_it_cannot_fit_is_not_reported_as_success(ps1):
    """A probe glitch (a 0.3 delta step in x over half a revolution) leaves a few windows
    far worse fitted than the rest: the fit must say so instead of claiming success."""
    params, orbit = ps1
    x = np.array(orbit.x)
    glitch = slice(4 * 32, 4 * 32 + 16)
    x[glitch] += 0.3 * float(params.delta)
    faulty = rj.Orbit(t=orbit.t, x=jnp.asarray(x), y=orbit.y, speed=orbit.speed)
    fit = rj.identify(faulty, dataclasses.replace(params, kc=2 * params.kc, mu=0.1))
    assert not bool(fit.success)
    assert "not fitted" in fit.reason


@pytest.mark.slow
def test_fit_result_code_is_its_first_failed_check(ps1):
    """`Fit.result` is the code, in `Fit.outcomes`, of the first check the fit failed: 0
    for a fit of the right model; for the record fitted at a 2 % wrong speed (the optimiser
    converges, every solve succeeds), the misfit test, whose words open the reason."""
    params, orbit = ps1
    right = rj.identify(orbit, params, progress=False)
    assert bool(right.success) and rj.Fit.outcomes[right.result] is RESULTS.successful
    wrong = rj.identify(rj.Orbit(orbit.t, orbit.x, orbit.y, 1.02 * orbit.speed), params)
    assert not bool(wrong.success)
    assert rj.Fit.outcomes[wrong.result] is RESULTS.misfit_above_noise
    assert wrong.reason.startswith("the misfit is inconsistent with the noise")
