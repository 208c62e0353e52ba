"""What a fit leaves behind when a step after it fails: `Fit.interval` of a standard error
far beyond the value is (0, inf), not an `OverflowError`; `rotorjax identify` writes fit.nc
and the run records as soon as the fit returns, so that a later step's failure (fit.json,
the summary, the figure) is one error line, exit 1, and the fit loads from fit.nc.

The fits are built from their fields (no solve runs here) and handed to the command line in
place of `rotorjax.identify`."""

import dataclasses
import json
import math
from statistics import NormalDist

import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import _cli

PARAMS = rj.presets.symmetric(1, c=4820.0)
SPEED = 500.0  # rad/s
SAMPLES = 32


def _fit(stderr_kc: float) -> rj.Fit:
    """A periodic fit of kc and mu, built from its fields, with kc's standard error
    `stderr_kc` (N/m)."""
    t = jnp.arange(SAMPLES) * (2 * np.pi / SPEED / SAMPLES)
    orbit = 1e-5 * jnp.stack([jnp.cos(SPEED * t), jnp.sin(SPEED * t)], axis=-1)
    return rj.Fit(
        params=PARAMS,
        start=PARAMS,
        stderr={"kc": stderr_kc, "mu": 0.01},
        covariance=jnp.diag(jnp.array([stderr_kc**2, 1e-4])),
        correlation=jnp.eye(2),
        imbalance_phase=jnp.asarray(0.0),
        probe_offset=jnp.zeros(2),
        minima=(),
        speed=jnp.asarray(SPEED),
        success=jnp.asarray(True),
        loss_history=jnp.zeros(2),
        value_history=jnp.zeros((2, 2)),
        revolution_history=jnp.array([1.0, 2.0]),
        rms=0.01,
        noise=0.01,
        t=t,
        measured=orbit,
        model=orbit,
        window_states=jnp.zeros((1, 4)),
        contact=rj.HardContact(),
        log_likelihood=100.0,
        aic=-194.0,
        bic=-190.0,
        misfit_ratio=1.0,
        misfit_threshold=1.5,
        intervals={},
        profiles={},
        fit=("kc", "mu"),
        labels=("kc", "mu"),
        reason="the fit converged",
        widths=(1.0, 1.0),
        iterations=2,
        simulated_revolutions=2.0,
        wall_time=118.0,
        method="periodic",
        period=1,
    )


def test_a_wald_interval_that_overflows_is_zero_to_inf():
    kc = float(PARAMS.kc)
    z = NormalDist().inv_cdf(0.975)
    # 1e4 standard errors of log kc: exp(z * 1e4) overflows a float.
    low, high = _fit(1e4 * kc).interval("kc")
    assert low == 0.0 and high == math.inf
    # Where it does not overflow, the log-space Wald interval itself.
    low, high = _fit(0.1 * kc).interval("kc")
    assert low == pytest.approx(kc * math.exp(-z * 0.1), rel=1e-12)
    assert high == pytest.approx(kc * math.exp(z * 0.1), rel=1e-12)


@pytest.fixture
def record(tmp_path):
    t = np.arange(4 * SAMPLES) * (2 * np.pi / SPEED / SAMPLES)
    path = tmp_path / "rec.csv"
    rows = [f"{a:.17g},{1e-5 * np.cos(SPEED * a):.17g},{1e-5 * np.sin(SPEED * a):.17g}" for a in t]
    path.write_text("t,x,y\n" + "\n".join(rows) + "\n")
    return path


def _identify(record, tmp_path, monkeypatch, fit):
    monkeypatch.setattr(rj, "identify", lambda *args, **kwargs: fit)
    out = tmp_path / "runs"
    argv = ["identify", str(record), "--preset", "sym1", "--set", "c=4820"]
    code = _cli.main([*argv, "--speed", repr(SPEED), "--method", "periodic", "--out", str(out)])
    (run,) = out.iterdir()
    return code, run


def _kept(run, fit):
    loaded = rj.load(run / "fit.nc")
    assert loaded.stderr == fit.stderr and loaded.fit == fit.fit
    np.testing.assert_array_equal(loaded.measured, fit.measured)
    assert json.loads((run / "params.json").read_text())["settings"]["method"] == "periodic"


def test_identify_of_a_fit_with_an_unbounded_interval_writes_everything(
    record, tmp_path, monkeypatch, capsys
):
    fit = _fit(1e4 * float(PARAMS.kc))
    code, run = _identify(record, tmp_path, monkeypatch, fit)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "Traceback" not in captured.err
    _kept(run, fit)
    table = json.loads((run / "fit.json").read_text())
    assert table["intervals"]["kc"][0] == 0.0  # inf is not JSON: finite() writes null
    assert table["intervals"]["kc"][1] is None
    assert (run / "fit.png").is_file()


@pytest.mark.parametrize("step", ["summary", "fit_figure"])
def test_a_step_after_the_fit_that_fails_keeps_the_fit(record, tmp_path, monkeypatch, capsys, step):
    fit = _fit(0.1 * float(PARAMS.kc))

    def broken(*args, **kwargs):
        raise RuntimeError("the disk is full")

    if step == "summary":
        monkeypatch.setattr(rj.Fit, "summary", broken)
    else:
        monkeypatch.setattr(rj.plot, "fit_figure", broken)
    code, run = _identify(record, tmp_path, monkeypatch, fit)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and err[0].startswith("rotorjax identify: error: "), err
    assert "the disk is full" in err[0] and "fit.nc" in err[0]
    _kept(run, fit)
    # The other steps ran: fit.json is there whatever failed.
    assert json.loads((run / "fit.json").read_text())["values"]["kc"] == float(PARAMS.kc)


def test_a_loaded_fit_with_a_huge_stderr_has_an_unbounded_interval(tmp_path):
    """The issue's case: a loaded fit with kc's standard error set to 1e9 N/m and no
    profiles gives an interval, not an OverflowError."""
    fit = rj.load(rj.save(_fit(1e5), tmp_path / "fit.nc"))
    fit = dataclasses.replace(fit, stderr={**fit.stderr, "kc": 1e9 * float(PARAMS.kc)})
    assert dataclasses.replace(fit, profiles={}).interval("kc") == (0.0, math.inf)


def test_the_fit_figure_draws_every_probe_pair():
    """A fit of two probe pairs: each panel draws both pairs (the orbit panel: the
    clearance, then each pair's measured and fitted orbit, the second pair's data its own,
    the probe offset taken off both), labelled by pair; one pair keeps the plain labels."""
    import matplotlib

    matplotlib.use("Agg")
    one = dataclasses.replace(_fit(1e6), probe_offset=jnp.array([1e-6, -2e-6]))
    second = 0.5 * one.measured[:, ::-1]
    two = dataclasses.replace(
        one,
        measured=jnp.concatenate([one.measured, second], axis=1),
        model=jnp.concatenate([one.model, 0.9 * second], axis=1),
    )
    delta = float(PARAMS.delta)
    offset = np.asarray(one.probe_offset)
    for fit, pairs in ((one, 1), (two, 2)):
        fig = rj.plot.fit_figure(fit)
        orbit, waveforms, residuals = fig.axes
        assert len(orbit.lines) == 1 + 2 * pairs
        assert len(waveforms.lines) == 4 * pairs
        assert len(residuals.lines) == 2 * pairs + 1  # and the zero line
        for j in range(pairs):
            xy = np.asarray(fit.measured)[:, 2 * j : 2 * j + 2]
            np.testing.assert_allclose(
                orbit.lines[1 + 2 * j].get_xdata(), (xy[:, 0] - offset[0]) / delta
            )
            np.testing.assert_allclose(
                orbit.lines[1 + 2 * j].get_ydata(), (xy[:, 1] - offset[1]) / delta
            )
        labels = [line.get_label() for line in orbit.lines]
        assert labels[1] == ("measured" if pairs == 1 else "measured, pair 1")
        matplotlib.pyplot.close(fig)
