"""The FE rotor's modes without contact (`FERotor.natural_frequencies`, `mode_shapes`,
`critical_speeds`) and its figures, against closed forms: the damped Jeffcott rotor, a
uniform pinned-pinned beam (assembled here from the Euler-Bernoulli element), a rigid disk
on a massless shaft with its gyroscopic split, and a root solve (SciPy) on the beam rotor of
tests/test_fe.py. No ROSS."""

import sys

import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.optimize import brentq
from test_fe import _beam_rotor_matrices

import rotorjax as rj
import rotorjax.plot

RUB = dict(rub_node=0, delta=1e-4, kc=1e7, mu=0.1)


def test_damped_jeffcott_rotor():
    """M = m I, K = diag(kxx, kyy), C = c I: omega_d = sqrt(k/m - (c/2m)^2) in each
    direction, zeta = c / (2 sqrt(k m)), and no dependence on speed (G = 0)."""
    m, kxx, kyy, c = 10.0, 1e6, 2e6, 300.0
    rotor = rj.FERotor(m * np.eye(2), np.diag([kxx, kyy]), c * np.eye(2), **RUB)
    k = np.array([kxx, kyy])
    expected = np.sqrt(k / m - (c / (2 * m)) ** 2)
    for speed in (0.0, 1e3):
        np.testing.assert_allclose(rotor.natural_frequencies(speed), expected, rtol=1e-12)
    modes = rotor.mode_shapes(0.0)
    zeta = c / (2 * np.sqrt(k * m))
    np.testing.assert_allclose(modes.damping_ratios, zeta, rtol=1e-10)
    np.testing.assert_allclose(
        modes.log_decrements, 2 * np.pi * zeta / np.sqrt(1 - zeta**2), rtol=1e-10
    )
    # The lower mode moves along x alone, the upper along y alone.
    np.testing.assert_allclose(np.abs(modes.shapes[:, 0, :]), np.eye(2), atol=1e-12)


def test_overdamped_direction_is_left_out():
    """c_x above critical (2 sqrt(k m)): x does not oscillate and has no natural frequency;
    y, underdamped, keeps its own."""
    m, k = 10.0, 1e6
    critical = 2 * np.sqrt(k * m)
    rotor = rj.FERotor(m * np.eye(2), k * np.eye(2), np.diag([3 * critical, 0.1 * critical]), **RUB)
    frequencies = rotor.natural_frequencies(0.0)
    np.testing.assert_allclose(frequencies, [np.sqrt(k / m) * np.sqrt(1 - 0.1**2)], rtol=1e-12)
    with pytest.raises(ValueError, match="modes must be at most 1"):
        rotor.mode_shapes(0.0, 2)


E, RHO, DIAMETER, SPAN = 2.1e11, 7810.0, 0.05, 1.2  # Pa, kg/m^3, m, m


def _hermite_element(L: float, EI: float, rho_area: float):
    """The Euler-Bernoulli element (w1, w1', w2, w2') from its cubic Hermite shape
    functions, integrated by 4-point Gauss quadrature (exact for their degree-6 products):
    stiffness int EI N''^T N'' dz, mass int rho A N^T N dz."""
    points, weights = np.polynomial.legendre.leggauss(4)
    k, m = np.zeros((4, 4)), np.zeros((4, 4))
    for xi, w in zip((points + 1) / 2, weights / 2):
        shape = np.array(
            [
                1 - 3 * xi**2 + 2 * xi**3,
                L * (xi - 2 * xi**2 + xi**3),
                3 * xi**2 - 2 * xi**3,
                L * (xi**3 - xi**2),
            ]
        )
        curvature = np.array([-6 + 12 * xi, L * (-4 + 6 * xi), 6 - 12 * xi, L * (6 * xi - 2)])
        k += w * L * EI * np.outer(curvature, curvature) / L**4
        m += w * L * rho_area * np.outer(shape, shape)
    return k, m


def _pinned_beam(elements: int):
    """M, K of a uniform beam of `elements` Euler-Bernoulli elements in both planes (DOFs
    x, y, alpha, beta a node; in the x-z plane the slope is beta, in y-z it is -alpha),
    pinned at both ends by translational springs far stiffer than the beam."""
    area, EI = np.pi * DIAMETER**2 / 4, E * np.pi * DIAMETER**4 / 64
    k, m = _hermite_element(SPAN / elements, EI, RHO * area)
    n = 4 * (elements + 1)
    M, K = np.zeros((n, n)), np.zeros((n, n))
    sign = np.array([1.0, -1.0, 1.0, -1.0])
    for e in range(elements):
        a, b = 4 * e, 4 * (e + 1)
        xz, yz = [a, a + 3, b, b + 3], [a + 1, a + 2, b + 1, b + 2]
        M[np.ix_(xz, xz)] += m
        K[np.ix_(xz, xz)] += k
        M[np.ix_(yz, yz)] += sign[:, None] * m * sign[None, :]
        K[np.ix_(yz, yz)] += sign[:, None] * k * sign[None, :]
    pin = 1e10 * EI / SPAN**3
    for i in (0, 1, n - 4, n - 3):
        K[i, i] += pin
    return M, K, np.sqrt(EI / (RHO * area))


def test_pinned_pinned_beam_converges_to_the_closed_form():
    """omega_i = (i pi / L)^2 sqrt(EI / rho A), each twice (x and y); the cubic element's
    error falls as h^4: about 16 times for each halving of the elements."""
    errors = []
    for elements in (4, 8, 16):
        M, K, wave = _pinned_beam(elements)
        rotor = rj.FERotor(M, K, **RUB)
        frequencies = rotor.natural_frequencies(0.0)[:6]
        exact = np.repeat((np.arange(1, 4) * np.pi / SPAN) ** 2 * wave, 2)
        errors.append(np.abs(frequencies / exact - 1))
    errors = np.array(errors)
    # 16 elements: measured 1.0e-6, 1.6e-5 and 8.3e-5 for the three pairs.
    assert np.all(errors[-1] < 1e-4)
    ratio = errors[:-1, ::2] / errors[1:, ::2]  # measured 14.2 to 16.0
    assert np.all((ratio > 13) & (ratio < 17))


def test_pinned_beam_mode_shapes_are_sines():
    """Each of the six lowest shapes lies, in each plane, along sin(i pi z / L) at the
    nodes (the pairs are degenerate: any mix of the planes is a mode)."""
    elements = 16
    M, K, _ = _pinned_beam(elements)
    shapes = rj.FERotor(M, K, **RUB).mode_shapes(0.0, 6).shapes
    assert shapes.shape == (6, elements + 1, 4)
    z = np.linspace(0, SPAN, elements + 1)
    for mode, shape in enumerate(shapes):
        sine = np.sin((mode // 2 + 1) * np.pi * z / SPAN)
        translation = shape[:, :2]
        assert np.max(np.abs(translation)) == pytest.approx(1.0)
        # Project the complex (nodes, 2) block on the sine: what is left is below 1e-4.
        coefficients = sine @ translation / (sine @ sine)
        residual = translation - np.outer(sine, coefficients)
        assert np.max(np.abs(residual)) < 1e-4


# --- a rigid disk on a massless shaft ------------------------------------------------------
DISK = dict(m=10.0, k=1e6, Id=0.1, Ip=0.05, ktheta=1e4)  # kg, N/m, kg m^2, kg m^2, N m/rad


def _disk_rotor(c: float = 0.0):
    """A one-node rotor: translation (m, k) uncoupled from tilt (Id, Ip, ktheta), as for a
    disk at the middle of a symmetric shaft; G = Ip [[0, 1], [-1, 0]] on (alpha, beta)."""
    d = DISK
    M = np.diag([d["m"], d["m"], d["Id"], d["Id"]])
    K = np.diag([d["k"], d["k"], d["ktheta"], d["ktheta"]])
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = d["Ip"], -d["Ip"]
    return rj.FERotor(M, K, c * np.eye(4), G, **RUB)


def _disk_closed_form(speed):
    """Translation sqrt(k/m) twice; tilt Id w^2 -+ Ip speed w - ktheta = 0: forward
    (Ip speed + r) / 2 Id and backward (-Ip speed + r) / 2 Id, r = sqrt((Ip speed)^2 +
    4 Id ktheta)."""
    d = DISK
    root = np.sqrt((d["Ip"] * speed) ** 2 + 4 * d["Id"] * d["ktheta"])
    forward = (d["Ip"] * speed + root) / (2 * d["Id"])
    backward = (-d["Ip"] * speed + root) / (2 * d["Id"])
    translation = np.sqrt(d["k"] / d["m"])
    return translation, forward, backward


@pytest.mark.parametrize("speed", [0.0, 300.0, 3000.0])
def test_rigid_disk_forward_and_backward_whirl(speed):
    rotor = _disk_rotor()
    translation, forward, backward = _disk_closed_form(speed)
    modes = rotor.mode_shapes(speed)
    expected = np.sort([translation, translation, forward, backward])
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-12)
    if speed > 0:
        tilt = np.abs(modes.shapes[:, 0, 2]) > 0.5
        # The tilt that stiffens with speed whirls forward, the one that softens backward.
        tilts = modes.frequencies[tilt]
        np.testing.assert_allclose(tilts[modes.forward[tilt]], [forward], rtol=1e-12)
        np.testing.assert_allclose(tilts[~modes.forward[tilt]], [backward], rtol=1e-12)
        # Reversing the rotation (the sign of G) reverses every whirl, not the frequencies.
        reverse = rj.FERotor(rotor.M, rotor.K, rotor.C, -rotor.G, **RUB).mode_shapes(speed)
        np.testing.assert_array_equal(reverse.forward[tilt], ~modes.forward[tilt])


DISK_CRITICAL = np.sort(
    [
        np.sqrt(DISK["ktheta"] / (DISK["Id"] + DISK["Ip"])),  # backward tilt
        np.sqrt(DISK["k"] / DISK["m"]),  # translation (twice)
        np.sqrt(DISK["ktheta"] / (DISK["Id"] - DISK["Ip"])),  # forward tilt (Id > Ip)
    ]
)


def test_rigid_disk_critical_speeds():
    """omega(speed) = speed: the tilts at sqrt(ktheta / (Id +- Ip)), the translations at
    sqrt(k/m) (two branches there, one speed)."""
    speeds = np.linspace(10.0, 1000.0, 23)
    np.testing.assert_allclose(_disk_rotor().critical_speeds(speeds), DISK_CRITICAL, rtol=1e-10)


def _first_order_modes(rotor, speed):
    """numpy.linalg.eig of z' = A z, z = (q, q'), written here: the eigenvalues with
    Im > 0 and their damping ratios -Re / |lambda|."""
    M, K, C, G = (np.asarray(a) for a in (rotor.M, rotor.K, rotor.C, rotor.G))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ (C + speed * G)]])
    values = np.linalg.eigvals(A)
    values = values[values.imag > 0]
    return values.imag, -values.real / np.abs(values)


def test_gyroscopically_coupled_overdamped_tilt_is_left_out():
    """A damper on the disk's tilt far above critical: at rest its roots are real; turning,
    the gyroscopic coupling gives them Im lambda / -Re lambda = Ip speed / c, tiny, not an
    oscillation. The rotor's natural frequencies are the underdamped modes of the
    first-order form alone (its damping ratios split into far below 1 and within 1e-6 of
    1), ascending; the only critical speed is the translation's, sqrt(k/m), with no
    spurious one near 0 where the tilt roots' Im lambda rises from 0."""
    d = DISK
    c_tilt = 1e5 * d["Ip"] * 1e3  # Ip speed / c <= 1e-5 up to 1000 rad/s
    rotor = _disk_rotor()
    rotor = rj.FERotor(rotor.M, rotor.K, np.diag([1.0, 1.0, c_tilt, c_tilt]), rotor.G, **RUB)
    for speed in (0.0, 1.0, 500.0):
        wd, zeta = _first_order_modes(rotor, speed)
        assert np.all((zeta < 0.5) | (zeta > 1 - 1e-6))
        if speed > 0:
            assert np.sum(zeta > 1 - 1e-6) >= 2  # the coupled overdamped tilt roots
        found = rotor.natural_frequencies(speed)
        np.testing.assert_allclose(found, np.sort(wd[zeta < 0.5]), rtol=1e-12)
        assert found.size == 2 and np.all(np.diff(found) >= 0)
    critical = rotor.critical_speeds(np.linspace(0.0, 1000.0, 41))
    np.testing.assert_allclose(
        critical, [np.sqrt(d["k"] / d["m"] - (0.5 / d["m"]) ** 2)], rtol=1e-8
    )


def _beam_rotor():
    M, K, C, G = _beam_rotor_matrices()
    return rj.FERotor(M, K, C, G, rub_node=1, delta=1e-4, kc=1e7, mu=0.1)


def test_critical_speeds_are_roots_of_omega_equals_speed():
    """On the damped beam rotor of tests/test_fe.py: each critical speed, bracketed on the
    grid, is SciPy's root of omega_k(n) - n on the same bracket."""
    rotor = _beam_rotor()
    speeds = np.linspace(50.0, 3000.0, 40)
    found = rotor.critical_speeds(speeds, modes=6)
    expected = []
    for k in range(6):
        gap = [rotor.natural_frequencies(n)[k] - n for n in speeds]
        for i in np.nonzero(np.diff(np.sign(gap)))[0]:
            f = lambda n: rotor.natural_frequencies(n)[k] - n  # noqa: E731
            expected.append(brentq(f, speeds[i], speeds[i + 1], xtol=1e-12, rtol=1e-14))
    assert len(expected) >= 3
    np.testing.assert_allclose(found, np.sort(expected), rtol=1e-10)


def test_modal_analysis_refuses_bad_input():
    rotor = _disk_rotor()
    with pytest.raises(ValueError, match="speed must be one finite number"):
        rotor.natural_frequencies(np.nan)
    with pytest.raises(ValueError, match="modes must be an integer >= 1"):
        rotor.mode_shapes(0.0, 0)
    with pytest.raises(ValueError, match="speeds must be a 1-D array"):
        rotor.critical_speeds([100.0, 50.0])
    import jax

    with pytest.raises(TypeError, match="not differentiable"):
        jax.grad(lambda n: rotor.natural_frequencies(n)[0])(1.0)


def test_from_ross_without_ross_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ross", None)  # `import ross` now fails
    with pytest.raises(ImportError, match=r"pip install rotorjax\[ross\]"):
        rj.FERotor.from_ross(object(), **RUB)


# --- figures ------------------------------------------------------------------------------
def test_campbell_draws_the_natural_frequencies_and_marks_the_critical_speeds():
    rotor = _disk_rotor()
    speeds = np.linspace(10.0, 1000.0, 23)
    fig = rotorjax.plot.campbell(rotor, speeds)
    ax = fig.axes[0]
    branches = [line for line in ax.get_lines() if line.get_label().startswith("mode ")]
    expected = np.stack([rotor.natural_frequencies(n) for n in speeds])
    assert len(branches) == expected.shape[1]
    for k, line in enumerate(branches):
        np.testing.assert_array_equal(line.get_xdata(), speeds)
        np.testing.assert_allclose(line.get_ydata(), expected[:, k], rtol=1e-14)
    (one_x,) = [line for line in ax.get_lines() if line.get_label() == "1x"]
    np.testing.assert_allclose(one_x.get_ydata(), one_x.get_xdata())
    (marks,) = [line for line in ax.get_lines() if line.get_label() == "critical speeds"]
    np.testing.assert_allclose(marks.get_xdata(), DISK_CRITICAL, rtol=1e-10)
    np.testing.assert_allclose(marks.get_ydata(), DISK_CRITICAL, rtol=1e-10)
    plt.close(fig)


def test_mode_shape_figure_draws_the_shapes():
    rotor = _beam_rotor()
    speed = 500.0
    fig = rotorjax.plot.mode_shape_figure(rotor, speed, modes=3)
    shapes = rotor.mode_shapes(speed, 3)
    assert len(fig.axes) == 3
    for ax, shape, frequency in zip(fig.axes, shapes.shapes, shapes.frequencies):
        x, y = (line for line in ax.get_lines() if line.get_label() in ("x", "y"))
        np.testing.assert_array_equal(x.get_xdata(), np.arange(rotor.nodes))
        np.testing.assert_allclose(x.get_ydata(), shape[:, 0].real, rtol=0, atol=1e-14)
        np.testing.assert_allclose(y.get_ydata(), shape[:, 1].real, rtol=0, atol=1e-14)
        assert f"{frequency:.4g}" in ax.get_title()
    plt.close(fig)
