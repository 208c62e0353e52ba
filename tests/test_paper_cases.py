"""The paper's section-3 cases, and an independent integration of the same equations."""

import numpy as np
import pytest
from _oracle import least_period, scipy_poincare_dimensional

import rotorjax as rj
from rotorjax import presets

TOL = 1e-4  # relative to delta: ~100x the integration floor (~1e-6 delta), far below real gaps


def _least_period(poincare, delta):
    return least_period(poincare, delta, TOL)


@pytest.mark.parametrize(
    "c, period",
    [(3943.6, 1), (4820.0, 2), (4381.8, 3), (4321.5, 12), (4309.5, None)],
    ids=["fig3-P1", "fig4-P2", "fig5-P3", "fig6-P12", "fig10-aperiodic"],
)
def test_ps1_damping_sequence_figs_3_to_6_and_10(c, period):
    # Paper: PS1, n = 1.54 omega_n, 1500 revolutions for low damping, static deflection start.
    p = presets.symmetric(1, c=c)
    r = rj.simulate(p, 1.54, revolutions=1500, keep=48, samples_per_revolution=1).check()
    assert _least_period(r.poincare, float(p.delta)) == period
    if period is None:  # aperiodic: the return points really are spread, not nearly periodic
        pts = np.asarray(r.poincare)[:, 0::2] / float(p.delta)
        gaps = [np.max(np.abs(pts[k:] - pts[:-k])) for k in range(1, 25)]
        assert min(gaps) > 100 * TOL


def test_literal_reading_of_table_a1_kc_does_not_reproduce_fig4():
    # kc = 20 k (the row read as kc/k) gives period 1 where Fig. 4 shows period 2.
    p = presets.symmetric(1, c=4820.0, literal_kc=True)
    r = rj.simulate(p, 1.54, revolutions=500, keep=24, samples_per_revolution=1).check()
    assert _least_period(r.poincare, float(p.delta)) == 1


@pytest.mark.parametrize("kxy_over_kyy, period", [(0.0, 1), (0.25, 1), (0.5, 5)])
def test_asymmetric_set_1_fig16_as_printed(kxy_over_kyy, period):
    # Fig. 16(a)-(c): n = 2 omega_bar, kc = 100 kxx from Table A2.
    p = presets.asymmetric(1, kxy=kxy_over_kyy * 1e6)
    r = rj.simulate(p, 2.0, revolutions=1000, keep=30, samples_per_revolution=1).check()
    assert _least_period(r.poincare, float(p.delta)) == period
    assert float(np.max(np.hypot(r.waveform[:, 0], r.waveform[:, 2]))) > float(p.delta)


@pytest.mark.parametrize("rtol, atol, agree", [(1e-11, 1e-16, 1e-7), (1e-9, 1e-13, 1e-5)])
def test_fig4_case_matches_independent_scipy_integration(rtol, atol, agree):
    # At the paper's tolerances (rtol 1e-9) different integrators agree to a few 1e-6 delta
    # (measured: 3.2e-6 in the transient); solved tightly, to better than 1e-7 delta.
    p = presets.symmetric(1, c=4820.0)
    n = float(p.omega_bar) * 1.54
    revolutions = 40
    reference = scipy_poincare_dimensional(p, n, revolutions)
    r = rj.simulate(
        p,
        1.54,
        revolutions=revolutions,
        keep=revolutions,
        samples_per_revolution=1,
        rtol=rtol,
        atol=atol,
    ).check()
    ours = np.asarray(r.poincare)  # states at 2 pi k, k = 0..39
    delta = float(p.delta)
    np.testing.assert_allclose(ours[:, 0::2] / delta, reference[:-1, 0::2] / delta, atol=agree)
    # SciPy's velocities are d/dt; rotorjax's are d/dtau = (1/n) d/dt.
    np.testing.assert_allclose(ours[:, 1::2] / delta, reference[:-1, 1::2] / n / delta, atol=agree)
    np.testing.assert_allclose(
        np.asarray(r.final_state)[0::2] / delta, reference[-1, 0::2] / delta, atol=agree
    )
