"""Period detection, classification and the gravity threshold, against the paper's figures
(Figs. 3-6, 10, 14) and synthetic sequences of known period."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax
from rotorjax import presets
from rotorjax._analysis._classify import verdict, verdict_codes

# PS1 at n = 1.54 omega_n: the paper's Figs. 3, 4, 5, 6 and 10.
PAPER_CASES = {3943.6: 1, 4820.0: 2, 4381.8: 3, 4321.5: 12, 4309.5: 0}
KEEP = 48  # a multiple of 2, 3 and 12, and >= 2 * 12


@pytest.fixture(scope="module")
def paper_responses():
    """The five PS1 cases, 1500 revolutions as the paper uses at low damping (the P12 orbit
    converges slowly), stacked into one batched Response (simulate compiles once: the
    parameter values are traced)."""
    responses = [
        rotorjax.simulate(
            presets.symmetric(1, c=c), 1.54, revolutions=1500, keep=KEEP, samples_per_revolution=8
        ).check()
        for c in PAPER_CASES
    ]
    return jax.tree.map(lambda *x: jnp.stack(x), *responses)


def _member(responses, i):
    return jax.tree.map(lambda x: x[i] if eqx.is_array(x) else x, responses)


@pytest.mark.slow
def test_period_of_paper_cases(paper_responses):
    least = rotorjax.poincare_period(paper_responses.poincare, paper_responses.params.delta)
    assert list(least) == list(PAPER_CASES.values())
    # One member at a time gives the same, as a plain int.
    assert rotorjax.poincare_period(_member(paper_responses, 2).poincare, 9e-5) == 3


@pytest.mark.slow
def test_spectrum_lines_of_paper_cases(paper_responses):
    """Section 3.1.1: a period-k response has its lines at multiples of 1/k."""
    s = rotorjax.spectrum(paper_responses)
    order = np.asarray(s.order)
    amplitude = np.asarray(s.ux) + np.asarray(s.uy)  # (case, bins)

    def at(case, nu):
        return amplitude[case, np.argmin(np.abs(order - nu))]

    for case, k in enumerate(PAPER_CASES.values()):
        if k == 0:
            continue
        synchronous = at(case, 1.0)
        lines = [at(case, j / k) for j in range(1, 2 * k + 1)]
        # Sub-harmonics of another period k, away from this response's lines (and their
        # Hann main lobe, +-1 bin = 1/48 order).
        others = [
            at(case, nu)
            for nu in (1 / 5, 2 / 5, 3 / 5, 4 / 5)
            if min(abs(nu - j / k) for j in range(0, 2 * k + 1)) > 1.5 / KEEP
        ]
        # Every line is there, and stands at least two decades above the floor between
        # lines (for P12 that floor is its transient, still decaying after 1500 revolutions).
        assert min(lines) > 1e-4 * synchronous, (k, lines)
        assert max(others) < 1e-2 * min(lines), (k, others, lines)


@pytest.mark.slow
def test_classify_paper_cases(paper_responses):
    assert rotorjax.classify(_member(paper_responses, 0)) == "P1"
    assert rotorjax.classify(_member(paper_responses, 3)) == "P12"
    assert rotorjax.classify(_member(paper_responses, 4), exponent_revolutions=300) == "chaotic"


def test_poincare_period_synthetic():
    rng = np.random.default_rng(0)
    delta = 1e-4
    for k in (1, 2, 5, 12):
        cycle = rng.uniform(-1, 1, (k, 4)) * delta
        points = np.tile(cycle, (60 // k + 1, 1))[:60]
        noise = 1e-6 * delta * rng.standard_normal(points.shape)
        assert rotorjax.poincare_period(points + noise, delta) == k
        assert rotorjax.poincare_period((points + noise)[:, ::2], delta) == k
    # A quasiperiodic sequence (irrational rotation on a circle) never repeats.
    angle = 2 * np.pi * (np.sqrt(5) - 1) / 2 * np.arange(60)
    circle = 0.3 * delta * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    assert rotorjax.poincare_period(circle, delta) == 0
    # NaN (a failed solve) is never periodic.
    assert rotorjax.poincare_period(np.full((10, 4), np.nan), delta) == 0


def test_poincare_period_rejects_bad_input():
    points = np.zeros((10, 4))
    with pytest.raises(ValueError, match="max_period"):
        rotorjax.poincare_period(points, 1e-4, max_period=6)
    with pytest.raises(ValueError, match="period_tol"):
        rotorjax.poincare_period(points, 1e-4, period_tol=0.0)
    with pytest.raises(ValueError, match="delta"):
        rotorjax.poincare_period(points, -1.0)
    with pytest.raises(ValueError, match="shape"):
        rotorjax.poincare_period(np.zeros((10, 3)), 1e-4)


def test_verdict_logic():
    assert verdict(3, None) == "P3"
    assert verdict(0, 0.15) == "chaotic"
    assert verdict(0, -0.005) == "quasiperiodic"
    assert verdict(0, -0.5) == "unresolved"
    # The interval is the exponent +- (0.01 + 3 * uncertainty): -0.03 +- 0.04 holds 0,
    # -0.03 +- 0.01 does not (contracting); +0.05 +- 0.04 is positive (chaotic); +0.05 +-
    # 0.055 holds 0 but is wider than the 0.05 resolution (undecided).
    assert verdict(0, -0.03, 0.01) == "quasiperiodic"
    assert verdict(0, -0.03, 0.0) == "unresolved"
    assert verdict(0, 0.05, 0.01) == "chaotic"
    assert verdict(0, 0.05, 0.015) == "unresolved"
    with pytest.raises(ValueError):
        verdict(0, None)
    codes = verdict_codes(
        [1, 1, 0, 0, 2],
        [-1.0, -1.0, 0.2, np.nan, -0.1],
        0.0,
        success=[True, True, True, True, False],
        contact=[True, False, True, True, True],
    )
    assert codes.tolist() == ["P1", "no contact", "chaotic", "failed", "failed"]


def test_classify_reports_a_failed_solve():
    """A failed simulation is classified "failed" (as a failed sweep member is), with a
    warning giving its reason; not raised, and not a verdict drawn from NaN points."""
    response = rotorjax.simulate(
        presets.symmetric(1, c=4820.0),
        1.54,
        revolutions=4,
        keep=2,
        samples_per_revolution=1,
        max_steps=5,
    )
    assert not bool(response.success)
    with pytest.warns(RuntimeWarning, match="max_steps"):
        assert rotorjax.classify(response) == "failed"


def test_classify_rejects_wrong_input():
    with pytest.raises(TypeError, match="Response or RotorParams"):
        rotorjax.classify(np.zeros(4))


def test_gravity_threshold_paper_section_3_2():
    """Fig. 14 / Section 3.2: for e = 0.8e-4 m and PS2 gravity is an order of magnitude
    below imbalance from about n / omega_n = 3."""
    params = presets.symmetric(2, c=4685.2, e=0.8e-4)
    threshold = float(rotorjax.gravity_threshold(params, ratio=0.1))
    assert 2.9 < threshold < 3.1
    # At the threshold the gravity term of Eq. (13) is exactly ratio * e, below it larger.
    assert float(rotorjax.gravity_forcing(params, threshold)) == pytest.approx(0.1 * 0.8e-4)
    assert float(rotorjax.gravity_forcing(params, 0.99 * threshold)) > 0.1 * 0.8e-4
    # g / n^2 against the dimensional gravity m g over m n^2 at n = 2 omega_n.
    n = 2 * float(params.omega_bar)
    assert float(rotorjax.gravity_forcing(params, 2.0)) == pytest.approx(9.81 / n**2)
    assert float(rotorjax.gravity_threshold(presets.symmetric(2, c=4685.2, g=0.0))) == 0.0
    with pytest.raises(ValueError, match="ratio"):
        rotorjax.gravity_threshold(params, ratio=0.0)
    with pytest.raises(ValueError, match="params.e"):
        rotorjax.gravity_threshold(presets.symmetric(2, c=4685.2, e=0.0))
