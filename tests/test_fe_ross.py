"""`FERotor.from_ross` against ROSS itself and against the book ROSS's tests pin.

ROSS (the `[ross]` extra) is needed: without it this file is skipped. The natural
frequencies of the lateral FERotor are compared with ROSS's own `Rotor.run_modal` (its
`wd`) on ROSS's `rotor_example`, whose ROSS modes are told lateral from axial and torsional
by ROSS's own eigenvectors; and with Friswell, Penny, Garvey & Lees, "Dynamics of Rotating
Machines" (2010), Examples 5.9.1 and 5.9.5, the rotors built as ROSS's tests/test_examples.py
builds them (six elements), the book's frequencies as that file lists them.
"""

import numpy as np
import pytest

ross = pytest.importorskip("ross")

import rotorjax as rj  # noqa: E402
from ross.materials import steel  # noqa: E402

RUB = dict(rub_node=3, delta=1e-4, kc=1e7, mu=0.1)


def _ross_lateral_wd(rotor, speed):
    """ROSS's damped natural frequencies at `speed` of its lateral modes only: those whose
    eigenvector's displacements lie in (x, y, alpha, beta) (the axial and torsional ones
    are uncoupled from them, so each mode is wholly one or the other)."""
    modal = rotor.run_modal(speed, num_modes=2 * rotor.ndof, sparse=False)
    displacement = modal.evectors[: rotor.ndof]
    lateral = [rotor.number_dof * k + d for k in range(len(rotor.nodes)) for d in (0, 1, 3, 4)]
    share = np.linalg.norm(displacement[lateral], axis=0) / np.linalg.norm(displacement, axis=0)
    wd = np.asarray(modal.wd)
    share = share[: wd.size]
    # Each mode wholly one or the other: the test would not be like for like otherwise.
    assert np.all((share > 1 - 1e-9) | (share < 1e-9))
    return wd[share > 0.5], wd[share < 0.5]


@pytest.mark.parametrize("speed", [0.0, 500.0])
def test_natural_frequencies_of_rotor_example_are_ross_run_modal(speed):
    rotor = ross.rotor_example()
    fe = rj.FERotor.from_ross(rotor, **RUB)
    assert fe.nodes == len(rotor.nodes) and fe.M.shape == (4 * fe.nodes, 4 * fe.nodes)
    ours = fe.natural_frequencies(speed)
    theirs, others = _ross_lateral_wd(rotor, speed)
    modes = 8
    assert theirs.size >= modes
    # ROSS's list has axial/torsional modes among the lateral ones (774 rad/s): left out.
    assert np.any((others > theirs[0]) & (others < theirs[modes - 1]))
    # Measured 0.4e-12 to 2e-12: the two eigensolvers' last digits.
    np.testing.assert_allclose(ours[:modes], theirs[:modes], rtol=1e-6)


def _ross_underdamped_lateral_wd(rotor, speed):
    """ROSS's `run_modal` `wd` of its lateral modes, less those ROSS's own synchronous
    analysis (`Rotor._eigen(synchronous=True)`) drops as overdamped: |Re lambda / Im
    lambda| >= 1000, tested on ROSS's eigenvalues."""
    modal = rotor.run_modal(speed, num_modes=2 * rotor.ndof, sparse=False)
    lateral = np.array([shape.mode_type == "Lateral" for shape in modal.shapes])
    evalues = np.asarray(modal.evalues)[: lateral.size]
    wd = np.asarray(modal.wd)[: lateral.size]
    oscillating = (evalues.imag > 0) & (np.abs(evalues.real / evalues.imag) < 1000)
    return wd[lateral & oscillating], wd[lateral & ~oscillating]


@pytest.mark.slow
@pytest.mark.parametrize("speed", [0.0, 500.0])
def test_natural_frequencies_of_the_damped_rotor_example_are_ross_run_modal(speed):
    """rotor_example_with_damping: its damped bearings make high modes overdamped, and
    turning, gyroscopic coupling gives them a tiny wd, which ROSS's run_modal lists first.
    natural_frequencies is ROSS's wd of its underdamped lateral modes, ascending."""
    rotor = ross.rotor_example_with_damping()
    fe = rj.FERotor.from_ross(rotor, **RUB)
    ours = fe.natural_frequencies(speed)
    theirs, overdamped = _ross_underdamped_lateral_wd(rotor, speed)
    if speed > 0:
        assert overdamped.size > 0 and overdamped.min() < 0.1 * theirs.min()
    assert ours.size == theirs.size and np.all(np.diff(ours) >= 0)
    np.testing.assert_allclose(ours, np.sort(theirs), rtol=1e-6)


@pytest.mark.slow
def test_critical_speeds_of_the_damped_rotor_example_by_a_dense_scan():
    """The critical speeds from 0 to 1200 rad/s, each bracketed by a sign change of
    natural_frequencies(speed)[k] - speed on a grid 4 times as dense as the solve's, less
    the intervals where the count of underdamped modes changes (a mode entering: a jump)."""
    fe = rj.FERotor.from_ross(ross.rotor_example_with_damping(), **RUB)
    modes = 8
    critical = fe.critical_speeds(np.linspace(0.0, 1200.0, 41), modes)
    scan = np.linspace(0.0, 1200.0, 161)
    gap = np.stack([fe.natural_frequencies(n)[:modes] for n in scan]) - scan[:, None]
    count = np.array([fe.natural_frequencies(n).size for n in scan])
    i, _ = np.nonzero((gap[:-1] * gap[1:] < 0) & (count[:-1] == count[1:])[:, None])
    assert np.any(count[:-1] != count[1:])  # the rotor has such a jump in the range
    assert critical.size == i.size and critical.size >= 4 and critical.min() > 100.0
    brackets = np.sort(i)
    assert np.all((scan[brackets] <= critical) & (critical <= scan[brackets + 1]))


def _ross_lateral_whirl(rotor, speed):
    """ROSS's whirl direction ("Forward", "Backward" or "Mixed") of its lateral modes."""
    modal = rotor.run_modal(speed, num_modes=2 * rotor.ndof, sparse=False)
    lateral = [shape.mode_type == "Lateral" for shape in modal.shapes]
    return np.asarray(modal.whirl_direction())[lateral]


def test_whirl_and_gyroscopic_sign_are_rosss():
    """At 500 rad/s each mode whirls the way ROSS says it does; with G's sign flipped (the
    opposite rotation: the same frequencies) every direction would be the other one."""
    rotor = ross.rotor_example()
    fe = rj.FERotor.from_ross(rotor, **RUB)
    modes = 8
    shapes = fe.mode_shapes(500.0, modes)
    theirs = _ross_lateral_whirl(rotor, 500.0)[:modes]
    # Where every node whirls one way, ROSS names it; where nodes differ, "Mixed".
    pure = theirs != "Mixed"
    assert {"Forward", "Backward"} <= set(theirs) and pure.sum() >= 4
    np.testing.assert_array_equal(shapes.forward[pure], theirs[pure] == "Forward")
    flipped = rj.FERotor(fe.M, fe.K, fe.C, -fe.G, **RUB).mode_shapes(500.0, modes)
    np.testing.assert_allclose(flipped.frequencies, shapes.frequencies, rtol=1e-10)
    np.testing.assert_array_equal(flipped.forward, ~shapes.forward)
    # The forward mode of each of the two lowest pairs climbs with speed, the backward falls.
    zero = fe.natural_frequencies(0.0)[:4]
    low = shapes.frequencies[:4]
    assert np.all(low[shapes.forward[:4]] > zero[shapes.forward[:4]])
    assert np.all(low[~shapes.forward[:4]] < zero[~shapes.forward[:4]])


def _friswell_5_9_1(elements: int = 6, c: float = 0.0):
    """Example 5.9.1 (c = 0) and 5.9.5 (c = 3000 N s/m at each bearing), as ROSS's
    tests/test_examples.py builds them: a 1.5 m, 50 mm steel shaft, disks at 0.5 m and
    1 m, isotropic bearings of 1 MN/m at the ends."""
    shaft = [
        ross.ShaftElement(L=1.5 / elements, material=steel, n=i, idl=0, odl=0.05)
        for i in range(elements)
    ]
    disks = [
        ross.DiskElement.from_geometry(
            n=elements / 3, material=steel, width=0.07, i_d=0.05, o_d=0.28
        ),
        ross.DiskElement.from_geometry(
            n=2 * elements / 3, material=steel, width=0.07, i_d=0.05, o_d=0.35
        ),
    ]
    bearings = [ross.BearingElement(n=n, kxx=1e6, kyy=1e6, cxx=c, cyy=c) for n in (0, elements)]
    return ross.Rotor(shaft, disks, bearings)


RPM_4000 = 4000 * np.pi / 30

# The book's lateral frequencies (rad/s) as ROSS's test lists them; ROSS's list also holds
# 650.41 rad/s, the torsional mode, which a lateral model does not have.
BOOK_5_9_1 = {
    0.0: [86.66, 86.66, 274.31, 274.31, 716.78],
    RPM_4000: [85.39, 87.80, 251.78, 294.71, 600.18],
}
# Example 5.9.5 (damped bearings), in Hz: undamped |lambda| / 2 pi and damped Im lambda / 2 pi.
BOOK_5_9_5 = {
    0.0: ([13.91, 13.91, 48.18, 48.18, 137.06], [13.89, 13.89, 46.54, 46.54, 103.22]),
    RPM_4000: ([13.70, 14.09, 43.61, 52.18, 122.37], [13.68, 14.07, 41.98, 50.65, 104.25]),
}


@pytest.mark.parametrize("speed", list(BOOK_5_9_1), ids=["0rpm", "4000rpm"])
def test_friswell_example_5_9_1(speed):
    fe = rj.FERotor.from_ross(_friswell_5_9_1(), **RUB)
    book = np.array(BOOK_5_9_1[speed])
    ours = fe.natural_frequencies(speed)[: book.size]
    # To the digits the book gives: one unit of its last (0.01 rad/s). Every value rounds
    # to the book's but the fifth at rest, 716.786 (measured) against the book's 716.78.
    np.testing.assert_allclose(ours, book, rtol=0, atol=0.01)
    rounds = np.round(ours, 2) == book
    assert rounds.sum() >= book.size - (1 if speed == 0.0 else 0)


@pytest.mark.parametrize("speed", list(BOOK_5_9_5), ids=["0rpm", "4000rpm"])
def test_friswell_example_5_9_5_damped(speed):
    fe = rj.FERotor.from_ross(_friswell_5_9_1(c=3e3), **RUB)
    wn_book, wd_book = (np.array(v) for v in BOOK_5_9_5[speed])
    modes = fe.mode_shapes(speed, wn_book.size)
    wd = modes.frequencies
    wn = wd / np.sqrt(1 - modes.damping_ratios**2)
    # Rounded to the book's two decimals, every value is the book's.
    np.testing.assert_array_equal(np.round(wd / (2 * np.pi), 2), wd_book)
    np.testing.assert_array_equal(np.round(wn / (2 * np.pi), 2), wn_book)


def test_a_free_free_ross_rotor_has_its_flexible_modes_and_refuses_a_speed_ratio():
    """A ROSS shaft with a disk and no bearings: its flexible lateral modes are ROSS's
    non-zero ones (the rigid-body modes left out); a simulation at a speed ratio, whose
    omega_bar is undefined, is refused naming K."""
    shaft = [ross.ShaftElement(L=0.25, material=steel, n=i, idl=0, odl=0.05) for i in range(4)]
    disk = ross.DiskElement.from_geometry(n=2, material=steel, width=0.07, i_d=0.05, o_d=0.28)
    rotor = ross.Rotor(shaft, [disk], [])
    fe = rj.FERotor.from_ross(rotor, **{**RUB, "rub_node": 2})
    theirs, _ = _ross_lateral_wd(rotor, 0.0)
    theirs = np.sort(theirs[theirs > 1e-6 * np.max(theirs)])
    np.testing.assert_allclose(fe.natural_frequencies(0.0)[:6], theirs[:6], rtol=1e-6)
    with pytest.raises(ValueError, match="simulate: K must be positive definite"):
        rj.simulate(fe, 0.5, revolutions=2, keep=1)


def test_speed_dependent_bearings_need_a_speed():
    """A bearing whose coefficients depend on frequency: evaluated at `speed`, as ROSS's
    own K(speed); refused without one."""
    shaft = [ross.ShaftElement(L=0.25, material=steel, n=i, idl=0, odl=0.05) for i in range(4)]
    frequency = [0.0, 1000.0]
    bearings = [
        ross.BearingElement(n=n, kxx=[1e6, 3e6], kyy=[1e6, 3e6], cxx=[0, 0], frequency=frequency)
        for n in (0, 4)
    ]
    rotor = ross.Rotor(shaft, [], bearings)
    with pytest.raises(ValueError, match="depend on speed; give speed="):
        rj.FERotor.from_ross(rotor, **RUB)
    fe = rj.FERotor.from_ross(rotor, 400.0, **RUB)
    k = np.asarray(rotor.K(400.0))
    assert fe.K[0, 0] == pytest.approx(k[0, 0], rel=1e-14)
    np.testing.assert_allclose(
        fe.natural_frequencies(400.0)[:6], _ross_lateral_wd(rotor, 400.0)[0][:6], rtol=1e-6
    )


def test_from_ross_refuses_what_it_cannot_convert():
    with pytest.raises(TypeError, match="rotor must be a ross.Rotor, got dict"):
        rj.FERotor.from_ross({}, **RUB)
    with pytest.raises(ValueError, match="speed must be one finite number"):
        rj.FERotor.from_ross(ross.rotor_example(), float("nan"), **RUB)
    with pytest.raises(ValueError, match="speed must be one finite number"):
        rj.FERotor.from_ross(ross.rotor_example(), "fast", **RUB)
    with pytest.raises(ValueError, match=r"rub_node must be in \[0, 6\]"):
        rj.FERotor.from_ross(ross.rotor_example(), **{**RUB, "rub_node": 7})


# ROSS's rub tutorial (`Rotor.run_rubbing`'s example): rotor_example_with_damping, the rub at
# shaft element 12 (its left node, 12, a disk), the unbalance at the disk node 12, 1200 rpm.
# Friction and contact damping are off: mu = 0, where ROSS's friction direction does not
# matter, and rotorjax's contact law is the radial force kc (r - delta) that ROSS computes.
TUTORIAL = dict(distance=7.95e-5, contact_stiffness=1.1e6, unbalance=5e-4, phase=-np.pi / 2)
TUTORIAL_SPEED = 1200 * 2 * np.pi / 60
TUTORIAL_REVOLUTIONS, TUTORIAL_KEEP, TUTORIAL_SAMPLES = 10, 2, 100


def _ross_rub(rotor, dt):
    """ROSS's Newmark answer at step `dt` (s): the rub node's (x, y) at rotorjax's sample
    times t = tau / n of the last `TUTORIAL_KEEP` revolutions, from rest at t = 0."""
    period = 2 * np.pi / TUTORIAL_SPEED
    t = np.arange(0.0, TUTORIAL_REVOLUTIONS * period - 0.5 * dt, dt)
    disks = [d.n for d in rotor.disk_elements]
    result = rotor.run_rubbing(
        n=12,
        distance=TUTORIAL["distance"],
        contact_stiffness=TUTORIAL["contact_stiffness"],
        contact_damping=0.0,
        friction_coeff=0.0,
        node=disks,
        unbalance_magnitude=[TUTORIAL["unbalance"], 0.0],
        unbalance_phase=[TUTORIAL["phase"], 0.0],
        speed=TUTORIAL_SPEED,
        t=t,
    )
    skip = TUTORIAL_REVOLUTIONS - TUTORIAL_KEEP
    samples = period * (skip + np.arange(TUTORIAL_KEEP * TUTORIAL_SAMPLES) / TUTORIAL_SAMPLES)
    index = np.rint(samples / dt).astype(int)
    assert np.allclose(t[index], samples, rtol=0, atol=1e-9 * dt)
    x = rotor.number_dof * 12
    return result.yout[index][:, [x, x + 1]]


def _rotorjax_rub(rotor, modes):
    fe = rj.FERotor.from_ross(
        rotor,
        TUTORIAL_SPEED,
        rub_node=12,
        delta=TUTORIAL["distance"],
        kc=TUTORIAL["contact_stiffness"],
        mu=0.0,
        imbalance={12: (TUTORIAL["unbalance"], TUTORIAL["phase"])},
        modes=modes,
    )
    response = rj.simulate(
        fe,
        speed=TUTORIAL_SPEED,
        revolutions=TUTORIAL_REVOLUTIONS,
        keep=TUTORIAL_KEEP,
        samples_per_revolution=TUTORIAL_SAMPLES,
        x0=np.zeros(fe.state_size),
        rtol=1e-10,
        atol=1e-15,
    )
    assert response.success
    return np.asarray(response.waveform)[:, [0, 2]]


@pytest.mark.slow
def test_rub_response_is_rosss_run_rubbing_as_its_newmark_step_is_refined():
    """ROSS's fixed-step Newmark scheme takes the contact force from the previous step, so
    its error falls as dt (first order). Its answers at dt = 1e-4 s and 5e-5 s are compared
    with rotorjax's (16 modes with static correction, tight tolerances, whose own error is
    far below ROSS's: docs/flexible_rotor.md) on the rub node's x, y over revolutions 9-10
    from rest. ROSS must approach rotorjax as dt is halved, at ROSS's first-order rate, and
    rotorjax's distance from ROSS's finer answer must be what ROSS's own refinement says
    that answer's error is (its change on halving dt, for a first-order scheme): a
    different physics (unbalance phase, rotation sense, force) would not shrink with dt."""
    rotor = ross.rotor_example_with_damping()
    ours = _rotorjax_rub(rotor, modes=16)
    coarse, fine = (_ross_rub(rotor, dt) for dt in (1e-4, 5e-5))

    def distance(a, b):
        return float(np.max(np.hypot(*(a - b).T))) / TUTORIAL["distance"]

    e_coarse, e_fine, change = distance(coarse, ours), distance(fine, ours), distance(coarse, fine)
    # First order: halving dt halves the error; measured 1.73 (not yet asymptotic).
    assert 1.4 < e_coarse / e_fine < 2.6
    # ROSS's error at dt = 5e-5 estimated by its own change on halving dt.
    assert e_fine < 1.5 * change


@pytest.mark.slow
def test_rotor_example_at_full_order_runs_at_the_default_step_budget():
    """ROSS's rotor_example at full order (28 DOFs) at 100 rad/s: its highest natural
    frequency, 520 times the speed, needs more than 4000 steps a revolution; the default
    budget is the model's (`FERotor.default_max_steps`), and the orbit is the one of a
    generous explicit budget (the same steps: the budget only bounds them)."""
    fe = rj.FERotor.from_ross(ross.rotor_example(), **RUB, imbalance={2: (1e-4, 0.0)})
    options = dict(speed=100.0, revolutions=4, keep=1, samples_per_revolution=16)
    response = rj.simulate(fe, **options)
    response.check()
    assert int(response.num_steps) > 4000 * 4
    assert response.max_steps == fe.default_max_steps(100.0) > 4000
    generous = rj.simulate(fe, **options, max_steps=100_000)
    np.testing.assert_array_equal(response.waveform, generous.waveform)
