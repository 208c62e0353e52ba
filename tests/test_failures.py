"""Issue 15: no wrong number without a flag.

Divergence beyond the documented bound, traced invalid inputs, store writes and the input
checks of item 6, each reproduced through the public API."""

import dataclasses as dc
import os
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import _store, _sweep

P = rj.presets.symmetric(1, c=4820.0)
D = float(P.delta)
BOUND = "max(100 delta, 10 |static deflection|)"


def _quiet(f, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return f(*args, **kwargs)


# ---------------------------------------------------------------- divergence (item 1)


def _assert_diverged(response):
    assert not bool(response.success)
    assert int(response.result) == 4
    assert BOUND in response.reason
    assert np.all(np.isnan(np.asarray(response.poincare)))


def test_bound_value():
    # Independent of the code: 100 clearances dominates PS1's static sag m g / k.
    sag = float(P.m * P.g / P.kyy)
    assert 10 * sag < 100 * D
    assert float(rj._solve.divergence_bound(P)) == pytest.approx(100 * D, rel=1e-15)
    # A soft support: the static term dominates.
    soft = dc.replace(P, kxx=P.kxx * 1e-3, kyy=P.kyy * 1e-3)
    assert float(rj._solve.divergence_bound(soft)) == pytest.approx(10 * sag * 1e3, rel=1e-12)


def test_divergent_start_two_clearances_fails():
    # Issue: success=True with |poincare| ~ 1e67 delta.
    r = _quiet(rj.simulate, P, 1.54, revolutions=20, keep=4, x0=[2 * D, 0, 0, 0])
    _assert_diverged(r)
    assert "0.009 m" in r.reason  # the bound's value, 100 delta


def test_loose_rtol_divergence_fails():
    # rtol = 0.5 is inside the allowed (0, 1) and is kept, but its blow-up is flagged.
    with pytest.warns(RuntimeWarning, match="diverged"):
        r = rj.simulate(P, 1.54, revolutions=20, keep=4, rtol=0.5)
    _assert_diverged(r)


def test_metres_for_clearances_warns_and_fails():
    with pytest.warns(RuntimeWarning) as record:
        r = rj.simulate(P, 1.54, revolutions=20, keep=4, x0=[1.0, 0, 0, 0])
    words = " ".join(str(w.message) for w in record)
    assert "clearances" in words and "far outside the clearance" in words
    _assert_diverged(r)


def test_good_case_not_flagged():
    # The Fig. 4 case stays within a clearance or so: the event must not fire.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = rj.simulate(P, 1.54, revolutions=20, keep=4)
    assert bool(r.success)
    assert np.max(np.abs(np.asarray(r.poincare))) < 2 * D


def test_sweep_member_diverges_alone():
    x0 = np.array([[2 * D, 0, 0, 0], list(np.asarray(rj._misc.static_state(P)))])
    s = _quiet(rj.sweep, P, "speed_ratio", [1.54, 1.54], revolutions=20, keep=4, x0=x0,
               progress=False)  # fmt: skip
    assert list(np.asarray(s.success)) == [False, True]
    assert int(s.result[0]) == 4 and BOUND in s.reason[0]
    assert np.all(np.isnan(np.asarray(s.poincare[0])))
    assert np.all(np.isfinite(np.asarray(s.poincare[1])))


def test_lyapunov_divergent_fails():
    out = _quiet(rj.lyapunov, P, 1.54, revolutions=12, transient=4, x0=[2 * D, 0, 0, 0])
    assert not bool(out.success)
    assert BOUND in out.reason


def test_lyapunov_divergence_in_tangent_leg_fails():
    # No transient: the divergence happens in the per-revolution maps (`_flow`).
    out = _quiet(rj.lyapunov, P, 1.54, revolutions=6, transient=0, x0=[2 * D, 0, 0, 0])
    assert not bool(out.success)
    assert BOUND in out.reason


def test_periodic_orbit_divergent_guess_fails():
    # A guess 1 cm out (111 clearances): metres where clearances were meant.
    orbit = _quiet(rj.periodic_orbit, P, 1.54, period=1, guess=[0.01, 0, 0, 0],
                   max_newton_steps=3)  # fmt: skip
    assert not bool(orbit.success)
    assert int(orbit.result) == 2 and BOUND in orbit.reason


def test_identify_record_beyond_bound_fails():
    # A record in millimetres typed as metres: every window starts beyond the bound.
    orbit = rj.synthetic_orbit(P, 1.54, revolutions=30, keep=3, samples_per_revolution=32)
    wrong = dc.replace(orbit, x=orbit.x * 1e3, y=orbit.y * 1e3)
    fit = _quiet(rj.identify, wrong, P, ("kc",), anneal=(), max_iterations=3, reseeds=0,
                 start="guess")  # fmt: skip
    assert not bool(fit.success)
