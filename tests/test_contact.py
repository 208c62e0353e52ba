import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj

DELTA = 9e-5
KC, MU = 8e8, 0.25


def _force(contact, ux, uy):
    return jnp.stack(contact.force(ux, uy, KC, MU, DELTA))


LAWS = [rj.HardContact(), rj.SmoothContact(width=0.05), rj.SmoothContact(width=0.001)]


def test_hard_law_is_eqs_8_9():
    # Closed form of Eqs. (8)-(9) at a point in contact.
    ux, uy = 0.7e-4, -0.8e-4
    r = np.hypot(ux, uy)
    expected = KC * (r - DELTA) / r * np.array([MU * uy - ux, -uy - MU * ux])
    np.testing.assert_allclose(_force(rj.HardContact(), ux, uy), expected, rtol=1e-14)
    # Normal part points to the centre, friction is the fixed negative tangential direction:
    # (Eqs. 6-7) F_x = F_T sin(theta) - F_N cos(theta), F_y = -F_T cos(theta) - F_N sin(theta).
    fn = KC * (r - DELTA)
    ft = MU * fn
    cos, sin = ux / r, uy / r
    np.testing.assert_allclose(
        _force(rj.HardContact(), ux, uy), [ft * sin - fn * cos, -ft * cos - fn * sin], rtol=1e-14
    )
    np.testing.assert_array_equal(_force(rj.HardContact(), 0.5e-4, 0.3e-4), [0.0, 0.0])


@pytest.mark.parametrize("contact", LAWS, ids=["hard", "smooth0.05", "smooth0.001"])
@pytest.mark.parametrize(
    "point", [(0.0, 0.0), (DELTA, 0.0), (0.0, -DELTA), (1.2 * DELTA, 0.3 * DELTA)]
)
def test_values_and_gradients_finite_everywhere(contact, point):
    ux, uy = map(jnp.asarray, point)
    jac = jax.jacfwd(lambda u: _force(contact, u[0], u[1]))(jnp.stack([ux, uy]))
    assert np.all(np.isfinite(_force(contact, ux, uy)))
    assert np.all(np.isfinite(jac))
    grad = jax.grad(lambda u: jnp.sum(_force(contact, u[0], u[1]) ** 2))(jnp.stack([ux, uy]))
    assert np.all(np.isfinite(grad))


def test_smooth_law_converges_to_hard_law():
    r = jnp.linspace(0.0, 1.5 * DELTA, 2001)
    hard = rj.HardContact().interference(r - DELTA, DELTA)
    errors = []
    for w in (0.1, 0.01, 0.001):
        smooth = rj.SmoothContact(width=w).interference(r - DELTA, DELTA)
        err = float(jnp.max(jnp.abs(smooth - hard)))
        bound = 3 * w * DELTA / 16  # attained at r = delta
        assert err <= bound * (1 + 1e-12)
        at_clearance = rj.SmoothContact(width=w).interference(jnp.asarray(0.0), DELTA)
        assert float(at_clearance) == pytest.approx(bound, rel=1e-12)
        errors.append(err)
    assert errors[0] > errors[1] > errors[2]
    # Outside the blending zone the two laws coincide exactly.
    w = 0.01
    far = jnp.abs(r - DELTA) >= w * DELTA * 1.0001
    smooth = rj.SmoothContact(width=w).interference(r - DELTA, DELTA)
    np.testing.assert_array_equal(np.asarray(smooth)[far], np.asarray(hard)[far])


def test_smooth_law_is_c2():
    w = 0.05
    law = rj.SmoothContact(width=w)
    f = lambda gap: law.interference(gap, DELTA)  # noqa: E731
    d1, d2 = jax.grad(f), jax.grad(jax.grad(f))
    h = w * DELTA
    eps = 1e-9 * h
    # Each derivative's natural scale: interference ~ h, slope ~ 1, curvature ~ 1/h.
    for edge in (-h, h):
        for df, scale in ((f, h), (d1, 1.0), (d2, 1.0 / h)):
            jump = float(df(edge + eps)) - float(df(edge - eps))
            assert abs(jump) < 1e-6 * scale
    # and the curvature inside the zone really is of order 1/h (the test can fail):
    assert float(d2(jnp.asarray(0.0))) == pytest.approx(1.5 / (2 * h), rel=1e-12)


def test_smooth_width_validated():
    for bad in (0.0, 1.0, -0.1, 2.0):
        with pytest.raises(ValueError, match="width"):
            rj.SmoothContact(width=bad)
