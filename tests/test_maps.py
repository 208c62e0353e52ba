"""Regime maps and basins: sweep exponents against `lyapunov` member by member, the
two-parameter grid against one-control sweeps, the store on a grid, the no-contact verdict
against a sampled simulation, and basins where continuation finds two coexisting P1 orbits
(checked against `periodic_orbit`)."""

import matplotlib
import numpy as np
import pytest
from _oracle import (
    least_period,
    linear_exponent,
    linear_monodromy,
    row,
    scipy_poincare,
    static_state,
)

import rotorjax as rj

matplotlib.use("Agg")

RATIOS = np.array([0.5, 1.3, 1.45, 1.54])  # 0.5: below contact
DAMPINGS = np.array([3943.6, 4309.5, 4381.8, 4820.0])  # Figs. 3, 10, 5, 4 at n = 1.54
REVOLUTIONS, KEEP = 40, 20
# The default tolerances. (Before the switching control kept steps off the hard law's
# kink, a step straddling it made each revolution's tangent growth sensitive to last-bit
# rounding, batched against unbatched: 0.47 per revolution apart on the chaotic Fig. 10
# member over this window at rtol 1e-9; with the control, 1.9e-10.)
TOLERANCES = {}


@pytest.fixture(scope="module")
def grid():
    base = rj.presets.symmetric(1, c=4820.0)
    return rj.sweep(
        base,
        {"speed_ratio": RATIOS, "c": DAMPINGS},
        revolutions=REVOLUTIONS,
        keep=KEEP,
        lyapunov=True,
        progress=False,
        **TOLERANCES,
    )


@pytest.mark.slow
def test_sweep_exponents_equal_lyapunov_member_by_member(grid):
    """16 members: each `Sweep.lyapunov` against `rotorjax.lyapunov` on that member (its own
    solver, Tsit5; the sweep's is UnrolledTsit5), within 0.005 per revolution; on the
    contracting members, the Poincaré points against `simulate`'s at rtol 1e-12."""
    assert grid.shape == (4, 4) and grid.poincare.shape == (4, 4, KEEP, 4)
    assert grid.name == ("speed_ratio", "c")
    np.testing.assert_array_equal(np.asarray(grid.params.c)[2], DAMPINGS)
    np.testing.assert_allclose(np.asarray(grid.speed_ratio)[:, 1], RATIOS, rtol=1e-14)
    grid.check()
    differences, errors = [], []
    for i, ratio in enumerate(RATIOS):
        for j, c in enumerate(DAMPINGS):
            p = rj.presets.symmetric(1, c=float(c))
            single = rj.lyapunov(
                p,
                float(ratio),
                revolutions=REVOLUTIONS,
                transient=REVOLUTIONS - KEEP,
                tolerance_revolutions=0,
                **TOLERANCES,
            ).check()
            differences.append(abs(float(grid.lyapunov[i, j]) - float(single)))
            label = grid.classification[i, j]
            if label.startswith("P") or label == "no contact":
                exact = rj.simulate(
                    p,
                    float(ratio),
                    revolutions=REVOLUTIONS,
                    keep=KEEP,
                    samples_per_revolution=1,
                    rtol=1e-12,
                    atol=1e-16,
                )
                errors.append(
                    np.abs(np.asarray(grid.poincare[i, j] - exact.poincare)).max() / float(p.delta)
                )
    print("largest exponent difference", max(differences), "Poincaré error", max(errors))
    # Measured: largest difference 3.8e-5 per revolution (UnrolledTsit5 batched against
    # Tsit5 unbatched: the transient's last-bit differences, grown on the members still
    # settling; 3.4e-5 in another run); bound 2e-4, five times that.
    assert max(differences) < 2e-4, differences
    # An exponent not computed by `_lyapunov`: on the members without contact (n = 0.5)
    # the tangent map of a revolution is the linear monodromy M of `_oracle`, so the
    # window's estimate from the first basis vector e1 is log|M^W e1| / W exactly.
    # Measured at most 8.7e-8 apart (the tangent solve's integration error); bound 1e-6.
    # That finite-window value is within log cond(V) / W (0.041, V: M's eigenvectors) of
    # the exponent log max|eig M| (measured 0.011 to 0.039 off), which is -pi c / (m n)
    # for the symmetric rotor (measured 5e-14 apart; bound 1e-12).
    for j, c in enumerate(DAMPINGS):
        p = rj.presets.symmetric(1, c=float(c))
        n = float(p.speed(float(RATIOS[0])))
        monodromy = linear_monodromy(p, n)
        image = np.linalg.matrix_power(monodromy, KEEP) @ np.eye(4)[:, 0]
        window = np.log(np.linalg.norm(image)) / KEEP
        assert abs(float(grid.lyapunov[0, j]) - window) < 1e-6
        exponent = linear_exponent(p, n)
        assert abs(exponent + np.pi * c / (float(p.m) * n)) < 1e-12
        condition = np.linalg.cond(np.linalg.eig(monodromy)[1])
        assert abs(window - exponent) <= np.log(condition) / KEEP
    # The Poincaré points of the members settled on a periodic orbit (10 of 16): on the
    # others the 20-revolution transient has not ended, and a difference in the last bit
    # (batched against unbatched rounding) can grow before it contracts, so no two
    # integrations agree pointwise (a positive-exponent member: 3.3e-4 delta; an unsettled
    # one with exponent -0.6: up to 3.2e-5 in one run). Measured at most 3.1e-7 delta from
    # the rtol 1e-12 solution (the transient's steps may straddle the kink:
    # `LandingController`); bound 1e-5 delta, the scatter of a converged orbit's returns
    # that `poincare_period`'s tolerance is set two decades above (`rotorjax._analysis._classify`).
    assert len(errors) >= 10
    assert max(errors) < 1e-5, errors
    assert np.all(np.isfinite(np.asarray(grid.lyapunov_stderr)))
    assert np.all(np.isnan(np.asarray(grid.lyapunov_tolerance_error)))  # not asked for


def test_grid_rows_are_one_control_sweeps(grid):
    """Row i of the grid is the one-control sweep over c at speed_ratio = RATIOS[i]: the same
    members in other chunks, equal to the last bits."""
    base = rj.presets.symmetric(1, c=4820.0)
    controls = dict(speed_ratio=float(RATIOS[3]), revolutions=REVOLUTIONS, keep=KEEP)
    one = rj.sweep(base, "c", DAMPINGS, lyapunov=True, progress=False, **controls, **TOLERANCES)
    # Measured 4.4e-12 per revolution and 2.7e-13 delta apart (other chunk neighbours
    # round differently in the last bit, which the rubbing transient amplifies); bounds
    # 1e-10 and 1e-11 delta, about 25 and 35 times that. (Before the switching control,
    # 2.8e-3 per revolution.) The points themselves against the oracle:
    # test_classification_and_no_contact.
    lyapunov = np.asarray(grid.lyapunov[3])
    np.testing.assert_allclose(np.asarray(one.lyapunov), lyapunov, rtol=0, atol=1e-10)
    delta = float(base.delta)
    assert np.abs(np.asarray(one.poincare - grid.poincare[3])).max() < 1e-11 * delta


def test_classification_and_no_contact(grid):
    labels = grid.classification
    assert labels.shape == (4, 4)
    # n = 0.5: the linear response stays inside the clearance: sampled over one revolution
    # by simulate, its largest radius agrees with the sweep's and is below delta.
    p = rj.presets.symmetric(1, c=float(DAMPINGS[0]))
    response = rj.simulate(
        p,
        float(RATIOS[0]),
        revolutions=REVOLUTIONS + 1,
        keep=1,
        samples_per_revolution=512,
        **TOLERANCES,
    )
    sampled = float(np.max(np.asarray(response.r)))
    assert sampled < float(p.delta)
    np.testing.assert_allclose(float(grid.max_radius[0, 0]), sampled, rtol=1e-3)
    assert list(labels[0]) == ["no contact"] * 4
    # The labels pinned: the regimes of Figs. 3, 10, 5 and 4 at n = 1.54, as this window
    # sees them: Fig. 3's P1 has not settled within 20 revolutions (its transient is still
    # contracting at 0.54 a revolution), Fig. 10 is chaotic, its exponent 0.08 +- 0.24
    # unresolved; Fig. 5 is P3, Fig. 4 P2.
    assert list(labels[3]) == ["unresolved", "unresolved", "P3", "P2"]
    # Every member's label against `_oracle.least_period` of its Poincaré points at the
    # classification's tolerance (1e-3 delta): P<k> for a least period k (no contact for
    # the n = 0.5 row, period 1), a non-periodic verdict for none.
    delta = float(p.delta)
    for index, label in np.ndenumerate(labels):
        k = least_period(np.asarray(grid.poincare[index]), delta, 1e-3, KEEP // 2)
        if index[0] == 0:
            assert k == 1
        elif k is None:
            assert label in ("quasiperiodic", "chaotic", "unresolved"), (index, label)
        else:
            assert label == f"P{k}", (index, label, k)
    # Figs. 5 and 4 integrated by the oracle (SciPy's RK45, 40 revolutions from the static
    # deflection): periods 3 and 2 too, the Poincaré points measured 9.7e-7 delta from the
    # sweep's (the transient amplifies the two integrations' differences); bound 1e-5.
    for j, period in ((2, 3), (3, 2)):
        q = rj.presets.symmetric(1, c=float(DAMPINGS[j]))
        n = float(q.speed(float(RATIOS[3])))
        points, _ = scipy_poincare(row(q, n), static_state(q), REVOLUTIONS, KEEP)
        assert least_period(points, delta, 1e-3, KEEP // 2) == period
        assert np.abs(points - np.asarray(grid.poincare[3, j])).max() < 1e-5 * delta
    other = rj.classify_sweep(grid, resolution=1e-9)  # no interval is that narrow
    assert "quasiperiodic" not in set(other.ravel())
    codes = rj._batch._maps.regime_codes(labels)
    assert codes[0, 0] == rj.REGIMES.index("no contact")


@pytest.mark.slow
def test_regime_map_figure(grid):
    fig = rj.plot.regime_map(grid)
    assert len(fig.axes) == 3  # regimes, exponents, colour bar
    legend = {t.get_text() for t in fig.axes[0].get_legend().get_texts()}
    assert "no contact" in legend and len(legend) >= 2
    with pytest.raises(ValueError, match="two-parameter"):
        rj.plot.regime_map(
            rj.sweep(
                rj.presets.symmetric(1, c=4820.0),
                "speed_ratio",
                [0.6],
                revolutions=2,
                keep=1,
                progress=False,
            )
        )


def test_grid_store_resumes(tmp_path, grid):
    base = rj.presets.symmetric(1, c=4820.0)
    kwargs = dict(
        revolutions=REVOLUTIONS,
        keep=KEEP,
        lyapunov=True,
        progress=False,
        chunk_size=8,
        store=tmp_path / "store",
        **TOLERANCES,
    )
    controls = {"speed_ratio": RATIOS, "c": DAMPINGS}
    first = rj.sweep(base, controls, **kwargs)
    (tmp_path / "store" / "chunk-000001.json").unlink()  # as if killed before chunk 1
    resumed = rj.sweep(base, controls, **kwargs)
    for name in ("poincare", "lyapunov", "lyapunov_stderr", "max_radius"):
        np.testing.assert_array_equal(
            np.asarray(getattr(first, name)), np.asarray(getattr(resumed, name))
        )
    assert (tmp_path / "store" / "chunk-000001.json").exists()
    with pytest.raises(ValueError, match="different sweep"):
        rj.sweep(base, {"speed_ratio": RATIOS, "c": DAMPINGS[::-1]}, **kwargs)


@pytest.mark.parametrize(
    "controls, kwargs, error, match",
    [
        ({"speed_ratio": [1.0], "c": [1.0], "mu": [0.1]}, {}, ValueError, "two controls"),
        ({"speed_ratio": [1.0], "speed": [1.0]}, {}, ValueError, "at most one"),
        ({"speed_ratio": [1.0], "c": [4000.0]}, {"mode": "follow"}, ValueError, "independent"),
        ({"speed_ratio": [1.0], "nope": [1.0]}, {}, ValueError, "name must be one of"),
        ({"speed_ratio": [1.0], "c": []}, {}, ValueError, "non-empty"),
        ("speed_ratio", {"lyapunov": True, "keep": 4}, ValueError, "keep must be < revolutions"),
        ("speed_ratio", {"lyapunov": True, "mode": "follow"}, ValueError, "independent"),
        ("speed_ratio", {"lyapunov": 1}, TypeError, "True or False"),
    ],
)
def test_bad_input(controls, kwargs, error, match):
    base = rj.presets.symmetric(1, c=4820.0)
    args = (controls,) if isinstance(controls, dict) else (controls, [1.0])
    options = dict(revolutions=4, keep=2, progress=False) | kwargs
    with pytest.raises(error, match=match):
        rj.sweep(base, *args, **options)


# PS1 at n = 1.54 and zeta = 0.52: between the two folds that `continuation` finds on the
# P1 branch (zeta 0.5002 and 0.5429; tests/test_continuation.py), two stable P1 orbits
# coexist (one and two contact episodes per revolution).
BASIN_ZETA = 0.52


@pytest.fixture(scope="module")
def coexisting():
    p = rj.presets.symmetric(1, zeta=BASIN_ZETA)
    axis = np.array([-0.9, -0.3, 0.3, 0.9]) * float(p.delta)
    return p, rj.basins(p, 1.54, ux=axis, uy=axis, revolutions=300, keep=8)


def test_basins_find_both_coexisting_orbits(coexisting):
    p, b = coexisting
    b.check()
    delta = float(p.delta)
    assert b.attractor_period == (1, 1) and b.labels.shape == (4, 4)
    fractions = b.fractions()
    assert set(fractions) == {0, 1} and min(fractions.values()) >= 1 / 16
    orbits = []
    for points in b.attractors:
        orbit = rj.periodic_orbit(p, 1.54, period=1, x0=points[0]).check()
        orbits.append(orbit)
        # Measured: the 300-revolution attractor points lie within 2e-6 delta of the Newton
        # solutions; bound 1e-4 delta. Both are stable (multipliers inside the unit circle).
        assert np.abs(np.asarray(orbit.poincare[0]) - points[0]).max() < 1e-4 * delta
        assert np.abs(np.asarray(orbit.multipliers)).max() < 1.0
    separation = np.abs(np.asarray(orbits[0].state - orbits[1].state)).max() / delta
    assert separation > 0.1
    # Every member of a basin ends on its attractor's point.
    last = np.asarray(b.sweep.poincare[..., -1, :])
    for label, points in enumerate(b.attractors):
        members = last[b.labels == label]
        assert np.abs(members - points[0]).max() < 1e-2 * delta


def test_label_attractors_is_cyclic_and_tolerant():
    delta = 1.0
    cycle = np.array([[0.1, 0, 0, 0], [0.5, 0, 0, 0]])
    a = np.concatenate([cycle, cycle])[None]
    b = np.concatenate([cycle[::-1], cycle[::-1]])[None] + 1e-4  # other phase, near
    c = np.concatenate([cycle, cycle])[None] + 0.2  # another P2
    points = np.concatenate([a, b, c, a])
    labels, sets, periods = rj._batch._maps.label_attractors(points, np.array([2, 2, 2, 0]), delta)
    assert labels.tolist() == [0, 0, 1, rj._batch._maps.APERIODIC] and periods == (2, 2)


def test_basin_figure(coexisting):
    _, b = coexisting
    fig = rj.plot.basin_figure(b)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert len(legend) == 2 and all(t.startswith("attractor") for t in legend)


def test_basins_bad_input():
    p = rj.presets.symmetric(1, zeta=BASIN_ZETA)
    with pytest.raises(TypeError, match="exactly one"):
        rj.basins(p, ux=[0.0], uy=[0.0])
    with pytest.raises(ValueError, match="ux"):
        rj.basins(p, 1.54, ux=[[0.0]], uy=[0.0])
    with pytest.raises(ValueError, match="keep"):
        rj.basins(p, 1.54, ux=[0.0], uy=[0.0], keep=1)


@pytest.mark.slow
def test_cli_map_writes_data_and_figure(tmp_path, capsys):
    from rotorjax._cli import main

    argv = "map --preset sym1 --set c=4820 --x speed_ratio:0.5:1.54:2 --y c:4000:4820:2"
    argv = argv.split() + ["--revolutions", "6", "--keep", "3", "--out", str(tmp_path)]
    assert main(argv) == 0
    (run,) = tmp_path.iterdir()
    stored = rj.load(run / "map.nc")
    # The data are the API's sweep with the same arguments, to 1e-12 relative; the labels
    # equal.
    controls = {"speed_ratio": np.linspace(0.5, 1.54, 2), "c": np.linspace(4000.0, 4820.0, 2)}
    base = rj.presets.symmetric(1, c=4820.0)
    api = rj.sweep(base, controls, revolutions=6, keep=3, lyapunov=True, progress=False)
    assert stored.name == api.name and stored.shape == (2, 2)
    for name in ("poincare", "lyapunov", "lyapunov_stderr", "max_radius"):
        np.testing.assert_allclose(
            np.asarray(getattr(stored, name)), np.asarray(getattr(api, name)), rtol=1e-12, atol=0
        )
    np.testing.assert_array_equal(np.asarray(stored.params.c), np.asarray(api.params.c))
    assert stored.classification.tolist() == api.classification.tolist()
    assert stored.classification[0, 0] == "no contact"
    assert (run / "regime_map.png").stat().st_size > 5_000
    assert main(argv[:5] + ["--x", "c:1:2:2", "--y", "c:1:2:2", "--out", str(tmp_path)]) == 2
    assert main(argv[:5] + ["--x", "speed_ratio:1:2", "--y", "c:1:2:2"]) == 2
    assert "different controls" in capsys.readouterr().err


@pytest.mark.slow
def test_failed_member_with_exponents_is_flagged():
    """A step budget too small for the transient: the member fails with lyapunov's reason,
    NaN data and the 'failed' verdict; never a number."""
    base = rj.presets.symmetric(1, c=4820.0)
    s = rj.sweep(
        base,
        "speed_ratio",
        [1.54],
        revolutions=3,
        keep=1,
        lyapunov=True,
        max_steps=1,
        progress=False,
    )
    assert not bool(s.success[0]) and s.reason[0].startswith("the transient's solve failed")
    assert np.isnan(float(s.lyapunov[0])) and np.all(np.isnan(np.asarray(s.poincare)))
    assert s.classification.tolist() == ["failed"]
    with pytest.raises(RuntimeError, match="1 of 1 sweep members failed"):
        s.check()
