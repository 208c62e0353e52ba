"""A swept `FERotor` reports as a swept `RotorParams` does: its failures in words with each
member's divergence bound, its speed ratio against each member's reference frequency,
its figures (bifurcation diagram in every speed unit, cascade, `plot.redraw`), also from
its file. Closed forms of the one-node rotor here: $\\bar\\omega_n = \\sqrt{k/m}$, and a
divergence bound of 100 clearances (no gravity, so no static deflection)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj

M = np.diag([10.0, 10.0, 0.1, 0.1])  # kg, kg, kg m^2, kg m^2
K = np.diag([1e6, 1e6, 1e4, 1e4])  # N/m, N/m, N m/rad, N m/rad
OMEGA_BAR = math.sqrt(1e6 / 10.0)  # rad/s; the tilt's sqrt(1e4 / 0.1) is the same
DELTA = 2e-6  # m
# kc = 0: no contact force, so at OMEGA_BAR the imbalance response grows past the bound
# (100 DELTA) within a revolution, while at 150 rad/s it stays near 3e-5 m.
ROTOR = rj.FERotor(
    M, K, 1e-4 * K, rub_node=0, delta=DELTA, kc=0.0, mu=0.1, g=0.0, imbalance={0: (1e-3, 0.0)}
)
SPEEDS = [150.0, OMEGA_BAR]


@pytest.fixture(scope="module")
def swept():
    return rj.sweep(ROTOR, "speed", SPEEDS, revolutions=4, keep=2, spectra=True, progress=False)


def test_a_swept_fe_rotor_reports_each_members_failure(swept):
    np.testing.assert_array_equal(swept.success, [True, False])
    np.testing.assert_allclose(swept.omega_bar, [OMEGA_BAR] * 2, rtol=1e-14)
    np.testing.assert_allclose(swept.speed_ratio, np.array(SPEEDS) / OMEGA_BAR, rtol=1e-14)
    assert "diverged" in swept.reason[1]
    assert swept.reason[1].endswith(f"here the bound is {100 * DELTA:.4g} m")
    with pytest.raises(RuntimeError, match=r"1 of 2 sweep members failed, first #1 \(speed = 316"):
        swept.check()


def test_a_batched_fe_response_reports_each_members_speed_ratio():
    """`jax.vmap` of `simulate` over the speed gives a Response batched like a sweep's: its
    speed ratio is each member's speed over its own omega_bar (it raised a TypeError from
    the batch's eigenvalues)."""
    responses = jax.vmap(lambda n: rj.simulate(ROTOR, speed=n, revolutions=1, keep=1))(
        jnp.asarray(SPEEDS)
    )
    np.testing.assert_allclose(responses.speed_ratio, np.array(SPEEDS) / OMEGA_BAR, rtol=1e-14)


def test_a_delta_sweep_names_each_members_own_bound():
    # Each member's model answers for itself: the bound moves with the swept delta. With
    # spectra, as `swept`: the same compiled sweep (two members, 4 revolutions, keep 2).
    deltas = [2e-6, 4e-6]
    s = rj.sweep(
        ROTOR, "delta", deltas, speed=OMEGA_BAR, revolutions=4, keep=2, spectra=True, progress=False
    )
    for reason, delta in zip(s.reason, deltas):
        assert reason.endswith(f"here the bound is {100 * delta:.4g} m"), reason


@pytest.mark.parametrize(
    "unit, scale",
    [("rpm", 60.0 / (2.0 * math.pi)), ("ratio", 1.0 / OMEGA_BAR), ("rad/s", 1.0)],
)
def test_bifurcation_figure_of_a_swept_fe_rotor_in_speed_units(swept, unit, scale):
    import matplotlib

    matplotlib.use("Agg")
    from rotorjax.plot import bifurcation_figure

    lines = bifurcation_figure(swept, speed_unit=unit).axes[0].lines
    # The kept points of the member that succeeded, then the failed member's mark.
    np.testing.assert_allclose(lines[0].get_xdata(), [SPEEDS[0] * scale] * 2, rtol=1e-14)
    np.testing.assert_allclose(lines[1].get_xdata(), [SPEEDS[1] * scale], rtol=1e-14)


def test_cascade_and_redraw_of_a_swept_fe_rotor_also_from_its_file(swept, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from rotorjax.plot import cascade_figure, redraw

    pytest.importorskip("netCDF4")
    loaded = rj.load(rj.save(swept, tmp_path / "sweep.nc"))
    np.testing.assert_array_equal(loaded.speed_ratio, swept.speed_ratio)
    assert loaded.reason == swept.reason
    for result in (swept, loaded):
        # One member drawn: its row of cells spans its speed ratio +- 1 %.
        mesh = cascade_figure(result, style="map").axes[0].collections[0]
        rows = np.unique(mesh.get_coordinates()[..., 1])
        np.testing.assert_allclose(rows, np.array([0.99, 1.01]) * SPEEDS[0] / OMEGA_BAR)
        figures = redraw(result)
        assert set(figures) == {"bifurcation_ux", "bifurcation_uy", "cascade", "cascade_map"}


def test_an_unbalance_sweep_varies_each_members_unbalance():
    """A sweep of an unbalance's named parameters (`imbalance_0.m_e`, `imbalance_0.phase`):
    with no contact force the rotor is linear and isotropic and starts from rest, so twice
    the mass times eccentricity gives twice the response, and a phase of pi/2 the same
    response turned by pi/2 ((x, y) -> (-y, x), velocities alike). With spectra, as
    `swept`: the same compiled sweep."""
    kwargs = dict(speed=150.0, revolutions=4, keep=2, spectra=True, progress=False)
    mass = rj.sweep(ROTOR, "imbalance_0.m_e", [1e-3, 2e-3], **kwargs).check()
    p = np.asarray(mass.poincare)  # (member, point, (x, x', y, y'))
    np.testing.assert_allclose(p[1], 2 * p[0], rtol=1e-6, atol=1e-6 * np.max(np.abs(p)))
    phase = rj.sweep(ROTOR, "imbalance_0.phase", [0.0, math.pi / 2], **kwargs).check()
    q = np.asarray(phase.poincare)
    turned = np.stack([-q[0][:, 2], -q[0][:, 3], q[0][:, 0], q[0][:, 1]], axis=-1)
    np.testing.assert_allclose(q[1], turned, atol=1e-6 * np.max(np.abs(q)))
    np.testing.assert_allclose(q[0], p[0], rtol=1e-12)  # phase 0, m_e 1e-3: the rotor as built
