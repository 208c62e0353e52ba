"""Derivatives through the solve with the hard contact law, against central differences.

The hard law's force is continuous at r = delta but its Jacobian jumps there; without the
switching step-size control (`rotorjax._integrate._controller`) steps straddling the kink made the
derivatives first-order accurate in the step size: 11 % off for d/dmu over 5 revolutions
at the default tolerance (benchmarks/hard_derivatives.py).
"""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from _steps import recorded_steps, stage_gaps

PARAMS = rj.presets.symmetric(1, c=4820.0)  # Fig. 4: period 2 at n = 1.54 omega_n
DELTA = float(PARAMS.delta)
REVOLUTIONS = 20
# Measured: relative error <= 2e-6 (forward and reverse) at the default tolerances, 1e-9
# with the central differences at rtol 1e-12 and a 1e-6 step; issue 15 asks for 1 %.
RTOL = 1e-3


def _objectives(theta, adjoint, rtol=1e-9, atol=1e-13):
    """sum(P[:, 0] + P[:, 2]) / delta over the first 5 and all 20 revolutions, as functions
    of (mu, log kc) offsets."""
    p = dataclasses.replace(PARAMS, mu=PARAMS.mu + theta[0], kc=PARAMS.kc * (1.0 + theta[1]))
    r = rj.simulate(
        p,
        1.54,
        revolutions=REVOLUTIONS,
        keep=REVOLUTIONS,
        samples_per_revolution=1,
        rtol=rtol,
        atol=atol,
        adjoint=adjoint,
    )
    per_revolution = (r.poincare[:, 0] + r.poincare[:, 2]) / DELTA
    return jnp.stack([jnp.sum(per_revolution[:5]), jnp.sum(per_revolution)])


@pytest.fixture(scope="module")
def central_differences():
    step = 1e-6

    def f(t):
        adjoint = diffrax.RecursiveCheckpointAdjoint()
        return _objectives(jnp.asarray(t), adjoint, rtol=1e-12, atol=1e-16)

    columns = []
    for i in range(2):
        e = np.zeros(2)
        e[i] = step
        columns.append((f(e) - f(-e)) / (2 * step))
    return np.stack(columns, axis=1)  # (objective, parameter)


@pytest.mark.parametrize("mode", ["forward", "reverse"])
def test_hard_law_derivatives_match_central_differences(central_differences, mode):
    zero = jnp.zeros(2)
    if mode == "forward":
        jac = jax.jacfwd(lambda t: _objectives(t, diffrax.ForwardMode()))(zero)
    else:
        jac = jax.jacrev(lambda t: _objectives(t, diffrax.RecursiveCheckpointAdjoint()))(zero)
    np.testing.assert_allclose(np.asarray(jac), central_differences, rtol=RTOL)


@pytest.mark.parametrize("touch", [0.0, 1e-6])
def test_grazing_orbit_does_not_stall(touch):
    """The contact-free steady orbit (imbalance response about the static deflection, in
    closed form) with the clearance at its largest radius, less `touch`: r reaches delta
    with r' = 0 once a revolution. The solve succeeds with at most 1.5 times the steps of
    the same orbit inside a wide clearance (measured: 1.06 and 1.18 times), and its
    derivatives are finite."""
    n = 1.54 * float(PARAMS.omega_bar)
    m, k, c, e, g = (float(getattr(PARAMS, f)) for f in ("m", "kxx", "c", "e", "g"))
    a = e / (k / (m * n**2) - 1 + 1j * c / (m * n))  # u_x + i u_y = a exp(i tau) + static
    sag = m * g / k
    x0 = np.array([a.real, -a.imag, a.imag - sag, a.real])
    radius = abs(a) + sag

    def solve(mu, delta):
        p = dataclasses.replace(PARAMS, mu=mu, delta=delta)
        return rj.simulate(p, 1.54, revolutions=20, keep=5, x0=x0, adjoint=diffrax.ForwardMode())

    free = solve(PARAMS.mu, 2.0 * radius)
    response = solve(PARAMS.mu, (1.0 - touch) * radius)
    assert bool(response.success)
    assert int(response.num_steps) < 1.5 * int(free.num_steps)
    d = jax.jacfwd(lambda mu: solve(mu, (1.0 - touch) * radius).final_state)(PARAMS.mu)
    assert np.all(np.isfinite(np.asarray(d)))


def test_contact_laws_declare_their_kink():
    """The hard law's switching function is the gap r - delta, with a finite gradient at the
    centre; the C^2 smooth law declares none (its solves use the plain PID controller)."""
    hard = rj.HardContact()
    np.testing.assert_allclose(hard.switching(3e-5, 4e-5, DELTA), 5e-5 - DELTA, rtol=1e-15)
    grad = jax.grad(lambda u: hard.switching(u[0], u[1], DELTA))(jnp.zeros(2))
    assert np.all(np.isfinite(np.asarray(grad)))
    assert rj.SmoothContact(width=0.01).switching(3e-5, 4e-5, DELTA) is None


@pytest.mark.slow
@pytest.mark.parametrize("control", ["switching", "landing"])
def test_no_step_but_the_slivers_has_stages_across_the_kink(control):
    """Every accepted step of the derivatives' step control longer than a sliver (1e-7 of
    the step size the PID controller wanted; here: of the longest step) has all of Tsit5's
    stages on one side of r = delta: the landings' margins (`widest` among them) keep the
    stages at c = 1 off the kink. 5 revolutions of the Fig. 4 case. The sweeps'
    `LandingController`, which lets steps straddle the kink, is the check's control: there
    the same count finds straddling steps."""
    from rotorjax._integrate._controller import landing_controller, switching_controller

    field = rj.VectorField(PARAMS, rj.HardContact(), 1.54 * float(PARAMS.omega_bar))
    wrap = {"switching": switching_controller, "landing": landing_controller}[control]
    x0 = rj.simulate(PARAMS, 1.54, revolutions=100, keep=1).final_state
    controller = wrap(diffrax.PIDController(rtol=1e-9, atol=1e-13), field, x0)
    steps = [
        (float(t0), float(t1), y0)
        for t0, t1, y0, accepted, _ in recorded_steps(field, controller, x0, 10 * np.pi)
        if accepted
    ]
    sliver = 1e-7 * max(t1 - t0 for t0, t1, _ in steps)
    # Seven evaluations a step over thousands of steps: compiled once, not dispatched op by op.
    compiled = jax.jit(lambda t, y: field(t, y))
    straddling, short = 0, 0
    for t0, t1, y0 in steps:
        sides = stage_gaps(compiled, DELTA, t0, t1, y0) > 0
        if not np.all(sides == sides[0]):
            if t1 - t0 <= sliver:
                short += 1
            else:
                straddling += 1
    if control == "switching":
        assert short >= 10  # the orbit enters and leaves contact every revolution
        assert straddling == 0
    else:
        assert straddling >= 10
