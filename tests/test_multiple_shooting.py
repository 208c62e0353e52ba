"""`rotorjax.multiple_shooting`: `identify`'s multiple-shooting residual as a public
problem, checked by minimising it with an optimiser rotorjax does not use (SciPy's
`least_squares`) back to the true parameters of a noise-free record, and its Jacobian in
forward and reverse mode against central differences."""

import dataclasses

import jax
import numpy as np
import pytest
from scipy.optimize import least_squares

import rotorjax as rj
from rotorjax import presets


@pytest.fixture(scope="module")
def ps1():
    params = presets.symmetric(1, c=4820.0)
    orbit = rj.synthetic_orbit(params, 1.54, revolutions=204, keep=4, samples_per_revolution=32)
    return params, orbit


@pytest.mark.slow
def test_scipy_least_squares_on_the_residual_finds_the_true_parameters(ps1):
    """From kc 30 % high and mu = 0.12, two stages (smoothing 0.05 then 0.002, as
    `identify` anneals) of SciPy's trust-region least squares on the residual and its
    Jacobian return Fig. 4's kc and mu."""
    params, orbit = ps1
    guess = dataclasses.replace(params, kc=1.3 * params.kc, mu=0.12)
    problem = rj.multiple_shooting(orbit, guess)
    assert problem.labels == ("kc", "mu")
    assert problem.x0.shape == (2 + 4 * problem.windows,)
    x = np.asarray(problem.x0)
    for width in (0.05, 0.002):
        contact = rj.SmoothContact(width=width)

        def fun(x, contact=contact):
            return np.asarray(problem.residual(x, contact)[0])

        def jac(x, contact=contact):
            return np.asarray(problem.residual_and_jacobian(x, contact)[1])

        x = least_squares(fun, x, jac=jac, method="trf", x_scale="jac").x
    r, ok = problem.residual(x)
    assert bool(ok)
    fitted = problem.params(x)
    assert float(fitted.kc) == pytest.approx(float(params.kc), rel=5e-3)
    assert float(fitted.mu) == pytest.approx(float(params.mu), rel=5e-3)
    assert float(np.sqrt(np.mean(np.asarray(r) ** 2))) < 1e-3


def test_the_jacobian_forward_against_central_differences_and_reverse_refused(ps1):
    """The block Jacobian and `jax.jacfwd` of the residual against central differences;
    reverse mode is refused (the windows' solves differentiate forward only), never wrong."""
    params, orbit = ps1
    guess = dataclasses.replace(params, kc=1.2 * params.kc, mu=0.15)
    problem = rj.multiple_shooting(orbit, guess, fit=("kc", "mu", "c"), rtol=1e-12, atol=1e-17)
    contact = rj.SmoothContact(width=0.05)
    x = np.asarray(problem.x0) + np.random.default_rng(0).normal(0, 0.02, problem.x0.shape)
    _, forward, ok = problem.residual_and_jacobian(x, contact)
    assert bool(ok)
    dense = jax.jacfwd(lambda x: problem.residual(x, contact)[0])(x)
    with pytest.raises(ValueError, match="Reverse-mode differentiation does not work"):
        jax.jacrev(lambda x: problem.residual(x, contact)[0])(x)
    h = 1e-5
    for k in (0, 1, 2, 3, 8, x.size - 1):
        e = np.zeros_like(x)
        e[k] = h
        fd = (
            np.asarray(problem.residual(x + e, contact)[0])
            - np.asarray(problem.residual(x - e, contact)[0])
        ) / (2 * h)
        scale = 1e-5 * np.max(np.abs(fd)) + 1e-9
        np.testing.assert_allclose(np.asarray(forward)[:, k], fd, atol=scale)
        np.testing.assert_allclose(np.asarray(dense)[:, k], fd, atol=scale)


def test_bad_arguments_raise_naming_them(ps1):
    params, orbit = ps1
    with pytest.raises(ValueError, match="window_revolutions"):
        rj.multiple_shooting(orbit, params, window_revolutions=-1.0)
    with pytest.raises(ValueError, match="fit names RotorParams fields"):
        rj.multiple_shooting(orbit, params, fit=("kc", "spin"))
    with pytest.raises(TypeError, match="orbit must be a rotorjax.Orbit"):
        rj.multiple_shooting(np.zeros(3), params)


def test_a_linear_unknown_is_scaled_by_the_model_and_differentiated(ps1):
    """kxy, of either sign, is fitted linearly over the scale the model declares,
    sqrt(kxx kyy) (`Parameter.scale`, read inside the jitted residual): the parameters at
    the unknowns are guess + scale * x, and the Jacobian's kxy column agrees with central
    differences of the residual."""
    params, orbit = ps1
    guess = dataclasses.replace(params, kxy=0.1 * params.kyy)
    problem = rj.multiple_shooting(orbit, guess, fit=("kc", "kxy"), rtol=1e-12, atol=1e-17)
    assert problem.labels == ("kc", "kxy")
    scale = np.sqrt(float(params.kxx) * float(params.kyy))
    x = np.asarray(problem.x0).copy()
    x[1] = 0.02
    assert float(problem.params(x).kxy) == pytest.approx(float(guess.kxy) + 0.02 * scale)
    contact = rj.SmoothContact(width=0.05)
    r, jac, ok = problem.residual_and_jacobian(x, contact)
    assert bool(ok) and np.all(np.isfinite(np.asarray(r)))
    h = 1e-5
    e = np.zeros_like(x)
    e[1] = h
    fd = (
        np.asarray(problem.residual(x + e, contact)[0])
        - np.asarray(problem.residual(x - e, contact)[0])
    ) / (2 * h)
    assert np.max(np.abs(fd)) > 0
    np.testing.assert_allclose(np.asarray(jac)[:, 1], fd, atol=1e-5 * np.max(np.abs(fd)) + 1e-9)
