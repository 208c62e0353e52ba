"""Every sign and direction of the physics, in the default suite, against references that
do not use rotorjax: the NumPy oracles `tests/_oracle.py` (the paper's Eqs. (10)-(13)) and
`tests/_fe_oracle.py` (an FE rotor in physical time), and closed forms written out here.

Each effect is checked on its own: the vector field with the effect present minus the field
with it absent (or changed), against the same difference of the oracle, at a few random
states in and out of contact. A flipped sign doubles that difference, so it fails by the
size of the term, never by rounding. The directions a rotordynamicist knows without a model
(a counter-clockwise shaft's forward whirl, the friction opposing its surface, the stator
pushed away by the rotor) are asserted in words as well.
"""

import dataclasses
import math

import _fe_oracle
import _oracle
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj

TWO_PI = 2.0 * math.pi

# ---------------------------------------------------------------------------------------
# The paper's two-DOF rotor
# ---------------------------------------------------------------------------------------

# Cross-coupled, damped, with gravity and an imbalance: every term of Eqs. (12)-(13) is of
# a size that a flip of its sign shows at once.
PARAMS = rj.RotorParams(
    m=12.0, kxx=1.5e6, kyy=2.5e6, kxy=0.4e6, c=600.0, e=4e-5, delta=9e-5, mu=0.2, kc=4e8, g=9.81
)
SPEED = 700.0  # rad/s
PHASE = 0.9  # rad: neither 0 nor pi, so a reversed phase moves the forcing
DELTA = float(PARAMS.delta)


def _states(rng, count, delta, velocity):
    """`count` states (u_x, u_x', u_y, u_y') with radii from 0.5 to 1.4 delta (every other
    one in contact), random directions and velocities of size `velocity`."""
    radius = delta * np.where(np.arange(count) % 2 == 0, 1.05, 0.5) + delta * rng.uniform(
        0.0, 0.35, count
    )
    angle = rng.uniform(0.0, TWO_PI, count)
    vx, vy = velocity * rng.standard_normal((2, count))
    return np.stack([radius * np.cos(angle), vx, radius * np.sin(angle), vy], axis=1)


STATES = _states(np.random.default_rng(11), 8, DELTA, DELTA)
TAUS = np.random.default_rng(12).uniform(0.0, 40.0, len(STATES))


def _rotorjax_field(params, contact=rj.HardContact(), phase=0.0):
    """rotorjax's d/dtau of every state of `STATES` at `TAUS`, shape (states, 4)."""
    field = rj.VectorField(params, contact, jnp.asarray(SPEED), jnp.asarray(phase))
    return np.asarray(jax.vmap(field)(jnp.asarray(TAUS), jnp.asarray(STATES)))


def _oracle_field(params, phase=0.0, exponent=1.0):
    """The oracle's d/dtau of every state of `STATES` at `TAUS`, shape (states, 4)."""
    p = _oracle.row(params, SPEED)
    return np.stack([_oracle.rhs(t, s, p, phase, exponent) for t, s in zip(TAUS, STATES)])


def _assert_term(got, expected, what):
    """`got` is the term `expected` (nonzero) to 1e-10 of its size."""
    scale = np.abs(expected).max()
    assert scale > 0, f"{what}: the term vanishes at the test's states (a vacuous check)"
    error = np.abs(got - expected).max()
    assert error < 1e-10 * scale, f"{what}: off by {error / scale:.3g} of the term"


# Each effect, and the change of RotorParams that removes (or changes) it.
TWO_DOF_EFFECTS = {
    "support stiffness kxx": dict(kxx=3.0e6),
    "support stiffness kyy": dict(kyy=1.0e6),
    "cross-coupling kxy (Eqs. 10-11: +kxy u_y in x, +kxy u_x in y)": dict(kxy=0.0),
    "viscous damping c": dict(c=0.0),
    "gravity along -y": dict(g=0.0),
    "imbalance e (cos tau, sin tau): counter-clockwise": dict(e=0.0),
    "contact normal force kc": dict(kc=0.0),
    "Coulomb friction mu": dict(mu=0.0),
}


@pytest.mark.parametrize("effect", TWO_DOF_EFFECTS)
def test_two_dof_field_term_by_term_is_the_papers(effect):
    """Each term of Eqs. (12)-(13) (with the imbalance at phase 0.9): rotorjax's field with
    and without it, against the oracle's."""
    changed = dataclasses.replace(PARAMS, **TWO_DOF_EFFECTS[effect])
    got = _rotorjax_field(PARAMS, phase=PHASE) - _rotorjax_field(changed, phase=PHASE)
    expected = _oracle_field(PARAMS, PHASE) - _oracle_field(changed, PHASE)
    _assert_term(got, expected, effect)


def test_two_dof_imbalance_phase_and_hertz_exponent_are_the_papers():
    """The imbalance phase (the field at phase 0.9 minus at 0) and the Hertzian law's
    exponent (HertzContact(1.5) minus the linear law, kc in N/m^1.5) against the oracle's
    `phase` and `exponent`."""
    got = _rotorjax_field(PARAMS, phase=PHASE) - _rotorjax_field(PARAMS)
    _assert_term(got, _oracle_field(PARAMS, PHASE) - _oracle_field(PARAMS), "imbalance phase")
    hertz = dataclasses.replace(PARAMS, kc=float(PARAMS.kc) * (0.1 * DELTA) ** -0.5)
    got = _rotorjax_field(hertz, rj.HertzContact(exponent=1.5)) - _rotorjax_field(hertz)
    expected = _oracle_field(hertz, exponent=1.5) - _oracle_field(hertz)
    _assert_term(got, expected, "Hertz exponent 1.5")


def _closed_form_contact(state, kc, mu, delta, speed, alpha=None, radius=None):
    """The contact force (N) on the rotor at a state (m, m/s), written out from its
    definition: the normal force kc g (1 + 3/2 alpha dg/dt)_+ along -n, friction mu F_N
    along -t (t counter-clockwise), reversed where the surface velocity
    R n + (u_x v_y - u_y v_x)/r at the contact point is negative."""
    ux, uy, vx, vy = state
    r = math.hypot(ux, uy)
    g = max(r - delta, 0.0)
    rate = (ux * vx + uy * vy) / r
    normal = kc * g * (1.0 if alpha is None else max(0.0, 1.0 + 1.5 * alpha * rate))
    sigma = 1.0 if radius is None else math.copysign(1.0, radius * speed + (ux * vy - uy * vx) / r)
    n_hat, t_hat = np.array([ux, uy]) / r, np.array([-uy, ux]) / r
    return -normal * n_hat - mu * normal * sigma * t_hat


# Contact states (m, d/dtau) chosen so that each velocity-dependent effect acts: fast
# approach, fast separation (the damped force clipped to 0), slow separation, and a whirl
# backward fast enough that the contact point slips backward at R = 2e-6 m.
VELOCITY_STATES = np.array(
    [
        [1.1 * DELTA, 0.3 * DELTA, 0.0, 0.1 * DELTA],
        [1.1 * DELTA, -0.6 * DELTA, 0.0, 0.1 * DELTA],
        [0.0, 0.05 * DELTA, -1.15 * DELTA, 0.02 * DELTA],
        [0.0, -1.5 * DELTA, -1.12 * DELTA, 0.0],
    ]
)
VELOCITY_LAWS = {
    "Hunt-Crossley damping (never adhesive)": dict(alpha=30.0),
    "slip friction (reversed for backward slip)": dict(radius=2e-6),
    "damped slip friction": dict(alpha=30.0, radius=2e-6),
}


@pytest.mark.parametrize("name", VELOCITY_LAWS)
def test_velocity_dependent_laws_in_the_field_are_the_closed_form(name):
    """The damped and slip-dependent laws through the two-DOF field (which passes the
    physical velocities n u' to the law): the field minus the contact-free field is
    F_C / (m n^2), F_C written out here."""
    options = VELOCITY_LAWS[name]
    friction = rj.SlipFriction(options["radius"]) if "radius" in options else rj.Coulomb()
    law = rj.HardContact(alpha=options.get("alpha"), friction=friction)
    free = dataclasses.replace(PARAMS, kc=0.0)
    tau = jnp.asarray(0.3)
    got, expected = [], []
    for state in VELOCITY_STATES:
        with_contact = rj.VectorField(PARAMS, law, jnp.asarray(SPEED))(tau, jnp.asarray(state))
        without = rj.VectorField(free, law, jnp.asarray(SPEED))(tau, jnp.asarray(state))
        got.append(np.asarray(with_contact - without)[[1, 3]])
        physical = (state[0], state[2], SPEED * state[1], SPEED * state[3])
        force = _closed_form_contact(
            physical, float(PARAMS.kc), float(PARAMS.mu), DELTA, SPEED, **options
        )
        expected.append(force / (float(PARAMS.m) * SPEED**2))
    got, expected = np.array(got), np.array(expected)
    _assert_term(got, expected, name)
    # The cases the states were chosen for do occur.
    if "alpha" in options:
        assert np.all(expected[1] == 0.0), "fast separation: the damped force is clipped to 0"
    if "radius" in options:
        paper = _closed_form_contact(
            (0.0, VELOCITY_STATES[3, 2], SPEED * VELOCITY_STATES[3, 1], 0.0),
            float(PARAMS.kc),
            float(PARAMS.mu),
            DELTA,
            SPEED,
        )
        assert np.sign(expected[3][0]) == -np.sign(paper[0]), "backward slip reverses friction"


def test_two_dof_directions_in_words():
    """What a rotordynamicist knows without a model, through rotorjax's field: at
    u = (1.1 delta, 0) at rest the contact pushes the rotor back (-x) and its friction
    opposes the counter-clockwise surface (-y); at u = 0 gravity pulls along -y; the
    imbalance at tau = 0 and phase 0 pushes along +x, a quarter revolution later along +y."""
    rotor = dataclasses.replace(PARAMS, kxx=1e-9, kyy=1e-9, kxy=0.0, c=0.0, g=0.0, e=0.0)
    field = rj.VectorField(rotor, rj.HardContact(), jnp.asarray(SPEED))
    _, ax, _, ay = np.asarray(field(0.0, jnp.array([1.1 * DELTA, 0.0, 0.0, 0.0])))
    assert ax < 0 and ay < 0 and ay == pytest.approx(float(PARAMS.mu) * ax, rel=1e-6)
    heavy = dataclasses.replace(rotor, g=9.81)
    _, ax, _, ay = np.asarray(rj.VectorField(heavy, rj.HardContact(), SPEED)(0.0, jnp.zeros(4)))
    assert ay == pytest.approx(-9.81 / SPEED**2) and ax == 0
    unbalanced = dataclasses.replace(rotor, e=4e-5)
    field = rj.VectorField(unbalanced, rj.HardContact(), jnp.asarray(SPEED))
    _, ax, _, ay = np.asarray(field(0.0, jnp.zeros(4)))
    assert ax == pytest.approx(4e-5) and abs(ay) < 1e-20
    _, ax, _, ay = np.asarray(field(math.pi / 2, jnp.zeros(4)))
    assert ay == pytest.approx(4e-5) and abs(ax) < 1e-20


@pytest.fixture(scope="module")
def two_dof_response():
    """Three revolutions of the rubbing rotor from the default start."""
    return rj.simulate(PARAMS, speed=SPEED, revolutions=3, keep=3, samples_per_revolution=8)


def test_two_dof_simulate_from_the_static_deflection_is_the_oracles(two_dof_response):
    """`simulate` from its default start (the static deflection under gravity, along -y
    with kxy's x-part) over three revolutions, against the oracle's DOP853 from its
    `static_state`; it rubs."""
    response = two_dof_response.check()
    tau = TWO_PI * np.arange(24) / 8
    expected = _oracle.integrate(
        _oracle.row(PARAMS, SPEED), _oracle.static_state(PARAMS), tau, rtol=1e-11
    )
    waveform = np.asarray(response.waveform)
    # rtol 1e-9 over three revolutions with a rub: measured 1.3e-7 delta; bound 1e-6 delta,
    # against a flipped static deflection's 0.5 delta.
    assert np.abs(waveform - expected).max() < 1e-6 * DELTA
    assert np.hypot(expected[:, 0], expected[:, 2]).max() > DELTA


# ---------------------------------------------------------------------------------------
# The finite-element rotor
# ---------------------------------------------------------------------------------------


def _fe_matrices():
    """A two-node rotor (DOFs (x, y, alpha, beta) a node) with every coupling present: M, K
    full symmetric positive definite (tilt-translation, x-y and node-node couplings),
    C cross-coupled and not symmetric (a bearing's), G skew."""
    rng = np.random.default_rng(5)
    scale_m = np.sqrt(np.array([8.0, 8.0, 0.05, 0.05, 5.0, 5.0, 0.03, 0.03]))
    scale_k = np.sqrt(np.array([2e6, 2.5e6, 3e4, 3e4, 1.5e6, 1.2e6, 2e4, 2e4]))
    a, b = rng.standard_normal((2, 8, 8))
    M = scale_m[:, None] * (np.eye(8) + 0.1 * (a @ a.T) / 8) * scale_m[None, :]
    K = scale_k[:, None] * (np.eye(8) + 0.5 * (b @ b.T) / 8) * scale_k[None, :]
    C = 2e-4 * K + 30.0 * scale_m[:, None] * rng.standard_normal((8, 8)) * scale_m[None, :]
    g_half = rng.standard_normal((8, 8)) * scale_m[:, None] * scale_m[None, :]
    G = 0.2 * (g_half - g_half.T)
    return M, K, C, G


FE_M, FE_K, FE_C, FE_G = _fe_matrices()
FE_SPEED = 400.0  # rad/s
FE_DELTA = 1e-4
FE_RUB = dict(rub_node=1, delta=FE_DELTA, kc=1e7, mu=0.15)
FE_BASE = dict(
    M=FE_M,
    K=FE_K,
    C=FE_C,
    G=FE_G,
    **FE_RUB,
    imbalance={0: (6e-4, 0.4), 1: (3e-4, 2.0)},
    g=9.81,
    offset=(0.3 * FE_DELTA, -0.2 * FE_DELTA),
)
STATOR = dict(mass=2.0, kx=4e7, ky=6e7, cx=2e3, cy=1e3)


def _fe_models(settings):
    """rotorjax's `FERotor` and the oracle's `Rotor` of one set of `settings`."""
    s = dict(settings)
    stator = s.pop("stator", None)
    offset = s.pop("offset", (0.0, 0.0))
    flexible = {} if stator is None else {f"stator_{k}": v for k, v in stator.items()}
    model = rj.FERotor(
        s["M"],
        s["K"],
        s["C"],
        s["G"],
        stator_offset=offset,
        **flexible,
        **{k: s[k] for k in ("rub_node", "delta", "kc", "mu", "imbalance", "g")},
    )
    reference = _fe_oracle.Rotor(
        **{k: s[k] for k in ("M", "K", "C", "G")},
        **{k: s[k] for k in ("rub_node", "delta", "kc", "mu", "imbalance", "g")},
        speed=FE_SPEED,
        offset=offset,
        stator=stator,
    )
    return model, reference


def _fe_states(reference, rng, count):
    """`count` physical states (q, q_dot[, stator]) of the oracle's rotor whose rub node is
    at 0.5 to 1.4 delta from the stator's centre (every other one in contact)."""
    dofs, (x, y) = reference.dofs, reference.rub
    per_node = reference.per_node
    scale = np.tile([1.0, 1.0, 5.0, 5.0][:per_node], dofs // per_node) * FE_DELTA
    q = scale * rng.standard_normal((count, dofs))
    v = FE_SPEED * scale * rng.standard_normal((count, dofs))
    s = 0.1 * FE_DELTA * rng.standard_normal((count, 4)) * np.array([1.0, FE_SPEED, 1.0, FE_SPEED])
    relative = _states(rng, count, FE_DELTA, FE_DELTA)
    centre = reference.offset[None, :] + (s[:, [0, 2]] if reference.stator else 0.0)
    q[:, x], q[:, y] = relative[:, 0] + centre[:, 0], relative[:, 2] + centre[:, 1]
    parts = [q, v] + ([s] if reference.stator else [])
    return np.concatenate(parts, axis=1)


def _scaled(reference, values):
    """Physical (q, q_dot[, s_x, s_x_dot, s_y, s_y_dot]) -> rotorjax's tau-scaled state
    (velocities over n), or physical rates (d/dt) -> d/dtau of rotorjax's (second
    derivatives over n^2) with `values` the oracle's right-hand sides."""
    d, n = reference.dofs, reference.n
    factor = np.concatenate([np.ones(d), np.full(d, 1.0 / n)])
    if reference.stator is not None:
        factor = np.concatenate([factor, [1.0, 1.0 / n, 1.0, 1.0 / n]])
    return values * factor


def _fe_fields(settings, physical, taus, contact=rj.HardContact()):
    """(rotorjax's, the oracle's) d/dtau of rotorjax's state at `physical` states."""
    model, reference = _fe_models(settings)
    n = reference.n
    field = model.vector_field(contact, jnp.asarray(n))
    got = np.asarray(jax.vmap(field)(jnp.asarray(taus), jnp.asarray(_scaled(reference, physical))))
    rates = np.stack([reference.rhs(t / n, z) for t, z in zip(taus, physical)])
    expected = _scaled(reference, rates) / n
    return got, expected


FE_STATES = _fe_states(_fe_models(FE_BASE)[1], np.random.default_rng(21), 8)
FE_TAUS = np.random.default_rng(22).uniform(0.0, 40.0, len(FE_STATES))

FE_EFFECTS = {
    "stiffness K (tilt-translation, bearing and node couplings)": dict(K=2.0 * FE_K),
    "K's couplings alone": dict(K=np.diag(np.diag(FE_K))),
    "damping C (cross-coupled)": dict(C=None),
    "gyroscopic n G": dict(G=None),
    "gravity along -y on every mass": dict(g=0.0),
    "imbalance at node 0 (phase 0.4)": dict(imbalance={1: (3e-4, 2.0)}),
    "imbalance at node 1 (phase 2.0)": dict(imbalance={0: (6e-4, 0.4)}),
    "contact normal force at the rub node (node 1)": dict(kc=0.0),
    "Coulomb friction at the rub node": dict(mu=0.0),
    "stator offset (centre of the clearance circle)": dict(offset=(0.0, 0.0)),
}


@pytest.mark.parametrize("effect", FE_EFFECTS)
def test_fe_field_term_by_term_is_the_independent_integrators(effect):
    """Each force of the FE rotor (rub at node 1, not 0): `FERotor.vector_field` with and
    without it, against `_fe_oracle.Rotor.rhs` in physical time (M q'' + (C + n G) q' +
    K q = f_g + f_u + f_c), at random states."""
    changed = {**FE_BASE, **FE_EFFECTS[effect]}
    got, expected = _fe_fields(FE_BASE, FE_STATES, FE_TAUS)
    got_without, expected_without = _fe_fields(changed, FE_STATES, FE_TAUS)
    _assert_term(got - got_without, expected - expected_without, effect)


FE_STATOR = {**FE_BASE, "stator": STATOR}
FE_STATOR_STATES = _fe_states(_fe_models(FE_STATOR)[1], np.random.default_rng(23), 8)


def test_flexible_stator_is_pushed_by_the_reaction():
    """A flexible stator (mass on springs and dampers, the contact acting on the rotor's
    displacement relative to the stator's): the whole field against the oracle's, and the
    contact's part (kc minus kc = 0) on the rotor and, equal and opposite, on the stator."""
    got, expected = _fe_fields(FE_STATOR, FE_STATOR_STATES, FE_TAUS)
    _assert_term(got, expected, "FE rotor with a flexible stator")
    free = {**FE_STATOR, "kc": 0.0}
    got_free, expected_free = _fe_fields(free, FE_STATOR_STATES, FE_TAUS)
    _assert_term(got - got_free, expected - expected_free, "contact with a flexible stator")
    # Equal and opposite: the stator's acceleration times its mass is minus the force on
    # the rotor, which is M q'' at the rub node's x, y (over n^2).
    model, reference = _fe_models(FE_STATOR)
    d, (x, y) = reference.dofs, reference.rub
    on_rotor = (FE_M @ (got - got_free)[:, d : 2 * d].T).T[:, [x, y]]
    on_stator = STATOR["mass"] * (got - got_free)[:, [2 * d + 1, 2 * d + 3]]
    contact = np.abs(on_rotor).max(axis=1) > 0
    assert contact.sum() >= 3
    np.testing.assert_allclose(on_stator, -on_rotor, rtol=1e-9, atol=1e-12 * np.abs(on_rotor).max())


ONE_NODE = dict(
    M=np.diag([10.0, 10, 0.1, 0.1]),
    K=np.diag([1e6, 1e6, 1e4, 1e4]),
    C=1e-4 * np.diag([1e6, 1e6, 1e4, 1e4]),
    G=np.array([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0.05], [0, 0, -0.05, 0.0]]),
    rub_node=0,
    delta=FE_DELTA,
    kc=1e7,
    mu=0.1,
    imbalance={0: (1e-3, 0.7)},
    g=9.81,
)
JEFFCOTT = {
    **ONE_NODE,
    "M": 10.0 * np.eye(2),
    "K": np.array([[1e6, 2e5], [2e5, 1.5e6]]),
    "C": np.array([[100.0, 20.0], [-10.0, 120.0]]),
    "G": None,
}


@pytest.mark.parametrize("case", ["one node (x, y, alpha, beta)", "one node (x, y)"])
def test_one_node_fe_fields_are_the_independent_integrators(case):
    """The issue's one-node rotor (with a disk's G) and the 2x2 Jeffcott form, with gravity,
    an imbalance at phase 0.7 and a rub, against the oracle; and their contact and
    imbalance terms on their own."""
    settings = ONE_NODE if case.startswith("one node (x, y, alpha") else JEFFCOTT
    reference = _fe_models(settings)[1]
    states = _fe_states(reference, np.random.default_rng(31), 8)
    got, expected = _fe_fields(settings, states, FE_TAUS)
    _assert_term(got, expected, case)
    for change in (dict(kc=0.0), dict(imbalance={}), dict(g=0.0)):
        got_without, expected_without = _fe_fields({**settings, **change}, states, FE_TAUS)
        _assert_term(got - got_without, expected - expected_without, f"{case}: {change}")


def test_fe_static_start_is_the_weight_along_minus_y():
    """`FERotor.initial_state` (the default start of `simulate`) solves K q = -g M e_y: the
    oracle's `static_state`, and the rub node sags (u_y < 0)."""
    model, reference = _fe_models(FE_BASE)
    start = np.asarray(model.initial_state())
    expected = _fe_oracle.static_state(reference)
    np.testing.assert_allclose(start, expected, rtol=1e-12, atol=1e-15 * FE_DELTA)
    assert start[reference.rub[1]] < 0


@pytest.fixture(scope="module")
def fe_response():
    """Two revolutions of the two-node rotor (rub at node 1, offset stator) from rest."""
    model, _ = _fe_models(FE_BASE)
    return rj.simulate(
        model, speed=FE_SPEED, revolutions=2, keep=2, samples_per_revolution=8, rtol=1e-10
    )


def test_fe_simulate_is_the_independent_integrators(fe_response):
    """`simulate` of the FE rotor from its static deflection over two revolutions: the rub
    node's columns (the `Response`'s, d/dtau) against the oracle's DOP853 in physical time,
    and it rubs."""
    model, reference = _fe_models(FE_BASE)
    tau = _fe_oracle.tau_samples(2, 2, 8)
    states, crossings = _fe_oracle.integrate(
        reference, _fe_oracle.static_state(reference), tau / FE_SPEED
    )
    expected = _fe_oracle.node_columns(reference, states, FE_RUB["rub_node"])
    got = np.asarray(fe_response.check().waveform)
    error = np.abs(got - expected).max() / FE_DELTA
    # rtol 1e-10 over two revolutions with six contact crossings: measured 1.4e-9 delta;
    # bound 1e-6 delta (a start sagging the wrong way is off by its sag, ~0.5 delta).
    assert error < 1e-6, error
    assert len(crossings) > 0
