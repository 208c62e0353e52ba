"""Sweeps: members against `simulate`, control names, failures, follow mode, devices."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import diffrax  # noqa: E402
import jax  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import rotorjax  # noqa: E402
from rotorjax import presets  # noqa: E402
from rotorjax.plot import bifurcation_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REVOLUTIONS, KEEP = 12, 3
# Fig. 4 case (PS1, c = 4820): P1 at n/omega_n = 1.3, P2 at 1.54.
PARAMS = presets.symmetric(1, c=4820.0)
DELTA = float(PARAMS.delta)


def _sweep(values, **kwargs):
    kwargs.setdefault("revolutions", REVOLUTIONS)
    kwargs.setdefault("keep", KEEP)
    kwargs.setdefault("progress", False)
    return rotorjax.sweep(PARAMS, "speed_ratio", values, **kwargs)


def test_members_are_the_simulate_solve():
    values = [1.3, 1.54]
    s = _sweep(values, chunk_size=2)
    assert s.poincare.shape == (2, KEEP, 4) and s.success.shape == (2,)
    assert bool(np.all(s.success))
    for i, ratio in enumerate(values):
        r = rotorjax.simulate(
            PARAMS, ratio, revolutions=REVOLUTIONS, keep=KEEP, solver=rotorjax.UnrolledTsit5()
        )
        # The same solve but for the step-size control at the contact kink: simulate keeps
        # steps off r = delta (derivatives need it), a sweep only retries a rejected step
        # to end next to the crossing (`LandingController`): the two agree at the
        # integration-error level, not more.
        np.testing.assert_allclose(s.poincare[i], r.poincare, rtol=0, atol=1e-5 * DELTA)
        np.testing.assert_allclose(s.final_state[i], r.final_state, rtol=0, atol=1e-5 * DELTA)
        np.testing.assert_allclose(s.speed[i], ratio * PARAMS.omega_bar, rtol=1e-15)


@pytest.mark.slow
def test_stiffness_ratio_controls_and_speed_holding():
    values = np.array([0.25, 0.5])
    held_ratio = rotorjax.sweep(
        PARAMS, "kxx/kyy", values, speed_ratio=1.5, revolutions=1, keep=1, progress=False
    )
    np.testing.assert_array_equal(held_ratio.params.kxx, values * float(PARAMS.kyy))
    np.testing.assert_array_equal(held_ratio.params.kyy, float(PARAMS.kyy))
    # speed_ratio holds n / omega_bar of each member: n changes with kxx.
    kyy, m = float(PARAMS.kyy), float(PARAMS.m)
    omega_bar = 0.5 * (np.sqrt(values * kyy / m) + np.sqrt(kyy / m))
    np.testing.assert_allclose(held_ratio.speed, 1.5 * omega_bar, rtol=1e-14)
    np.testing.assert_allclose(held_ratio.speed_ratio, 1.5, rtol=1e-14)
    held_speed = rotorjax.sweep(
        PARAMS, "kxy/kyy", values, speed=500.0, revolutions=1, keep=1, progress=False
    )
    np.testing.assert_array_equal(held_speed.params.kxy, values * float(PARAMS.kyy))
    np.testing.assert_array_equal(held_speed.speed, 500.0)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(name="spin"), ValueError, "name must be one of"),
        (dict(name="c"), TypeError, "exactly one of speed_ratio"),
        (dict(name="c", speed_ratio=1.5, speed=400.0), TypeError, "exactly one"),
        (dict(name="speed_ratio", speed=400.0), TypeError, "do not pass"),
        (dict(values=[[1.0, 2.0]]), ValueError, "1-D"),
        (dict(values=[1.0, np.nan]), ValueError, "finite"),
        (dict(keep=5, revolutions=2), ValueError, "keep must be an integer in"),
        (dict(mode="sideways"), ValueError, "mode must be"),
        (dict(name="c", values=[-1.0], speed_ratio=1.5), ValueError, "damping c must be >= 0"),
        (dict(values=[-1.0]), ValueError, "speeds must be finite and > 0"),
        (dict(x0=np.zeros(3)), ValueError, "x0 must be a state"),
        (dict(balance="yes"), TypeError, "balance must be True, False or None"),
        (dict(balance=True, mode="follow"), ValueError, "balance=True needs mode='independent'"),
    ],
)
def test_bad_input(kwargs, error, match):
    call = dict(name="speed_ratio", values=[1.5], revolutions=2, keep=1, progress=False)
    call.update(kwargs)
    with pytest.raises(error, match=match):
        rotorjax.sweep(PARAMS, call.pop("name"), call.pop("values"), **call)


@pytest.mark.slow
def test_failed_member_is_flagged_and_does_not_poison_others():
    # An imbalance of 11 clearances drives hard rub that needs ~6x the steps: with a
    # budget of 3x what the paper's imbalance needs, that member runs out of steps.
    e = float(PARAMS.e)
    # (max_steps is per revolution: 3x the steps of the paper's imbalance over 4 revolutions.)
    budget = (
        3
        * int(
            rotorjax.sweep(
                PARAMS, "e", [e], speed_ratio=1.54, revolutions=4, keep=1, progress=False
            ).num_steps[0]
        )
        // 4
    )
    common = dict(speed_ratio=1.54, revolutions=4, keep=1, max_steps=budget, progress=False)
    bad = rotorjax.sweep(PARAMS, "e", [e, 20 * e], **common)
    good = rotorjax.sweep(PARAMS, "e", [e, 1.2 * e], **common)
    np.testing.assert_array_equal(bad.success, [True, False])
    assert "max_steps" in bad.reason[1]
    assert np.all(np.isnan(bad.poincare[1])) and np.all(np.isnan(bad.final_state[1]))
    assert bool(np.all(good.success))
    np.testing.assert_array_equal(bad.poincare[0], good.poincare[0])

    fig = bifurcation_figure(bad)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert "failed (1)" in labels


@pytest.mark.slow
def test_follow_mode_continues_from_the_previous_member():
    values = [1.48, 1.54]
    s = _sweep(values, mode="follow", chunk_size=1)
    np.testing.assert_array_equal(s.values, [1.48, 1.54, 1.54, 1.48])
    np.testing.assert_array_equal(s.direction, [1, 1, -1, -1])
    assert bool(np.all(s.success))
    # Each branch's first member starts from the default state, each later one from the
    # previous member's end: the same as an independent member started there (same
    # kernel, same step control; measured: identical), and unlike one started from the
    # default state (measured: 7e-4 and 1.3e-2 delta apart). (From n = 1.3 to 1.54 the
    # 12-revolution transient amplifies a 1e-15 change of the start to 1.6e-6 delta, too
    # sensitive to compare kernels by; hence these values.)
    starts = [None, s.final_state[0], None, s.final_state[2]]
    for member, (value, start) in enumerate(zip(s.values, starts, strict=True)):
        alone = _sweep([float(value)], x0=start)
        np.testing.assert_allclose(
            s.poincare[member], alone.poincare[0], rtol=0, atol=1e-10 * DELTA
        )
        if start is not None:
            default = _sweep([float(value)])
            assert np.max(np.abs(s.poincare[member] - default.poincare[0])) > 1e-4 * DELTA

    fig = bifurcation_figure(s, coordinate="uy")
    assert {"upward", "downward"} <= set(fig.axes[0].get_legend_handles_labels()[1])


@pytest.mark.slow
def test_two_devices_equal_one_device(tmp_path):
    # P1 and P2 members (Figs. 3-4), whose transients do not amplify round-off much.
    values = [1.3, 1.36, 1.42, 1.48, 1.54]
    script = textwrap.dedent(
        f"""
        import diffrax, jax, numpy as np, rotorjax
        from rotorjax import presets
        assert len(jax.devices()) == 2, jax.devices()
        out = {{}}
        for name, solver in (("unrolled", None), ("tsit5", diffrax.Tsit5(scan_kind="bounded"))):
            s = rotorjax.sweep(presets.symmetric(1, c=4820.0), "speed_ratio", {values},
                               revolutions={REVOLUTIONS}, keep={KEEP}, chunk_size=4, progress=False,
                               solver=solver)
            out[name + "_poincare"] = s.poincare
            out[name + "_num_steps"] = s.num_steps
        np.savez({str(tmp_path / "two.npz")!r}, **out)
        """
    )
    env = dict(
        os.environ,
        XLA_FLAGS="--xla_force_host_platform_device_count=2",
        PYTHONPATH=str(ROOT),
        JAX_PLATFORMS="cpu",
    )
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=300)
    two = np.load(tmp_path / "two.npz")
    one_device = dict(chunk_size=4, devices=jax.devices()[:1])
    # With diffrax's Tsit5 each member's arithmetic is the same on any device: bit for bit.
    one = _sweep(values, solver=diffrax.Tsit5(scan_kind="bounded"), **one_device)
    np.testing.assert_array_equal(one.poincare, two["tsit5_poincare"])
    np.testing.assert_array_equal(one.num_steps, two["tsit5_num_steps"])
    # UnrolledTsit5's fused kernels round differently in the last bit on one and two
    # devices; adaptive stepping carries that on at the integration-error level.
    one = _sweep(values, **one_device)
    np.testing.assert_allclose(one.poincare, two["unrolled_poincare"], rtol=0, atol=1e-5 * DELTA)
    np.testing.assert_allclose(one.num_steps, two["unrolled_num_steps"], rtol=0.03)


def test_use_cpu_cores_sets_the_device_count_before_jax_starts():
    # A fresh interpreter: the count is taken before the first computation, a repeated call
    # with the same count is harmless, and a different count once JAX runs is refused.
    script = textwrap.dedent(
        """
        import jax, rotorjax
        assert rotorjax.use_cpu_cores(3) == 3
        assert len(jax.devices("cpu")) == 3, jax.devices("cpu")
        assert rotorjax.use_cpu_cores(3) == 3
        try:
            rotorjax.use_cpu_cores(2)
        except RuntimeError as error:
            assert "already runs with 3 CPU device" in str(error), error
        else:
            raise AssertionError("no error for a changed count")
        """
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT), JAX_PLATFORMS="cpu")
    env.pop("XLA_FLAGS", None)
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=120)
    with pytest.raises(ValueError, match="count"):
        rotorjax.use_cpu_cores(0)


def test_cli_sweep_writes_data_figure_and_store(tmp_path, capsys):
    from rotorjax._cli import main

    argv = [
        "sweep",
        "--preset",
        "sym4",
        "--param",
        "speed_ratio",
        "--from",
        "1.3",
        "--to",
        "1.54",
        "--num",
        "2",
        "--revolutions",
        str(REVOLUTIONS),
        "--keep",
        str(KEEP),
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 0
    run = tmp_path / "sym4_speed_ratio_1.3_1.54_2"
    data = rotorjax.load(run / "sweep.nc")
    assert data.poincare.shape == (2, KEEP, 4) and bool(np.all(data.success))
    # The data are the API's sweep with the same arguments, to 1e-12 relative.
    values = np.linspace(1.3, 1.54, 2)
    settings = dict(revolutions=REVOLUTIONS, keep=KEEP, progress=False)
    api = rotorjax.sweep(presets.symmetric(4), "speed_ratio", values, **settings)
    assert data.name == api.name
    for name in ("speed_ratio", "poincare", "max_radius"):
        np.testing.assert_allclose(
            np.asarray(getattr(data, name)), np.asarray(getattr(api, name)), rtol=1e-12, atol=0
        )
    assert (run / "bifurcation_ux.png").stat().st_size > 0
    assert (run / "store" / "chunk-000000.json").exists()
    # `rotorjax plot` redraws the diagram from the file.
    assert main(["plot", str(run / "sweep.nc"), "--out", str(tmp_path / "redrawn")]) == 0
    assert (tmp_path / "redrawn" / "sweep_bifurcation_ux.png").stat().st_size > 0
    argv += ["--keep", str(KEEP - 1)]  # a different sweep into the same folder: refused, cleanly
    assert main(argv) == 2
    assert "already holds the results of a run" in capsys.readouterr().err
    for name in ("run.json", "params.json", "sweep.nc", "bifurcation_ux.png"):
        (run / name).unlink()  # the store alone, of the other sweep: refused by the store
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "holds a different sweep" in err and "--force starts this run afresh" in err
