"""`rotorjax.JournalBearing`: the short-bearing film against a quadrature of its pressure
field, Ocvirk's and Friswell's closed forms, ROSS's `CylindricalBearing`, derivatives
against central differences, and a rotor on it: its whirl grows or decays at the rate of
the linearised bearing's least-damped eigenvalue, and follows a rotor integrated on the
quadrature bearing by scipy."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._model._params import ParameterError

from _bearing_oracle import film_force, rigid_rotor

# ROSS's CylindricalBearing example (Friswell et al. 2010, p. 177): D = 100 mm, L = 30 mm,
# c = 0.1 mm, 0.1 Pa s, 525 N.
GEOMETRY = dict(diameter=0.1, length=0.03, clearance=1e-4, viscosity=0.1)
LOAD = 525.0
RPM = np.array([1500.0, 2000.0, 5000.0])
SPEEDS = RPM * 2 * np.pi / 60

# A rigid rotor of 50 kg on one short bearing (the whirl tests).
MASS, GRAVITY = 50.0, 9.81
ROTOR_BEARING = dict(diameter=0.05, length=0.02, clearance=1e-4, viscosity=0.02)


def _bearing(**changes):
    return rj.JournalBearing(0, **{**GEOMETRY, **changes})


def _states(count, seed=0, c=GEOMETRY["clearance"], speed=300.0):
    """Journal states (x, y, vx, vy) inside 0.9 clearances with squeeze velocities of
    either sign, some larger than the rotation's own (omega c)."""
    rng = np.random.default_rng(seed)
    e = rng.uniform(0.0, 0.9, count) * c
    phi = rng.uniform(0.0, 2 * np.pi, count)
    v = rng.normal(0.0, 0.5 * speed * c, (count, 2))
    return np.column_stack([e * np.cos(phi), e * np.sin(phi), v])


def test_film_force_is_the_quadrature_of_the_pressure_field():
    bearing, speed = _bearing(), 300.0
    states = _states(8)
    states[0] = [0.0, 0.0, 0.0, 0.0]  # centred and at rest: no force
    states[1] = [0.0, 0.0, 0.02, -0.01]  # centred, squeezing
    states[2] = [3e-5, -6e-5, 0.0, 0.0]  # at rest off centre
    force = jax.jit(jax.vmap(lambda s: jnp.stack(bearing.film_force(*s, speed))))(states)
    oracle = np.array([film_force(*s, speed, *GEOMETRY.values()) for s in states])
    assert np.all(force[0] == 0.0)
    scale = np.max(np.abs(oracle), axis=1)
    for k in range(1, len(states)):
        assert np.max(np.abs(force[k] - oracle[k])) < 1e-10 * scale[k], (k, force[k], oracle[k])


def test_a_still_journal_is_ocvirks_closed_form():
    """At rest in the bore, the film's force along and across the line of centres is
    Ocvirk's, and `coefficients` puts the journal at the eccentricity where that force
    carries the load (the quartic of Friswell et al. in the modified Sommerfeld number)
    and at the attitude angle tan(psi) = pi sqrt(1 - eps^2) / (4 eps)."""
    bearing, speed = _bearing(), 300.0
    c, eta, L = GEOMETRY["clearance"], GEOMETRY["viscosity"], GEOMETRY["length"]
    R = 0.5 * GEOMETRY["diameter"]
    for eps in (0.05, 0.4, 0.8, 0.95):
        fx, fy = bearing.film_force(eps * c, 0.0, 0.0, 0.0, speed)
        radial = -eta * speed * R * L**3 * eps**2 / (c**2 * (1 - eps**2) ** 2)
        tangential = math.pi * eta * speed * R * L**3 * eps / (4 * c**2 * (1 - eps**2) ** 1.5)
        assert abs(float(fx) - radial) < 1e-12 * abs(radial)
        assert abs(float(fy) - tangential) < 1e-12 * abs(tangential)

    out = bearing.coefficients(LOAD, SPEEDS)
    assert np.all(out.ok)
    for k, s in enumerate(np.asarray(out.modified_sommerfeld)):
        roots = np.roots([1.0, -4.0, 6.0 - s**2 * (16 - np.pi**2), -(4 + np.pi**2 * s**2), 1.0])
        real = roots[(np.abs(roots.imag) < 1e-12) & (roots.real > 0) & (roots.real < 1)].real
        assert real.size == 1
        eps = float(out.eccentricity[k])
        assert abs(eps - math.sqrt(real[0])) < 1e-10
        want = math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps))
        assert abs(float(out.attitude_angle[k]) - want) < 1e-10
    # The journal sits below the centre, displaced in the sense of rotation (+x).
    assert np.all(out.position[:, 0] > 0) and np.all(out.position[:, 1] < 0)
    # The equilibrium carries the load: the force there is (0, W).
    for k, w in enumerate(SPEEDS):
        fx, fy = bearing.film_force(*out.position[k], 0.0, 0.0, w)
        assert abs(float(fx)) < 1e-9 * LOAD and abs(float(fy) - LOAD) < 1e-9 * LOAD


def _friswell(eps, load, clearance, speed):
    """The short bearing's eight coefficients of Friswell et al. (2010), section 5.5
    (their a_uu ... b_vv over W/c and W/(c omega)), as ROSS's CylindricalBearing types them."""
    pi, e = np.pi, eps
    h0 = 1 / (pi**2 * (1 - e**2) + 16 * e**2) ** 1.5
    root = np.sqrt(1 - e**2)
    auu = h0 * 4 * (pi**2 * (2 - e**2) + 16 * e**2)
    auv = h0 * pi * (pi**2 * (1 - e**2) ** 2 - 16 * e**4) / (e * root)
    avu = -h0 * pi * (pi**2 * (1 - e**2) * (1 + 2 * e**2) + 32 * e**2 * (1 + e**2)) / (e * root)
    avv = h0 * 4 * (pi**2 * (1 + 2 * e**2) + 32 * e**2 * (1 + e**2) / (1 - e**2))
    buu = h0 * 2 * pi * root * (pi**2 * (1 + 2 * e**2) - 16 * e**2) / e
    buv = -h0 * 8 * (pi**2 * (1 + 2 * e**2) - 16 * e**2)
    bvv = h0 * 2 * pi * (pi**2 * (1 - e**2) ** 2 + 48 * e**2) / (e * root)
    k = load / clearance * np.array([[auu, auv], [avu, avv]])
    c = load / (clearance * speed) * np.array([[buu, buv], [buv, bvv]])
    return k, c


def test_coefficients_are_friswells_closed_forms():
    """The stiffness and damping by differentiation of the film force are the closed
    forms of Friswell et al. (the load along -y, ROSS's x, y), at three speeds and two
    viscosities (eccentricities 0.09 to 0.58)."""
    for viscosity in (0.1, 0.04):
        out = _bearing(viscosity=viscosity).coefficients(LOAD, SPEEDS)
        assert np.all(out.ok)
        for k, w in enumerate(SPEEDS):
            stiffness, damping = _friswell(float(out.eccentricity[k]), LOAD, 1e-4, w)
            np.testing.assert_allclose(out.stiffness[k], stiffness, rtol=1e-9)
            np.testing.assert_allclose(out.damping[k], damping, rtol=1e-9)


def test_coefficients_are_ross_cylindrical_bearings():
    ross = pytest.importorskip("ross")
    out = _bearing().coefficients(LOAD, SPEEDS)
    theirs = ross.CylindricalBearing(
        n=0,
        speed=list(SPEEDS),
        weight=LOAD,
        bearing_length=GEOMETRY["length"],
        journal_diameter=GEOMETRY["diameter"],
        radial_clearance=GEOMETRY["clearance"],
        oil_viscosity=GEOMETRY["viscosity"],
    )
    for k, w in enumerate(SPEEDS):
        np.testing.assert_allclose(theirs.eccentricity[k], out.eccentricity[k], rtol=1e-9)
        np.testing.assert_allclose(np.asarray(theirs.K(w))[:2, :2], out.stiffness[k], rtol=1e-6)
        np.testing.assert_allclose(np.asarray(theirs.C(w))[:2, :2], out.damping[k], rtol=1e-6)


def test_film_force_derivatives_forward_and_reverse():
    """Forward and reverse mode against central differences, in the journal's state and
    in the bearing's viscosity and clearance, off centre and at the centre (where the
    force is linear to first order)."""
    speed = 300.0

    def force(p):
        bearing = rj.JournalBearing(0, 0.1, 0.03, p[5], p[4])
        return jnp.stack(bearing.film_force(p[0], p[1], p[2], p[3], speed))

    scales = np.array([1e-4, 1e-4, 0.03, 0.03, 0.1, 1e-4])
    jac_fwd, jac_rev = jax.jit(jax.jacfwd(force)), jax.jit(jax.jacrev(force))
    for state in (_states(2, seed=3)[0], _states(2, seed=4)[1], np.zeros(4)):
        p = np.concatenate([state, [0.1, 1e-4]])
        steps = 1e-6 * scales
        central = np.column_stack(
            [
                (force(p + steps[j] * np.eye(6)[j]) - force(p - steps[j] * np.eye(6)[j]))
                / (2 * steps[j])
                for j in range(6)
            ]
        )
        # In units of each input's scale: a column's error against the largest entry.
        norm = np.max(np.abs(central * scales))
        for jac in (jac_fwd(p), jac_rev(p)):
            error = np.max(np.abs((np.asarray(jac) - central) * scales))
            assert error < 1e-6 * norm, (state, jac, central)


def test_bad_geometry_is_refused_naming_the_field():
    for field in GEOMETRY:
        for bad in (0.0, -1.0, np.nan):
            with pytest.raises(ParameterError, match=field) as error:
                _bearing(**{field: bad})
            assert error.value.name == field
    with pytest.raises(ParameterError, match="length / diameter must be <= 1") as error:
        _bearing(length=0.15)
    assert error.value.name == "length"
    with pytest.raises(ParameterError, match="node"):
        rj.JournalBearing(-1, **GEOMETRY)
    with pytest.raises(ParameterError, match="load"):
        _bearing().coefficients(0.0, 100.0)
    with pytest.raises(ParameterError, match="speed"):
        _bearing().coefficients(LOAD, np.array([100.0, -1.0]))


def _rigid_rotor(unbalance=None):
    bearing = rj.JournalBearing(0, **ROTOR_BEARING)
    imbalance = None if unbalance is None else {0: (unbalance, 0.0)}
    rotor = rj.FERotor(
        MASS * np.eye(2),
        np.zeros((2, 2)),
        None,
        None,
        elements=(bearing,),
        g=GRAVITY,
        imbalance=imbalance,
    )
    return rotor, bearing


def _tight(rotor, speed, x0, revolutions, samples):
    """Every revolution of `simulate` from `x0` at rtol 1e-11, atol 1e-18 m; a success."""
    out = rj.simulate(
        rotor,
        speed=speed,
        x0=x0,
        revolutions=revolutions,
        keep=revolutions,
        samples_per_revolution=samples,
        rtol=1e-11,
        atol=1e-18,
    )
    assert bool(out.success)
    return out


def _least_damped(bearing, speed):
    """The eigenvalue of largest real part, and its eigenvector, of the rigid rotor on the
    bearing linearised at its equilibrium (`coefficients`): m u'' + C u' + K u = 0."""
    out = bearing.coefficients(MASS * GRAVITY, speed)
    k, c = np.asarray(out.stiffness), np.asarray(out.damping)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-k / MASS, -c / MASS]])
    values, vectors = np.linalg.eig(a)
    lead = np.argmax(values.real)
    return values[lead], vectors[:, lead], np.linalg.inv(vectors)[lead], np.asarray(out.position)


def _threshold(bearing, low=300.0, high=1500.0):
    """The speed (rad/s) where `_least_damped`'s real part crosses zero, by bisection."""
    assert _least_damped(bearing, low)[0].real < 0 < _least_damped(bearing, high)[0].real
    for _ in range(44):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _least_damped(bearing, mid)[0].real < 0 else (low, mid)
    return 0.5 * (low + high)


def test_whirl_grows_above_the_threshold_and_decays_below_at_the_eigenvalues_rate():
    """The threshold speed where the least-damped eigenvalue's real part crosses zero
    (bisection); at 0.8 and 1.25 times it, a small whirl started along that mode decays or
    grows in `simulate`'s nonlinear solve at the eigenvalue's rate within 0.1 % (the
    nonlinear terms at the whirl's amplitude, 1e-3 clearances, are of that order); above
    the threshold the whirl is below half the shaft speed (oil whirl)."""
    rotor, bearing = _rigid_rotor()
    threshold = _threshold(bearing)
    revolutions, samples = 24, 16
    for ratio, grows in ((0.8, False), (1.25, True)):
        speed = ratio * threshold
        value, vector, left, position = _least_damped(bearing, speed)
        amplitude = 1e-3 * ROTOR_BEARING["clearance"]
        # (x, y, vx, vy): the equilibrium plus a small real motion along the mode.
        start = np.concatenate([position, [0.0, 0.0]]) + amplitude * np.real(vector) / np.max(
            np.abs(vector[:2])
        )
        x0 = np.array([start[0], start[1], start[2] / speed, start[3] / speed])
        out = _tight(rotor, speed, x0, revolutions, samples)
        states = np.asarray(out.states)
        t = np.asarray(out.tau) / speed
        deviation = states - np.concatenate([position, [0.0, 0.0]])
        deviation[:, 2:] *= speed
        modal = np.abs(deviation @ left)  # |eta(t)| = |eta(0)| exp(Re(lambda) t)
        rate = np.polyfit(t, np.log(modal), 1)[0]
        assert (rate > 0) == grows
        assert abs(rate - value.real) < 1e-3 * abs(value.real), (ratio, rate, value)
        if grows:  # oil whirl: below half the shaft speed
            assert 0.3 < abs(value.imag) / speed < 0.5


def test_a_rotor_on_the_bearing_follows_scipys_rotor_on_the_quadrature_bearing():
    """An unbalanced rigid rotor dropped from the bore's centre at rest: `simulate` against
    scipy's DOP853 on the quadrature oracle, over two revolutions."""
    unbalance, speed = 2e-5, 600.0
    rotor, _ = _rigid_rotor(unbalance)
    revolutions, samples = 2, 8
    out = _tight(rotor, speed, np.zeros(4), revolutions, samples)
    times = np.asarray(out.tau) / speed
    oracle = rigid_rotor(
        times, np.zeros(4), MASS, GRAVITY, speed, tuple(ROTOR_BEARING.values()), unbalance
    )
    states = np.asarray(out.states)
    c = ROTOR_BEARING["clearance"]
    assert np.max(np.abs(states[:, :2] - oracle[:, :2])) < 1e-9 * c
    assert np.max(np.abs(oracle[:, :2])) > 0.3 * c  # the journal really moved


def test_a_journal_at_its_bore_is_a_failed_solve():
    """A start at 0.995 clearances (beyond the bearing's bound, 0.99) fails at once, its
    reason the bound; a load the film cannot carry at a crawl (the journal pressed into its
    bore, where the squeeze film is too stiff to follow) fails too: no NaN reported as a
    success."""
    rotor, _ = _rigid_rotor()
    c = ROTOR_BEARING["clearance"]
    with pytest.warns(RuntimeWarning):
        out = rj.simulate(
            rotor, speed=600.0, x0=np.array([0.0, -0.995 * c, 0.0, 0.0]), revolutions=1, keep=1
        )
    assert not bool(out.success)
    assert "bound" in out.reason, out.reason
    with pytest.warns(RuntimeWarning):
        out = rj.simulate(rotor, speed=0.2, x0=np.zeros(4), revolutions=1, keep=1)
    assert not bool(out.success)
    assert not np.any(np.isfinite(np.asarray(out.states)))


def test_a_rotor_on_a_bearing_round_trips_through_a_file(tmp_path):
    rotor, _ = _rigid_rotor(unbalance=2e-5)
    out = rj.simulate(rotor, speed=600.0, x0=np.zeros(4), revolutions=1, keep=1)
    rj.save(out, tmp_path / "bearing.nc")
    back = rj.load(tmp_path / "bearing.nc")
    bearing = back.params.elements[0]
    assert type(bearing).__name__ == "JournalBearing"
    for name in ("viscosity", "clearance", "diameter", "length"):
        assert float(bearing.parameter(name)) == float(rotor.elements[0].parameter(name))
    np.testing.assert_array_equal(np.asarray(back.states), np.asarray(out.states))


def test_the_equilibrium_of_a_rigid_rotor_is_its_bearings_and_a_rest_of_the_dynamics():
    """`x0="equilibrium"` at a speed: the condensed static balance (the film lending the
    free structure its support) puts the journal where `coefficients` does for the
    rotor's weight, from a crawl (eccentricity 0.92) to 3000 rad/s (0.37); `simulate`
    from there stays there."""
    rotor, bearing = _rigid_rotor()
    c = ROTOR_BEARING["clearance"]
    for speed in (30.0, 300.0, 3000.0):
        state, ok, residual = rotor.equilibrium_solve(rj.HardContact(), speed)
        assert bool(ok) and float(residual) < 1e-12
        position = np.asarray(bearing.coefficients(MASS * GRAVITY, speed).position)
        assert np.max(np.abs(np.asarray(state)[:2] - position)) < 1e-12 * c
        assert np.all(np.asarray(state)[2:] == 0.0)
    rest = np.asarray(rotor.equilibrium_solve(rj.HardContact(), 300.0)[0])
    out = rj.simulate(rotor, speed=300.0, x0="equilibrium", revolutions=3, keep=3)
    assert bool(out.success)
    drift = np.asarray(out.states)[:, :2] - rest[None, :2]
    assert np.max(np.abs(drift)) < 1e-9 * c


def test_a_flexible_rotor_rests_on_two_bearings_each_carrying_its_share():
    """A free-free beam rotor (a disc at mid-span) on two journal bearings: at its
    equilibrium each journal sits where a single bearing puts a journal under half the
    rotor's weight, and the disc sags below them by the shaft's own bending."""
    from test_fe import BEARING_K, _beam_rotor_matrices

    M, K, _, G = _beam_rotor_matrices(3, 1)
    for i in (0, 1, 8, 9):  # the test rotor's bearings, removed: held by the films alone
        K[i, i] -= BEARING_K
    bearings = tuple(
        rj.JournalBearing(n, 0.04, 0.02, 5e-5, 0.01, name=f"bearing_{n}") for n in (0, 2)
    )
    rotor = rj.FERotor(M, K, 2e-5 * K, G, elements=bearings, g=9.81)
    weight = 9.81 * np.sum(M[0::4, 0::4])  # every node's translational mass
    speed = 300.0
    state, ok, _ = rotor.equilibrium_solve(rj.HardContact(), speed)
    assert bool(ok)
    state = np.asarray(state)
    share = np.asarray(bearings[0].coefficients(0.5 * weight, speed).position)
    for node in (0, 2):
        journal = state[4 * node : 4 * node + 2]
        assert np.max(np.abs(journal - share)) < 1e-9 * 5e-5, (node, journal, share)
    assert state[5] < state[1]  # the disc (node 1) below the journals


def test_the_linearised_rotor_is_the_rigid_rotor_on_the_bearings_coefficients():
    """`mode_shapes` at a speed: the rotor linearised about its own equilibrium (the FE
    condensation and the element's derivative) has the eigenvalues of m u'' + C u' + K u =
    0 with `coefficients`' K and C; `stability_threshold` is the bisection's speed where
    the least-damped one crosses zero, and the log decrement changes sign there."""
    rotor, bearing = _rigid_rotor()
    for speed in (400.0, 1200.0):
        out = bearing.coefficients(MASS * GRAVITY, speed)
        k, c = np.asarray(out.stiffness), np.asarray(out.damping)
        a = np.block([[np.zeros((2, 2)), np.eye(2)], [-k / MASS, -c / MASS]])
        values = np.linalg.eigvals(a)
        values = values[values.imag > 0]
        values = values[np.argsort(values.imag)]
        modes = rotor.mode_shapes(speed)
        np.testing.assert_allclose(modes.frequencies, values.imag, rtol=1e-10)
        log_decrements = -2 * np.pi * values.real / values.imag
        np.testing.assert_allclose(modes.log_decrements, log_decrements, rtol=1e-8)
        np.testing.assert_allclose(rotor.natural_frequencies(speed), values.imag, rtol=1e-10)
    threshold = rotor.stability_threshold(np.linspace(300.0, 1500.0, 7))
    assert abs(threshold - _threshold(bearing)) < 1e-9 * threshold
    assert np.min(rotor.mode_shapes(0.99 * threshold).log_decrements) > 0
    assert np.min(rotor.mode_shapes(1.01 * threshold).log_decrements) < 0
    assert rotor.stability_threshold([300.0, 800.0]) is None


def test_a_ross_rotor_on_journal_bearings_has_ross_run_modals_modes():
    """A symmetric ROSS rotor (six shaft elements, a disc at mid-span) on two
    `CylindricalBearing`s loaded with half its weight, against the same rotor's matrices
    in rotorjax with a `JournalBearing` of the same geometry at each end (the loads from the
    rotor's own statics): `run_modal`'s damped natural frequencies and logarithmic
    decrements of the six lowest modes within 1e-6, at two speeds (the lowest mode
    unstable at both: oil whip of the flexible rotor)."""
    rs = pytest.importorskip("ross")
    steel = rs.materials.steel
    shaft = [rs.ShaftElement(L=0.25, idl=0.0, odl=0.05, material=steel) for _ in range(6)]
    disk = [rs.DiskElement.from_geometry(n=3, material=steel, width=0.07, i_d=0.05, o_d=0.28)]
    free = rs.Rotor(shaft, disk, [rs.BearingElement(n, kxx=0.0, cxx=0.0) for n in (0, 6)])
    geometry = dict(
        bearing_length=0.02, journal_diameter=0.05, radial_clearance=5e-5, oil_viscosity=0.01
    )
    bearings = tuple(
        rj.JournalBearing(n, 0.05, 0.02, 5e-5, 0.01, name=f"bearing_{n}") for n in (0, 6)
    )
    rotor = rj.FERotor.from_ross(free, elements=bearings, g=9.81)
    weight = 0.5 * free.m * 9.81
    for speed in (300.0, 600.0):
        theirs = rs.Rotor(
            shaft,
            disk,
            [rs.CylindricalBearing(n, speed=[speed], weight=weight, **geometry) for n in (0, 6)],
        ).run_modal(speed)
        order = np.argsort(np.asarray(theirs.wd))
        wd, log_dec = np.asarray(theirs.wd)[order][:6], np.asarray(theirs.log_dec)[order][:6]
        ours = rotor.mode_shapes(speed, 6)
        np.testing.assert_allclose(ours.frequencies, wd, rtol=1e-6)
        np.testing.assert_allclose(
            ours.log_decrements, log_dec, rtol=1e-6, atol=1e-6 * np.max(np.abs(log_dec))
        )
        assert log_dec[0] < 0


def test_the_film_force_is_smooth_where_the_film_carries_load():
    """The film's ends move with the state, but the pressure is zero at both, and the
    closed form is analytic in the arc's direction and the eccentricity (no kink to
    smooth for gradient-based fits): its second derivatives (forward over reverse) are
    the central differences of its first, at journal states that squeeze and rotate,
    near the bore (0.9 clearances) included."""
    bearing, speed = _bearing(), 300.0

    def force(s):
        return jnp.stack(bearing.film_force(s[0], s[1], s[2], s[3], speed))

    jacobian = jax.jit(jax.jacrev(force))
    hessian = jax.jit(jax.jacfwd(jax.jacrev(force)))
    scales = np.array([1e-4, 1e-4, 0.03, 0.03])
    states = _states(3, seed=7)
    states[0, :2] = 0.9e-4 * np.array([0.6, -0.8])  # 0.9 clearances
    for s in states:
        step = 1e-5 * scales
        central = np.stack(
            [
                (jacobian(s + step[j] * np.eye(4)[j]) - jacobian(s - step[j] * np.eye(4)[j]))
                / (2 * step[j])
                for j in range(4)
            ],
            axis=-1,
        )
        ours = np.asarray(hessian(s))
        weight = scales[None, :, None] * scales[None, None, :]
        norm = np.max(np.abs(central * weight))
        assert np.max(np.abs((ours - central) * weight)) < 1e-5 * norm, s


def test_a_speed_sweep_starts_each_member_at_its_own_equilibrium():
    """`sweep(..., "speed", x0="equilibrium")`: each member starts from the rotor's
    equilibrium at its own speed (the film's load depends on it), and with no unbalance it
    stays there: each member's Poincare points are `equilibrium_solve` at its speed, and
    the members' starts differ."""
    rotor, _ = _rigid_rotor()
    speeds = np.array([150.0, 600.0])  # both below the whirl threshold (867 rad/s)
    out = rj.sweep(rotor, "speed", speeds, revolutions=2, keep=2, x0="equilibrium", progress=False)
    assert bool(np.all(out.success))
    c = ROTOR_BEARING["clearance"]
    rests = [np.asarray(rotor.equilibrium_solve(rj.HardContact(), n)[0]) for n in speeds]
    for k, rest in enumerate(rests):
        points = np.asarray(out.poincare)[k]  # (u_x, u_x', u_y, u_y')
        assert np.max(np.abs(points[:, [0, 2]] - rest[None, :2])) < 1e-8 * c
    assert np.max(np.abs(rests[0][:2] - rests[1][:2])) > 0.1 * c
