"""Issues 15 and 24: no wrong number without a flag.

Divergence beyond the documented bound, traced invalid inputs, store writes and the input
checks of item 6 (issue 15); derivatives of failed solves, raw messages and stores written
by another version (issue 24); each reproduced through the public API."""

import dataclasses as dc
import json
import os
import warnings

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._batch import _store, _sweep
from rotorjax._results import RESULTS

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
    assert int(response.result) == 5
    assert BOUND in response.reason
    assert np.all(np.isnan(np.asarray(response.poincare)))


def test_bound_value():
    # Independent of the code: 100 clearances dominates PS1's static sag m g / k.
    sag = float(P.m * P.g / P.kyy)
    assert 10 * sag < 100 * D
    assert float(rj._integrate._solve.divergence_bound(P)) == pytest.approx(100 * D, rel=1e-15)
    # A soft support: the static term dominates.
    soft = dc.replace(P, kxx=P.kxx * 1e-3, kyy=P.kyy * 1e-3)
    assert float(rj._integrate._solve.divergence_bound(soft)) == pytest.approx(
        10 * sag * 1e3, rel=1e-12
    )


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
    x0 = np.array([[2 * D, 0, 0, 0], list(np.asarray(rj._model._statics.static_state(P)))])
    s = _quiet(
        rj.sweep, P, "speed_ratio", [1.54, 1.54], revolutions=20, keep=4, x0=x0, progress=False
    )
    assert list(np.asarray(s.success)) == [False, True]
    assert int(s.result[0]) == 5 and BOUND in s.reason[0]
    assert np.all(np.isnan(np.asarray(s.poincare[0])))
    assert np.all(np.isfinite(np.asarray(s.poincare[1])))


def _assert_lyapunov_diverged(out, code, leg):
    """The failure of `leg` (code `code` of `_lyapunov.EXPONENT_OUTCOMES`): no number anywhere."""
    assert not bool(out.success)
    assert int(out.result) == code and out.reason.startswith(leg) and BOUND in out.reason
    assert np.isnan(float(out)) and np.isnan(float(out.stderr))
    assert np.all(np.isnan(np.asarray(out.final_state)))
    with pytest.raises(RuntimeError, match=leg):
        out.check()


def test_lyapunov_divergent_fails():
    with pytest.warns(RuntimeWarning, match="the transient's solve failed"):
        out = rj.lyapunov(P, 1.54, revolutions=12, transient=4, x0=[2 * D, 0, 0, 0])
    _assert_lyapunov_diverged(out, 1, "the transient's solve failed")


def test_lyapunov_divergence_in_tangent_leg_fails():
    # No transient: the divergence happens in the per-revolution maps (`flow_map`).
    with pytest.warns(RuntimeWarning, match="a revolution of the tangent propagation failed"):
        out = rj.lyapunov(P, 1.54, revolutions=6, transient=0, x0=[2 * D, 0, 0, 0])
    _assert_lyapunov_diverged(out, 2, "a revolution of the tangent propagation failed")


def test_periodic_orbit_divergent_guess_fails():
    # A guess 1 cm out (111 clearances): metres where clearances were meant.
    orbit = _quiet(rj.periodic_orbit, P, 1.54, period=1, x0=[0.01, 0, 0, 0], max_newton_steps=3)
    assert not bool(orbit.success)
    # The map's integration left the bound: the divergence outcome, not a generic failure.
    assert orbit.outcomes[int(orbit.result)] is RESULTS.diverged
    assert orbit.reason.startswith("the solution diverged"), orbit.reason
    with pytest.raises(RuntimeError, match="divergence bound"):
        orbit.check()


@pytest.mark.slow
def test_identify_record_beyond_bound_fails():
    # A record in millimetres typed as metres: every window starts beyond the bound.
    orbit = rj.synthetic_orbit(P, 1.54, revolutions=30, keep=3, samples_per_revolution=32)
    wrong = dc.replace(orbit, x=orbit.x * 1e3, y=orbit.y * 1e3)
    fit = _quiet(
        rj.identify, wrong, P, ("kc",), anneal=(), max_iterations=3, reseeds=0, search="guess"
    )
    assert not bool(fit.success)
    assert BOUND in fit.reason


# ---------------------------------------------------------------- traced inputs (item 3)


def _traced(field, value):
    f = jax.jit(lambda v: rj.simulate(dc.replace(P, **{field: v}), 1.54, revolutions=3, keep=1))
    return f(value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("kc", -8e8),
        ("mu", -0.1),
        ("c", -4820.0),
        ("delta", -D),
        ("m", 0.0),
        ("e", -1e-6),
        ("kxx", -1.0),
        ("kyy", float("nan")),
    ],
)
def test_traced_invalid_value_fails(field, value):
    r = _traced(field, value)
    assert not bool(r.success)
    assert int(r.result) == 6
    assert "invalid input values" in r.reason
    assert np.all(np.isnan(np.asarray(r.poincare)))


@pytest.mark.slow
def test_traced_valid_value_matches_eager():
    r = _traced("kc", float(P.kc))
    e = rj.simulate(P, 1.54, revolutions=3, keep=1)
    assert bool(r.success)
    np.testing.assert_allclose(np.asarray(r.poincare), np.asarray(e.poincare), rtol=0, atol=1e-12)


def test_eager_invalid_value_still_raises():
    with pytest.raises(ValueError, match="kc"):
        dc.replace(P, kc=-8e8)


@pytest.mark.slow
def test_traced_nan_speed_and_width_fail():
    f = jax.jit(lambda n: rj.simulate(P, speed=n, revolutions=2, keep=1))
    assert int(f(jnp.nan).result) == 6
    g = jax.jit(
        lambda w: rj.simulate(P, 1.54, revolutions=2, keep=1, contact=rj.SmoothContact(width=w))
    )
    assert int(g(1.5).result) == 6
    assert bool(g(0.01).success)


def test_vmap_member_with_bad_value_fails_alone():
    kcs = jnp.array([float(P.kc), -8e8])
    r = jax.vmap(lambda kc: rj.simulate(dc.replace(P, kc=kc), 1.54, revolutions=3, keep=1))(kcs)
    assert list(np.asarray(r.success)) == [True, False]
    assert list(np.asarray(r.result)) == [0, 6]


@pytest.mark.slow
def test_grad_through_invalid_value_is_nan_not_plausible():
    def loss(mu):
        r = rj.simulate(dc.replace(P, mu=mu), 1.54, revolutions=2, keep=1)
        return jnp.sum(r.poincare[:, 0]) / P.delta

    assert np.isnan(float(jax.jit(loss)(-0.1)))
    assert np.isnan(float(jax.grad(loss)(-0.1)))
    assert np.isfinite(float(jax.grad(loss)(float(P.mu))))


# ---------------------------------------------------------------- store writes (item 5)


def _small_sweep(store, **kwargs):
    return rj.sweep(
        P,
        "speed_ratio",
        np.linspace(1.5, 1.56, 4),
        revolutions=4,
        keep=2,
        chunk_size=2,
        store=store,
        progress=False,
        **kwargs,
    )


def _no_compute(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("computed before the store was checked")

    monkeypatch.setattr(_sweep, "_independent_chunk", refuse)
    monkeypatch.setattr(_sweep, "_follow_chunk", refuse)


def test_unwritable_store_raises_before_compute(tmp_path, monkeypatch):
    # Tests run as root, for whom chmod 0o500 does not stop writes: emulate the refusal
    # with os.access reporting no write permission (what it reports for a user).
    folder = tmp_path / "store"
    folder.mkdir()
    os.chmod(folder, 0o500)
    real = os.access
    monkeypatch.setattr(
        os, "access", lambda p, mode, **k: False if str(p) == str(folder) else real(p, mode, **k)
    )
    _no_compute(monkeypatch)
    with pytest.raises(OSError, match="cannot write the store folder"):
        _small_sweep(folder)


def test_probe_write_failure_raises_before_compute(tmp_path, monkeypatch):
    # A folder os.access calls writable but where creating a file fails (read-only mount).
    def fail(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(_store.tempfile, "mkstemp", fail)
    _no_compute(monkeypatch)
    with pytest.raises(OSError, match="nothing was computed"):
        _small_sweep(tmp_path / "store")


def test_full_disk_raises_before_compute(tmp_path, monkeypatch):
    usage = type("usage", (), {"total": 10**9, "used": 10**9 - 100, "free": 100})
    monkeypatch.setattr(_store.shutil, "disk_usage", lambda p: usage)
    _no_compute(monkeypatch)
    with pytest.raises(OSError, match="100 bytes free"):
        _small_sweep(tmp_path / "store")


@pytest.mark.slow
def test_write_failure_mid_sweep_returns_result_and_resumes(tmp_path, monkeypatch):
    folder = tmp_path / "store"
    reference = _small_sweep(None)
    real = _store.SweepStore.write

    def write(self, index, arrays):
        if index == 1:
            raise OSError(28, "No space left on device")
        return real(self, index, arrays)

    monkeypatch.setattr(_store.SweepStore, "write", write)
    with pytest.warns(RuntimeWarning, match="writing chunk 1 .* failed"):
        first = _small_sweep(folder)
    np.testing.assert_array_equal(np.asarray(first.poincare), np.asarray(reference.poincare))
    assert (folder / "chunk-000000.json").exists()
    assert not (folder / "chunk-000001.json").exists()
    monkeypatch.setattr(_store.SweepStore, "write", real)
    # The rerun reads chunk 0 and computes chunk 1 only.
    calls = []
    chunk = _sweep._independent_chunk
    monkeypatch.setattr(_sweep, "_independent_chunk", lambda *a: calls.append(1) or chunk(*a))
    second = _small_sweep(folder)
    assert len(calls) == 1
    np.testing.assert_array_equal(np.asarray(second.poincare), np.asarray(reference.poincare))
    assert (folder / "chunk-000001.json").exists()


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_store_files_follow_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        _small_sweep(tmp_path / "store")
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "store").iterdir() if p.is_file()]
    assert len(files) == 5  # sweep.json, two chunks of .npz + .json
    for p in files:
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p.name


# ---------------------------------------------------------------- inputs (item 6)


@pytest.mark.parametrize("shape", [(4, 4), (2, 4), (3,)])
def test_x0_must_be_one_state(shape):
    with pytest.raises(ValueError, match=r"x0 must be a state .* of shape \(4,\)"):
        rj.simulate(P, 1.54, revolutions=2, keep=1, x0=np.zeros(shape))
    with pytest.raises(ValueError, match=r"x0 must be a state .* of shape \(4,\)"):
        rj.lyapunov(P, 1.54, revolutions=2, transient=1, x0=np.zeros(shape))


def test_sweep_takes_one_state_per_member_explicitly():
    with pytest.raises(ValueError, match=r"one per value, shape \(4, 4\)"):
        rj.sweep(
            P,
            "speed_ratio",
            [1.5, 1.52, 1.54, 1.56],
            revolutions=2,
            keep=1,
            x0=np.zeros((2, 4)),
            progress=False,
        )


@pytest.mark.slow
def test_singular_support_default_start_is_refused():
    with pytest.warns(UserWarning, match="not positive definite"):
        soft = dc.replace(P, kxx=0.0)
    with pytest.raises(ValueError, match="static deflection .* undefined.*pass x0"):
        rj.simulate(soft, speed=500.0, revolutions=2, keep=1)
    with pytest.raises(ValueError, match="undefined.*pass x0"):
        rj.sweep(soft, "speed", [500.0], revolutions=2, keep=1, progress=False)
    # With x0 it runs.
    assert bool(rj.simulate(soft, speed=500.0, revolutions=2, keep=1, x0=[0, 0, 0, 0]).success)


def test_rotorparams_non_numeric_names_field():
    values = {f: float(getattr(P, f)) for f in rj._model._controls.PARAM_FIELDS}
    with pytest.raises(TypeError, match="RotorParams: m must be a real number"):
        rj.RotorParams(**{**values, "m": "abc"})
    with pytest.raises(TypeError, match="RotorParams: kc must be a real number"):
        rj.RotorParams(**{**values, "kc": None})


@pytest.mark.parametrize(
    "width, error",
    [("0.1", TypeError), ([-1, 5], ValueError), (1.5, ValueError), (0.0, ValueError)],
)
def test_smooth_contact_width_checked(width, error):
    with pytest.raises(error, match=r"width .* in \(0, 1\)"):
        rj.SmoothContact(width=width)


def test_rtol_string_is_type_error():
    with pytest.raises(TypeError, match="rtol must be a real number"):
        rj.simulate(P, 1.54, revolutions=2, keep=1, rtol="1e-9")
    with pytest.raises(TypeError, match="atol must be a real number"):
        rj.simulate(P, 1.54, revolutions=2, keep=1, atol="1e-13")


# ------------------------------------------- issue 24: derivatives, messages, store version

K = {"revolutions": 10, "keep": 2}


def _loose_kc(kc, adjoint=diffrax.RecursiveCheckpointAdjoint()):
    """The first Poincaré coordinate of a solve that diverges (rtol 0.5), against kc."""
    return rj.simulate(dc.replace(P, kc=kc), 1.54, rtol=0.5, adjoint=adjoint, **K).poincare[0, 0]


@pytest.mark.slow
def test_reverse_mode_derivative_of_a_failed_solve_is_nan():
    # Was 0.0: the NaN that replaced the data carried no cotangent back through the solve.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert np.isnan(float(_loose_kc(8e8)))
        assert np.isnan(float(jax.grad(_loose_kc)(8e8)))
        assert np.isnan(float(jax.jit(jax.grad(_loose_kc))(8e8)))

        def loss(kc):  # a least-squares misfit against some measured points
            r = rj.simulate(dc.replace(P, kc=kc), 1.54, rtol=0.5, **K)
            return jnp.sum((r.poincare / P.delta - 0.5) ** 2)

        assert np.isnan(float(jax.grad(loss)(8e8)))


@pytest.mark.slow
def test_forward_mode_derivative_of_a_failed_solve_is_nan():
    forward = diffrax.ForwardMode()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert np.isnan(float(jax.jacfwd(lambda k: _loose_kc(k, forward))(8e8)))


@pytest.mark.slow
def test_reverse_mode_derivative_of_a_successful_solve_is_unchanged():
    # The NaN terms vanish on success: the gradient still matches central differences.
    contact = rj.SmoothContact(width=0.01)

    def out(kc):
        settings = {"contact": contact, "rtol": 1e-12, "atol": 1e-16}
        r = rj.simulate(dc.replace(P, kc=kc), 1.54, revolutions=3, keep=2, **settings)
        return jnp.sum(r.poincare[:, 0]) / P.delta

    kc, h = float(P.kc), 1e-3 * float(P.kc)
    grad = float(jax.grad(out)(kc))
    central = (float(out(kc + h)) - float(out(kc - h))) / (2 * h)
    assert np.isfinite(grad) and grad == pytest.approx(central, rel=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("field", ["delta", "m"])
def test_eager_grad_of_a_failed_solve_in_m_or_delta_warns_not_raises(field):
    # The failure warning's reason read the divergence bound, traced in m and delta.
    def first(v):
        return rj.simulate(dc.replace(P, **{field: v}), 1.54, max_steps=5, **K).poincare[0, 0]

    with pytest.warns(RuntimeWarning, match="max_steps"):
        assert np.isnan(float(jax.grad(first)(float(getattr(P, field)))))


@pytest.mark.slow
def test_traced_zero_rtol_and_zero_speed_are_invalid_inputs():
    # Were success=True (rtol 0) and "raise max_steps" (speed 0).
    r = jax.jit(lambda t: rj.simulate(P, 1.54, rtol=t, revolutions=2, keep=1))(0.0)
    assert int(r.result) == 6 and not bool(r.success) and "rtol in (0, 1)" in r.reason
    r = jax.jit(lambda n: rj.simulate(P, speed=n, revolutions=2, keep=1))(0.0)
    assert int(r.result) == 6 and "here speed = 0.0" in r.reason
    assert np.all(np.isnan(np.asarray(r.poincare)))


def test_many_speeds_point_to_sweep():
    with pytest.raises(ValueError, match=r"speed_ratio must be one number.*rotorjax\.sweep"):
        rj.simulate(P, speed_ratio=np.array([1.5, 1.6]), revolutions=2, keep=1)
    with pytest.raises(ValueError, match=r"speed must be one number.*rotorjax\.sweep"):
        rj.simulate(P, speed=[500.0, 600.0], revolutions=2, keep=1)


def test_x0_of_strings_is_refused_by_name():
    with pytest.raises(TypeError, match=r"x0 must be a state .* real numbers.*'a'"):
        rj.simulate(P, 1.54, revolutions=2, keep=1, x0=["a", "b", "c", "d"])


def test_identify_fit_that_is_not_names_is_refused_by_name():
    t = np.linspace(0.0, 0.1, 64)
    orbit = rj.Orbit(t=t, x=1e-5 * np.cos(500 * t), y=1e-5 * np.sin(500 * t), speed=500.0)
    with pytest.raises(TypeError, match=r"identify: fit must be .* names.*got 42"):
        rj.identify(orbit, P, fit=42)


def test_header_only_csv_says_it_has_no_data(tmp_path):
    path = tmp_path / "orbit.csv"
    path.write_text("t,x,y\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="no data rows below the header"):
            rj.Orbit.from_csv(path, speed=500.0)


def test_store_written_by_another_version_is_refused(tmp_path, monkeypatch):
    store = tmp_path / "store"
    _small_sweep(store)
    recorded = json.loads((store / "sweep.json").read_text())["definition"]["code"]
    assert recorded["rotorjax"] == rj.__version__ and len(recorded["source"]) == 64
    _no_compute(monkeypatch)
    monkeypatch.setattr(rj._model._misc, "VERSION", "99.0")
    words = r"code\.rotorjax: store has '.*', this sweep has '99\.0'.*delete the folder .*store"
    with pytest.raises(ValueError, match=words + ".* or pass a new store path"):
        _small_sweep(store)
