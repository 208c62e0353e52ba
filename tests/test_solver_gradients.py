"""Derivatives of `simulate` through every solver rotorjax ships, against central differences.

The smoothed-contact Fig. 4 case (symmetric set 1, c = 4820 N s/m, n = 1.54 omega_n,
`SmoothContact(width=0.01)`), a few revolutions with rub, at simulate's tolerances. The
output is the sum of the kept Poincare points' u_x / delta; the parameters are kc and mu.
Forward mode (`jax.jvp` with `adjoint=ForwardMode()`) for both solvers; reverse mode
(`jax.grad`) for the default diffrax Tsit5, and for `UnrolledTsit5` the check that reverse mode
raises instead of returning a wrong gradient.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import pytest

import rotorjax

PARAMS = rotorjax.presets.symmetric(1, c=4820.0)
CONTACT = rotorjax.SmoothContact(width=0.01)
NAMES = ("kc", "mu")
BASE = {name: float(getattr(PARAMS, name)) for name in NAMES}
# Tolerances tight enough that the controller's step-size decisions do not dominate the
# differences (at simulate's default rtol 1e-9 they are noise below a relative step ~1e-4).
RTOL_SOLVE, ATOL_SOLVE = 1e-12, 1e-16
# Central-difference step, relative to each parameter.
STEP = 1e-3
# Measured relative errors against these central differences: at most 1.1e-6 (both solvers,
# both modes, kc and mu; with steps 1e-4 / 1e-5 the differences themselves are worse, 3e-6 /
# 3e-5). Tolerance: 9x the largest, still 3000x below the 3.5 % of the old reverse mode.
RTOL = 1e-5

REVERSE = diffrax.RecursiveCheckpointAdjoint()
# None: simulate's default solver (diffrax's Tsit5).
SOLVERS = {
    "default Tsit5": None,
    "UnrolledTsit5": rotorjax.UnrolledTsit5(),
}


def output(values, solver, adjoint=REVERSE):
    params = eqx.tree_at(
        lambda p: [getattr(p, n) for n in NAMES], PARAMS, [values[n] for n in NAMES]
    )
    response = rotorjax.simulate(
        params,
        1.54,
        revolutions=3,
        keep=2,
        contact=CONTACT,
        solver=solver,
        adjoint=adjoint,
        rtol=RTOL_SOLVE,
        atol=ATOL_SOLVE,
    )
    return jnp.sum(response.poincare[:, 0]) / PARAMS.delta


def central_differences(solver):
    values = {n: jnp.asarray(v) for n, v in BASE.items()}
    out = {}
    for name in NAMES:
        h = STEP * BASE[name]
        up = output({**values, name: values[name] + h}, solver)
        down = output({**values, name: values[name] - h}, solver)
        out[name] = float((up - down) / (2 * h))
    return out


@pytest.fixture(scope="module", params=list(SOLVERS))
def solver_and_differences(request):
    solver = SOLVERS[request.param]
    return request.param, solver, central_differences(solver)


def _check(derivative, reference, label):
    for name in NAMES:
        error = abs(derivative[name] - reference[name]) / abs(reference[name])
        assert error < RTOL, (
            f"{label} d/d{name}: {derivative[name]} vs {reference[name]} ({error:.1e})"
        )


def test_forward_mode_matches_central_differences(solver_and_differences):
    label, solver, reference = solver_and_differences
    values = {n: jnp.asarray(v) for n, v in BASE.items()}
    derivative = {}
    for name in NAMES:
        tangent = {n: jnp.asarray(1.0 if n == name else 0.0) for n in NAMES}
        _, dot = jax.jvp(lambda v: output(v, solver, diffrax.ForwardMode()), (values,), (tangent,))
        derivative[name] = float(dot)
    _check(derivative, reference, f"{label} forward mode")


def test_reverse_mode_matches_central_differences_or_raises(solver_and_differences):
    label, solver, reference = solver_and_differences
    values = {n: jnp.asarray(v) for n, v in BASE.items()}
    if isinstance(solver, rotorjax.UnrolledTsit5):
        with pytest.raises(Exception, match="cannot be differentiated in reverse mode"):
            jax.grad(output)(values, solver)
        return
    grad = jax.grad(output)(values, solver)
    _check({n: float(grad[n]) for n in NAMES}, reference, f"{label} reverse mode")
