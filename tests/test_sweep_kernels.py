"""The fast kernels behind sweeps: the forcing's sin/cos, the unrolled Tsit5 step and the
switching controller's values computed once a step (`_once`)."""

import collections
import re

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax
from rotorjax import presets
from rotorjax._model._rigid import FORCING_RANGE, VectorField, sincos


def test_sincos_matches_libm_to_an_ulp():
    rng = np.random.default_rng(0)
    x = np.concatenate(
        [
            np.linspace(-20.0, 20.0, 40001),
            np.pi / 4 * np.arange(-64, 65),  # quadrant boundaries
            rng.uniform(-FORCING_RANGE, FORCING_RANGE, 40000),
        ]
    )
    s, c = jax.jit(sincos)(jnp.asarray(x))
    # Absolute error: both are in [-1, 1], and an ulp of 1 is 2.2e-16.
    assert np.max(np.abs(np.asarray(s) - np.sin(x))) <= 2.3e-16
    assert np.max(np.abs(np.asarray(c) - np.cos(x))) <= 2.3e-16
    # The derivative is the other function (k = round(2x/pi) is piecewise constant).
    ds = jax.vmap(jax.grad(lambda t: sincos(t)[0]))(jnp.asarray(x[:2000]))
    np.testing.assert_allclose(ds, np.cos(x[:2000]), rtol=0, atol=1e-15)


def _term(ratio=1.54):
    p = presets.symmetric(1, c=4820.0)
    return diffrax.ODETerm(VectorField(p, rotorjax.HardContact(), p.speed(ratio))), p


def test_once_returns_its_input_bit_for_bit():
    # `_once` only moves a fusion boundary: every float (signed zeros, infinities,
    # subnormals, NaN) and every boolean comes back unchanged, jitted, vmapped and inside
    # a `while_loop` body as in the controller.
    from rotorjax._integrate._controller import _once

    rng = np.random.default_rng(3)
    x = np.concatenate(
        [
            rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, 200),
            [0.0, -0.0, np.inf, -np.inf, 5e-324, -5e-324, np.nan, 1.0],
        ]
    )
    flags = rng.random(64) < 0.5

    def in_loop(v):
        return jax.lax.while_loop(lambda c: c[0] < 1, lambda c: (c[0] + 1, _once(c[1])), (0, v))[1]

    for f in (jax.jit(_once), jax.jit(jax.vmap(_once)), jax.jit(jax.vmap(in_loop))):
        got = np.asarray(f(jnp.asarray(x)))
        assert got.dtype == x.dtype
        number = ~np.isnan(x)
        assert np.array_equal(got.view(np.int64)[number], x.view(np.int64)[number])
        assert np.all(np.isnan(got[~number]))
        assert np.array_equal(np.asarray(f(jnp.asarray(flags))), flags)


@pytest.mark.parametrize("first_step", [True, False])
def test_unrolled_step_is_diffrax_tsit5(first_step):
    term, p = _term()
    rng = np.random.default_rng(1)
    y0 = jnp.asarray(rng.normal(size=4) * 1e-4)  # |u| ~ delta: in and out of contact
    t0, t1 = 3.0, 3.0 + 0.02
    f0 = term.vf(t0, y0, None)
    state = (jnp.array(first_step), jnp.zeros(4) if first_step else f0)
    ours = rotorjax.UnrolledTsit5().step(term, t0, t1, y0, None, state, False)
    ref = diffrax.Tsit5().step(term, t0, t1, y0, None, (jnp.array(first_step), state[1]), False)
    scale = 1e-4
    np.testing.assert_allclose(ours[0], ref[0], rtol=0, atol=1e-15 * scale)  # y1
    np.testing.assert_allclose(ours[1], ref[1], rtol=0, atol=1e-15 * scale)  # error
    np.testing.assert_allclose(ours[2]["k"], ref[2]["k"], rtol=0, atol=1e-15 * scale)
    np.testing.assert_allclose(ours[3][1], ref[3][1], rtol=1e-14)  # FSAL stage
    interp = rotorjax.UnrolledTsit5.interpolation_cls(t0=t0, t1=t1, **ours[2])
    np.testing.assert_allclose(interp.evaluate(t1), ours[0], rtol=0, atol=1e-15 * scale)


@pytest.mark.slow
def test_unrolled_solve_and_forward_derivative_match_tsit5():
    p = presets.symmetric(1, c=4820.0)

    def poincare(mu, solver):
        q = rotorjax.RotorParams(
            **{
                **{
                    f: getattr(p, f)
                    for f in ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "kc", "g")
                },
                "mu": mu,
            }
        )
        r = rotorjax.simulate(
            q,
            1.54,
            revolutions=4,
            keep=2,
            samples_per_revolution=1,
            solver=solver,
            contact=rotorjax.SmoothContact(0.05),
            rtol=1e-11,
            atol=1e-16,
            adjoint=diffrax.ForwardMode(),
        )
        return r.poincare[:, 0::2] / q.delta

    ours = poincare(0.25, rotorjax.UnrolledTsit5())
    ref = poincare(0.25, diffrax.Tsit5())
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-8)
    d_ours = jax.jacfwd(poincare)(0.25, rotorjax.UnrolledTsit5())
    d_ref = jax.jacfwd(poincare)(0.25, diffrax.Tsit5())
    np.testing.assert_allclose(d_ours, d_ref, rtol=1e-5, atol=1e-8)


def test_landing_controller_saves_steps_at_the_plain_controllers_accuracy():
    """The sweeps' step control at the kink (`LandingController`) against the plain PID
    controller on the rubbing P2 orbit of Fig. 4 (PS1, c = 4820, n = 1.54 omega_n), 30
    revolutions from the static deflection: fewer steps, and an end state as close to
    the rtol 1e-13 solution (its accepted steps pass the same error test)."""
    from rotorjax._integrate._controller import landing_controller

    term, p = _term()
    y0 = jnp.asarray(rotorjax.static_state(p))
    t1 = 2 * np.pi * 30

    def solve(controller):
        sol = diffrax.diffeqsolve(
            term,
            rotorjax.UnrolledTsit5(),
            0.0,
            t1,
            None,
            y0,
            stepsize_controller=controller,
            max_steps=200_000,
        )
        return np.asarray(sol.ys[-1]), int(sol.stats["num_steps"])

    exact, _ = solve(diffrax.PIDController(rtol=1e-13, atol=1e-17))
    pid = diffrax.PIDController(rtol=1e-9, atol=1e-13)
    plain, plain_steps = solve(pid)
    landing, landing_steps = solve(landing_controller(pid, term.vector_field, y0))
    plain_error = np.abs(plain - exact).max() / float(p.delta)
    landing_error = np.abs(landing - exact).max() / float(p.delta)
    # Measured: 6449 against 4339 steps, errors 1.3e-7 and 1.6e-8 delta.
    assert landing_steps < 0.8 * plain_steps
    assert landing_error < 2 * plain_error


FE_M = np.diag([10.0, 10.0, 0.1, 0.1])
FE_K = np.diag([1e6, 1e6, 1e4, 1e4])


def _fe_rotor():
    return rotorjax.FERotor(
        FE_M, FE_K, 1e-4 * FE_K, rub_node=0, delta=1e-4, kc=1e7, mu=0.1, imbalance={0: (1e-3, 0.0)}
    )


def test_max_contact_radius_is_the_largest_radius_of_solve_windows_samples():
    # The sweep's max_radius saves only the radius of each sample; the same solve saving
    # whole states (solve_window) and reducing them after must give the same number, and
    # both NaN for a start beyond the divergence bound.
    from rotorjax._integrate._settings import integration
    from rotorjax._integrate._solve import (
        Window,
        max_contact_radius,
        member_settings,
        solve_window,
    )

    from rotorjax._model._rigid import as_model

    p = presets.symmetric(1, c=4820.0)
    fe = _fe_rotor()
    offset = jnp.zeros(4).at[0].set(5e-5)
    cases = [
        (p, float(p.speed(1.54)), jnp.asarray(rotorjax.static_state(p)) + offset),
        (fe, 400.0, fe.initial_state().at[0].add(2e-4)),
    ]
    for params, speed, x0 in cases:
        model = as_model(params)
        settings = member_settings(
            integration("test", solver=rotorjax.UnrolledTsit5(), model=model, traced=False)
        )
        for start in (x0, 1e3 * x0):
            radius = float(max_contact_radius(model, speed, start, settings, 64))
            r = solve_window(model, speed, start, settings, Window(1, 1, 64))
            states = r.waveform if r.states is None else r.states
            w = model.contact_output(states)
            expected = float(jnp.max(jnp.hypot(w[:, 0], w[:, 2])))
            if start is x0:
                assert expected > float(model.clearance)  # in contact: the law is exercised
                np.testing.assert_allclose(radius, expected, rtol=1e-14)
            else:  # beyond the divergence bound: both fail
                assert np.isnan(expected) and np.isnan(radius)


def _loop_body_kernels(hlo: str) -> list[collections.Counter]:
    """The kernels of each while loop's body in compiled HLO text: its instructions other
    than parameters, tuples, constants and bitcasts, counted by opcode."""
    bodies = set(re.findall(r"while\(.*?body=%?([\w.\-]+)", hlo))
    free = {"parameter", "get-tuple-element", "tuple", "constant", "bitcast"}
    out = []
    for name in bodies:
        block = re.search(r"\n%?" + re.escape(name) + r" .*?\{\n(.*?)\n\}", hlo, re.S).group(1)
        ops = re.findall(r"= \S+ ([a-z\-]+)\(", block)
        out.append(collections.Counter(op for op in ops if op not in free))
    return out


@pytest.mark.parametrize("model", ["fe", "two_dof"])
def test_a_sweep_members_step_is_one_branch_free_kernel_sequence(model):
    # A vmapped sweep member's step costs about its kernel count. Before the FSAL stage
    # moved to UnrolledTsit5.init, LandingController carried g and the FE switching
    # function read the field's product, this loop body held 46 kernels and a conditional
    # (FE) and 30 and a conditional (two-DOF); counted on this jax/XLA, a rise is a
    # regression to look at.
    from rotorjax._integrate._diffeqsolve import Span, integrate
    from rotorjax._integrate._settings import integration
    from rotorjax._integrate._solve import member_settings
    from rotorjax._model._rigid import as_model

    params = _fe_rotor() if model == "fe" else presets.symmetric(1, c=4820.0)
    m = as_model(params)
    settings = member_settings(
        integration("test", solver=rotorjax.UnrolledTsit5(), model=m, traced=False)
    )
    x0 = m.initial_state()

    def member(m, n):
        sol, code = integrate(m, settings, n, x0, Span(0.0, 2 * np.pi, 1))
        return sol.ys[-1], code

    speeds = jnp.linspace(300.0, 400.0, 8)
    hlo = jax.jit(jax.vmap(member, in_axes=(None, 0))).lower(m, speeds).compile().as_text()
    step = max(_loop_body_kernels(hlo), key=lambda c: sum(c.values()))
    assert step["conditional"] == 0
    assert sum(step.values()) <= {"fe": 44, "two_dof": 30}[model], step
