import dataclasses
import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rotorjax import presets


def _sym1(**kw):
    return presets.symmetric(1, c=4820.0, **kw)


def test_float64_enabled():
    assert jnp.zeros(1).dtype == jnp.float64
    assert _sym1().kc.dtype == jnp.float64


def test_derived_frequencies_match_table_a1_damping_ratios():
    # Table A1 quotes zeta beside c; Eqs. (12)-(13) define zeta = c / (2 m omega_bar).
    for i, zeta in ((3, 0.3), (4, 0.35), (5, 0.35), (6, 0.4)):
        assert float(presets.symmetric(i).zeta) == pytest.approx(zeta, abs=5e-4)
    # Table A2's asymmetric sets, with omega_bar the mean of omega_xx and omega_yy.
    for i, zeta in ((2, 0.4), (3, 0.35), (4, 0.35)):
        assert float(presets.asymmetric(i).zeta) == pytest.approx(zeta, abs=5e-4)
    assert float(presets.asymmetric(1, kxy=0.0).zeta) == pytest.approx(0.5, abs=5e-4)
    # The paper's c-to-zeta pairs of Figs. 3-6 and 10.
    for c, zeta in ((3943.6, 0.36), (4820.0, 0.44), (4381.8, 0.40), (4321.5, 0.3945)):
        assert float(presets.symmetric(1, c=c).zeta) == pytest.approx(zeta, abs=5e-4)
    p = presets.asymmetric(2)
    assert float(p.omega_bar) == pytest.approx(0.5 * (math.sqrt(1e5 / 5) + math.sqrt(1e6 / 5)))


def test_presets_kc_reading_and_required_keywords():
    assert float(_sym1().kc) == pytest.approx(400 * 2e6)
    assert float(presets.symmetric(6).kc) == pytest.approx(32.34**2 * 2e6)
    assert float(_sym1(literal_kc=True).kc) == pytest.approx(20 * 2e6)
    assert float(presets.asymmetric(1, kxy=0.5e6).kc) == pytest.approx(5e7)
    assert float(presets.asymmetric(2).kc) == pytest.approx(1e8)
    with pytest.raises(TypeError, match="c="):
        presets.symmetric(1)
    with pytest.raises(TypeError, match="kxy="):
        presets.asymmetric(1)
    with pytest.raises(ValueError, match="1..6"):
        presets.symmetric(7)
    assert float(presets.symmetric(1, zeta=0.44).c) == pytest.approx(4820.0, rel=1e-4)
    assert presets.by_name("asym3").m == 1.0
    with pytest.raises(TypeError, match="unknown"):
        presets.symmetric(3, kk=1.0)


def test_replace_and_pytree():
    p = _sym1()
    q = dataclasses.replace(p, kc=1e8)
    assert float(q.kc) == 1e8 and float(q.c) == 4820.0
    leaves = jax.tree_util.tree_leaves(p)
    assert len(leaves) == 10


@pytest.mark.parametrize(
    "name, value, needle",
    [
        ("m", 0.0, "m must be > 0"),
        ("delta", -1e-5, "delta must be > 0"),
        ("kxx", -1.0, "kxx must be >= 0"),
        ("kyy", -1.0, "kyy must be >= 0"),
        ("c", -1.0, "c must be >= 0"),
        ("e", -1e-6, "e must be >= 0"),
        ("kc", -1.0, "kc must be >= 0"),
        ("mu", -0.1, "mu must be >= 0"),
        ("g", math.nan, "g must be finite"),
        ("kxy", math.inf, "kxy must be finite"),
    ],
)
def test_bad_parameters_raise_naming_the_parameter(name, value, needle):
    with pytest.raises(ValueError, match=needle):
        dataclasses.replace(_sym1(), **{name: value})


def test_non_positive_definite_support_warns_but_is_allowed():
    with pytest.warns(UserWarning, match="not positive definite"):
        p = presets.asymmetric(1, kxy=2e6)  # kxy = 2 kyy, Fig. 16f
    assert float(p.kxy) == 2e6
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        presets.asymmetric(1, kxy=0.5e6)


def test_tracers_pass_unchecked():
    # Validation needs concrete values: a negative kc raises when given as a number, but
    # inside jit, grad and vmap the same negative kc is a tracer and must pass unchecked
    # (checking it would raise a concretisation error or the ValueError).
    p = _sym1()
    with pytest.raises(ValueError, match="kc must be >= 0"):
        dataclasses.replace(p, kc=-1e8)

    def f(kc):
        return 3.0 * dataclasses.replace(p, kc=kc).kc

    assert float(jax.jit(f)(jnp.asarray(-1e8))) == -3e8
    assert float(jax.grad(f)(jnp.asarray(-1e8))) == 3.0
    np.testing.assert_array_equal(jax.vmap(f)(jnp.array([-1e8, 4e8])), [-3e8, 1.2e9])


def test_static_deflection_solves_the_linear_support():
    p = presets.asymmetric(1, kxy=0.3e6)
    ux, uy = p.static_deflection
    K = np.array([[p.kxx, p.kxy], [p.kxy, p.kyy]], dtype=float)
    np.testing.assert_allclose(
        K @ np.array([ux, uy]), [0.0, -float(p.m * p.g)], rtol=1e-12, atol=1e-12 * float(p.m * p.g)
    )
