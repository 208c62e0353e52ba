"""The family of contact laws (issue 12): closed forms, smoothed -> hard convergence, the
Hunt-Crossley energy balance, the two friction laws, derivatives through smoothed laws."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets

DELTA = 9e-5
KC, MU = 8e8, 0.25
N = 562.0  # PS1 at n = 1.54 omega_bar (rad/s)
KC_HERTZ = KC * (0.1 * DELTA) ** -0.5  # the same force at 0.1 delta penetration

HARD_LAWS = {
    "linear": (rj.HardContact(), KC),
    "linear-damped": (rj.HardContact(alpha=0.5), KC),
    "hertz": (rj.HertzContact(), KC_HERTZ),
    "hertz-damped": (rj.HertzContact(alpha=0.5), KC_HERTZ),
    "linear-slip": (rj.HardContact(friction=rj.SlipFriction(radius=1e-5)), KC),
    "hertz-damped-slip": (rj.HertzContact(alpha=0.5, friction=rj.SlipFriction(1e-5)), KC_HERTZ),
}


def _force(law, kc, state, mu=MU):
    ux, uy, vx, vy = state
    return jnp.stack(law.force(ux, uy, kc, mu, DELTA, vx=vx, vy=vy, speed=N))


def _closed_form(exponent, alpha, radius, kc, state):
    """Eqs. (3)-(9) generalised, written out independently of the library."""
    ux, uy, vx, vy = state
    r = np.hypot(ux, uy)
    g = max(r - DELTA, 0.0)
    rate = (ux * vx + uy * vy) / r
    fn = kc * g**exponent * (max(0.0, 1 + 1.5 * alpha * rate) if alpha is not None else 1.0)
    sigma = 1.0 if radius is None else np.sign(radius * N + (ux * vy - uy * vx) / r)
    n_hat = np.array([ux, uy]) / r
    t_hat = np.array([-uy, ux]) / r
    return -fn * n_hat - MU * fn * sigma * t_hat


STATES = [
    (0.7e-4, -0.8e-4, 0.03, 0.02),  # in contact, penetrating
    (1.05e-4, 0.1e-4, -0.04, 0.01),  # in contact, separating
    (0.5e-4, 0.3e-4, 0.05, 0.05),  # no contact
    (0.0, -1.1e-4, 0.05, 0.0),  # in contact, whirling forward (tangential +0.05 m/s)
    (0.0, -1.1e-4, -0.05, 0.0),  # in contact, whirling backward: slips backward if R n small
]


@pytest.mark.parametrize("name", HARD_LAWS)
@pytest.mark.parametrize("state", STATES)
def test_force_is_the_closed_form(name, state):
    law, kc = HARD_LAWS[name]
    exponent = getattr(law, "exponent", 1.0)
    radius = getattr(law.friction, "radius", None)
    expected = _closed_form(exponent, law.alpha, radius, kc, state)
    got = np.asarray(_force(law, kc, state))
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-12 * kc * DELTA**exponent)


def test_damped_force_is_never_adhesive_and_slip_reverses_friction():
    # Fast separation: 1 + 1.5 alpha dg/dt < 0, the damped force is clipped to zero.
    law = rj.HardContact(alpha=50.0)
    fx, fy = law.force(1.1e-4, 0.0, KC, MU, DELTA, vx=-0.05, vy=0.0, speed=N)
    assert float(fx) == 0.0 and float(fy) == 0.0
    # Backward slip (R n = 5.6e-3 m/s against a backward whirl of 0.05 m/s at the contact):
    # the tangential force changes sign, the normal one does not.
    state = STATES[4]
    assert rj.SlipFriction(1e-5).surface_velocity(*state, 1.1e-4, N) < 0
    paper = np.asarray(_force(rj.HardContact(), KC, state))
    slip = np.asarray(_force(HARD_LAWS["linear-slip"][0], KC, state))
    assert slip[1] == pytest.approx(paper[1], rel=1e-14)  # normal (y) part
    assert slip[0] == pytest.approx(-paper[0], rel=1e-14)  # tangential (x) part reversed
    # Without velocities (a static balance) every law is the undamped, forward-slipping one.
    for law, kc in HARD_LAWS.values():
        static = jnp.stack(law.force(0.7e-4, -0.8e-4, kc, MU, DELTA))
        expected = _closed_form(
            getattr(law, "exponent", 1.0), None, None, kc, (0.7e-4, -0.8e-4, 0, 0)
        )
        np.testing.assert_allclose(static, expected, rtol=1e-13)


@pytest.mark.parametrize("name", HARD_LAWS)
def test_smoothed_law_converges_to_hard_law(name):
    law, kc = HARD_LAWS[name]
    rng = np.random.default_rng(0)
    angle = rng.uniform(0, 2 * np.pi, 400)
    r = DELTA * rng.uniform(0.9, 1.3, 400)
    r[:50] = DELTA  # where the penetration blend's error peaks
    states = np.stack([r * np.cos(angle), r * np.sin(angle), *rng.normal(0, 0.03, (2, 400))])
    hard = jax.vmap(lambda s: _force(law, kc, s))(jnp.asarray(states.T))
    scale = kc * DELTA ** getattr(law, "exponent", 1.0)
    errors = []
    for w in (1e-2, 1e-3, 1e-4, 1e-5):
        smooth = rj.SmoothContact(width=w, law=law)
        diff = (
            jax.vmap(lambda s, smooth=smooth: _force(smooth, kc, s))(jnp.asarray(states.T)) - hard
        )
        errors.append(float(jnp.max(jnp.abs(diff))) / scale)
    # The penetration blend's error is O(w) (3 w delta / 16 at contact); the sign and clip
    # blends agree exactly once their zones hold no sample.
    assert errors[0] > errors[1] > errors[2] > errors[3]
    assert errors[3] < 1e-4, errors


@pytest.mark.parametrize("exponent", [1.0, 1.5])
def test_damped_impact_loses_the_hunt_crossley_energy(exponent):
    """One normal impact of a free mass on the damped law: the kinetic energy lost,
    m (v_in^2 - v_out^2) / 2, against Hunt-Crossley's alpha m v_in^3 (e = 1 - alpha v),
    correct to first order in alpha v for every exponent."""
    m, v = 15.0, 0.05
    kc = KC if exponent == 1.0 else KC_HERTZ

    def relative_error(alpha_v):
        law = rj.HertzContact(exponent=exponent, alpha=alpha_v / v)

        def field(t, y, args):
            fx, _ = law.force(
                y[0], jnp.zeros(()), kc, 0.0, DELTA, vx=y[1], vy=jnp.zeros(()), speed=N
            )
            return jnp.stack([y[1], fx / m])

        contact_time = 4 * np.pi * np.sqrt(m / KC)
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(field),
            diffrax.Tsit5(),
            0.0,
            contact_time,
            1e-7,
            jnp.array([DELTA, v]),
            stepsize_controller=diffrax.PIDController(rtol=1e-12, atol=1e-16),
            max_steps=100000,
        )
        x_out, v_out = (float(u) for u in sol.ys[-1])
        assert x_out < DELTA and v_out < 0  # the impact is over
        lost = 0.5 * m * (v**2 - v_out**2)
        return lost / (alpha_v / v * m * v**3) - 1.0

    small, large = relative_error(0.005), relative_error(0.01)
    # The relation's error is O(alpha v): measured -1.49 alpha v for both exponents
    # (-0.00745, -0.0148), bounded here by 2 alpha v, and it halves with alpha v.
    assert abs(small) < 2 * 0.005 and abs(large) < 2 * 0.01, (small, large)
    assert 1.6 < large / small < 2.4, (small, large)


@pytest.mark.slow
def test_friction_laws_coincide_where_surface_speed_dominates():
    """PS1 period 2 (Fig. 4) whirls forward: the whirl's tangential velocity at the contact
    point is positive, so v_s = R n + (u_x u_y' - u_y u_x')/r > 0 for any journal radius and
    SlipFriction is the paper's Coulomb law to round-off, even for R = 1 micron. That the
    velocities reach the law at all is shown by a damped law, which changes the orbit."""
    params = presets.symmetric(1, c=4820.0)
    kwargs = dict(revolutions=30, keep=10, samples_per_revolution=32)
    paper = rj.simulate(params, 1.54, contact=rj.HardContact(), **kwargs)
    slip = rj.simulate(
        params, 1.54, contact=rj.HardContact(friction=rj.SlipFriction(1e-6)), **kwargs
    )
    damped = rj.simulate(params, 1.54, contact=rj.HardContact(alpha=0.5), **kwargs)
    for resp in (paper, slip, damped):
        resp.check()
    w = np.asarray(paper.waveform)
    r = np.hypot(w[:, 0], w[:, 2])
    touching = r > DELTA
    assert touching.any()  # it rubs
    tangential = paper.speed * (w[:, 0] * w[:, 3] - w[:, 2] * w[:, 1]) / r  # m/s
    assert np.min(tangential[touching]) > 0  # forward whirl during every contact
    np.testing.assert_allclose(slip.waveform, paper.waveform, rtol=0, atol=1e-12 * DELTA)
    assert float(jnp.max(jnp.abs(damped.ux - paper.ux))) > 1e-3 * DELTA


SMOOTH_WIDTH = 0.05
# Points inside each blending zone: penetration, the damping clip, the friction sign.
GRADIENT_STATES = [
    (0.6e-4, 0.7e-4, 0.02, -0.01),  # generic contact
    (DELTA * 1.01, 0.0, 0.01, 0.02),  # penetration blend (|gap| < 0.05 delta)
    (DELTA * 1.1, 0.0, -1.0 / 75, 0.001),  # clip blend at alpha = 50: 1 + 1.5 alpha rate ~ 0
    (0.0, -1.1e-4, -5.62e-3, 0.0),  # sign blend: v_s ~ 0 for R = 1e-5 m
]
GRADIENT_LAWS = {
    "linear": rj.HardContact(),
    "hertz": rj.HertzContact(exponent=1.5),
    "linear-damped": rj.HardContact(alpha=50.0),
    "hertz-damped-slip": rj.HertzContact(alpha=50.0, friction=rj.SlipFriction(1e-5)),
}


@pytest.mark.parametrize("name", GRADIENT_LAWS)
@pytest.mark.parametrize("state", GRADIENT_STATES)
def test_gradients_through_smoothed_laws(name, state):
    """Forward and reverse derivatives of every smoothed law's force with respect to the
    state, kc, mu and the law's own parameters, against central differences."""
    law = rj.SmoothContact(width=SMOOTH_WIDTH, law=GRADIENT_LAWS[name])
    kc = KC_HERTZ if "hertz" in name else KC
    names = list(rj._model._contact.law_parameters(law))
    base = rj._model._contact.law_parameters(law)
    scales = np.array([DELTA, DELTA, 0.01, 0.01, kc, MU] + [float(base[k]) for k in names])
    x0 = np.array([*state, kc, MU] + [float(base[k]) for k in names])

    def f(z):  # z: the inputs relative to their scales
        x = z * scales
        contact = rj._model._contact.replace_law_parameters(law, dict(zip(names, x[6:])))
        return _force(contact, x[4], x[:4], mu=x[5]) / (
            kc * DELTA ** getattr(law.law, "exponent", 1.0)
        )

    z0 = jnp.asarray(x0 / scales)
    forward = np.asarray(jax.jacfwd(f)(z0))
    reverse = np.asarray(jax.jacrev(f)(z0))
    h = 1e-6
    central = np.stack(
        [(f(z0.at[i].add(h)) - f(z0.at[i].add(-h))) / (2 * h) for i in range(z0.size)], axis=1
    )
    # Central differences at h = 1e-6 of quantities O(1): truncation ~ h^2 f''' with
    # f''' up to 1/w^2 in a blend zone (4e2), round-off ~ 1e-16 / h.
    np.testing.assert_allclose(forward, central, rtol=0, atol=2e-6)
    np.testing.assert_allclose(reverse, forward, rtol=1e-12, atol=1e-14)
    assert np.all(np.isfinite(forward))


def test_switching_declarations():
    """A hard law with a slope jump at contact (linear, damped or not, either friction)
    declares the gap; the Hertzian law's Jacobian is continuous there (none); smoothed
    laws are C^2 (none)."""
    gap = 5e-5 - DELTA
    for law in (rj.HardContact(), rj.HardContact(alpha=0.5), HARD_LAWS["linear-slip"][0]):
        assert float(law.switching(3e-5, 4e-5, DELTA)) == pytest.approx(gap, rel=1e-15)
    for law in (
        rj.HertzContact(),
        rj.HertzContact(alpha=0.5),
        rj.SmoothContact(0.01, rj.HardContact()),
    ):
        assert law.switching(3e-5, 4e-5, DELTA) is None
    # The Hertzian force's Jacobian is continuous at r = delta: its slope there is 0.
    law = rj.HertzContact()
    slope = jax.jacfwd(lambda u: jnp.stack(law.force(u, 0.0, KC_HERTZ, MU, DELTA)))
    assert np.all(np.abs(np.asarray(slope(jnp.asarray(DELTA * (1 + 1e-12))))) < 1e-3 * KC)


def test_matched_hertz_has_the_linear_laws_force_at_the_penetration():
    """At g0 the two laws' forces (each from its own `force`) agree; at 2 g0 their ratio
    is the power law's 2^(e - 1)."""
    params = presets.symmetric(1, c=4820.0)
    kc, delta = float(params.kc), float(params.delta)
    g0 = 0.1 * delta
    r = delta + np.array([g0, 2 * g0])
    for exponent in (1.0, 1.5, 2.2):
        law, kc_hertz = rj.matched_hertz(kc, g0, exponent)
        assert isinstance(law, rj.HertzContact) and law.exponent == exponent
        linear, _ = rj.HardContact().force(r, 0 * r, kc, 0.0, delta)
        hertz, _ = law.force(r, 0 * r, kc_hertz, 0.0, delta)
        np.testing.assert_allclose(hertz[0], linear[0], rtol=1e-12)
        np.testing.assert_allclose(hertz[1] / linear[1], 2.0 ** (exponent - 1.0), rtol=1e-12)
    law, _ = rj.matched_hertz(kc, g0, alpha=0.3, friction=rj.SlipFriction(0.01))
    assert law.alpha == 0.3 and law.friction == rj.SlipFriction(0.01)


@pytest.mark.parametrize(
    "args, match",
    [
        ((1e6, 0.0), "penetration must be finite and > 0, got 0.0"),
        ((1e6, -1e-6), "penetration must be finite and > 0"),
        ((float("nan"), 1e-6), "kc must be finite and > 0, got nan"),
        ((1e6, 1e-6, 0.5), "HertzContact: exponent must be >= 1, got 0.5"),
    ],
)
def test_matched_hertz_refuses_what_has_no_match(args, match):
    with pytest.raises(ValueError, match=match):
        rj.matched_hertz(*args)
