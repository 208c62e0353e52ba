r"""A third model costs one module: two rigid discs, each with its own rub, defined here.

`TwoDiscs` is written against the model interface (`AbstractModel`) alone, in this file,
and run through `simulate`, `sweep`, `lyapunov`, `periodic_orbit`, `identify` and
`save`/`load`, each checked against something that does not use the code under test:

- with the coupling spring at 0 (and disc 2 unforced) disc 1 is the paper's rotor,
  `RotorParams` with the same values: the waveforms agree to 1e-9 clearances;
- without contact the response is the closed-form steady state of the linear 2-node
  structure, $(K - n^2 M + i n C)\,U = m_1 e n^2 (1, 0)$;
- the linear orbit's largest Lyapunov exponent is $2\pi \max \operatorname{Re}\lambda / n$
  per revolution, $\lambda$ the eigenvalues of the linear structure;
- a period-1 orbit found by shooting is the long simulation's Poincaré point;
- `identify` recovers the rub's `kc` and `mu` that simulated the record;
- a saved result loads back bit for bit.

The model: discs $i = 1, 2$ (mass $m_i$) on isotropic springs $k_i$ and dampers $c_i$ to
the ground, coupled by a spring $k_b$ in $x$ and $y$, gravity $-g$ along $y$, the
unbalance $m_1 e n^2 (\cos nt, \sin nt)$ at disc 1, and at each disc a stator ring of
clearance $\delta_i$ with the contact law's force $F_i$ (stiffness $k_{c,i}$, friction
$\mu_i$): a `rotorjax.Rub` element each, named "rub_1" and "rub_2". In $\tau = n t$,
state $(x_1, x_1', y_1, y_1', x_2, x_2', y_2, y_2')$:

$$u_i'' = -\frac{c_i}{m_i n} u_i' - \frac{k_i u_i + k_b (u_i - u_j) - F_i}{m_i n^2}
          + [i = 1]\, e\,(\cos\tau, \sin\tau) - (0, g/n^2).$$
"""

import dataclasses
import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._model._interface import AbstractModel, Parameter

# The structure's named parameters; each rub names its own "<rub>.<field>" ("rub_1.kc").
_STRUCTURE = {
    "coupling": Parameter("coupling", unit="N/m", fit=False),
    "e": Parameter("e", unit="m", fit=False),
}


def _scalar(x):
    return jnp.asarray(x, dtype=jnp.float64)


class _TwoDiscField(eqx.Module):
    """The right-hand side in tau (module docstring) for one contact law and speed."""

    model: "TwoDiscs"
    contact: rj.AbstractContact
    speed: object
    fast_forcing: bool = eqx.field(static=True, default=False)

    def __call__(self, tau, x, args=None):
        p, n = self.model, self.speed
        structure = ((p.m_1, p.k_1, p.c_1), (p.m_2, p.k_2, p.c_2))
        discs = (x[0:4], x[4:8])
        rates = []
        for i, rub in enumerate(p.rubs):
            ux, vx, uy, vy = discs[i]
            other = discs[1 - i]
            fx, fy, _ = rub.force(rub.relative(discs[i], None), None, self.contact, n)
            m, k, c = structure[i]
            ax = -c / (m * n) * vx + (fx - k * ux - p.coupling * (ux - other[0])) / (m * n**2)
            ay = -c / (m * n) * vy + (fy - k * uy - p.coupling * (uy - other[2])) / (m * n**2)
            if i == 0:
                ax = ax + p.e * jnp.cos(tau)
                ay = ay + p.e * jnp.sin(tau)
            rates.append(jnp.stack([vx, ax, vy, ay - p.g / n**2]))
        return jnp.concatenate(rates)

    def switching(self, x):
        r"""One switching function for both rubs, the product of each rub's over its
        clearance, $g = \prod_i g_i/\delta_i$ (for the hard law $g_i = r_i - \delta_i$),
        which changes sign wherever either disc crosses its ring, and $g' = dg/d\tau$;
        None where neither rub's law has a kink."""
        g, dg, kinked = jnp.ones(()), jnp.zeros(()), False
        for i, rub in enumerate(self.model.rubs):
            part = rub.switching(rub.relative(x[4 * i : 4 * i + 4], None), self.contact)
            if part is not None:
                gi, dgi = part[0] / rub.clearance, part[1] / rub.clearance
                g, dg, kinked = g * gi, dg * gi + g * dgi, True
        return (g, dg) if kinked else None


class TwoDiscs(AbstractModel):
    """Two rigid discs on springs to the ground, coupled by a spring, each with a rub
    element (module docstring). SI units: kg, N/m, N s/m, m, m/s^2."""

    m_1: object
    k_1: object
    c_1: object
    m_2: object
    k_2: object
    c_2: object
    coupling: object
    e: object
    g: object
    rubs: tuple
    state_size = 8

    def __init__(self, m_1, k_1, c_1, m_2, k_2, c_2, coupling, e, rub_1, rub_2, g=0.0):
        """`rub_i`: disc i's rub as (delta, kc, mu): `rotorjax.Rub(i - 1, delta, kc, mu,
        name=f"rub_{i}")`, which checks them."""
        self.rubs = (rj.Rub(0, *rub_1, name="rub_1"), rj.Rub(1, *rub_2, name="rub_2"))
        for name, value in dict(coupling=coupling, e=e).items():
            _STRUCTURE[name].check("TwoDiscs", value)
        values = dict(m_1=m_1, k_1=k_1, c_1=c_1, m_2=m_2, k_2=k_2, c_2=c_2)
        values |= dict(coupling=coupling, e=e, g=g)
        for field, value in values.items():
            setattr(self, field, _scalar(value))

    @property
    def clearance(self):
        """Disc 1's clearance (m): the length the analyses measure the observed node in."""
        return self.rubs[0].clearance

    # The linear structure, for omega_bar and the references below.

    def matrices(self):
        """(M, C, K) of one direction (x or y), 2x2, NumPy."""
        m1, m2, k1, k2, c1, c2, kb = (
            float(getattr(self, f)) for f in ("m_1", "m_2", "k_1", "k_2", "c_1", "c_2", "coupling")
        )
        M = np.diag([m1, m2])
        C = np.diag([c1, c2])
        K = np.array([[k1 + kb, -kb], [-kb, k2 + kb]])
        return M, C, K

    def _stiffness(self):
        return jnp.array(
            [[self.k_1 + self.coupling, -self.coupling], [-self.coupling, self.k_2 + self.coupling]]
        )

    # AbstractModel

    def vector_field(self, contact, speed, fast_forcing=False):
        return _TwoDiscField(self, contact, _scalar(speed), fast_forcing)

    def initial_state(self):
        y = jnp.linalg.solve(self._stiffness(), -self.g * jnp.stack([self.m_1, self.m_2]))
        zero = jnp.zeros_like(y[0])
        return jnp.stack([zero, zero, y[0], zero, zero, zero, y[1], zero])

    def divergence_bound(self):
        static = jnp.abs(self.initial_state()[2])
        return jnp.maximum(100.0 * self.clearance, 10.0 * static)

    @property
    def omega_bar(self):
        # The lowest undamped natural frequency of the structure.
        M = jnp.diag(jnp.stack([self.m_1, self.m_2]))
        scale = 1.0 / jnp.sqrt(jnp.diag(M))
        a = self._stiffness() * scale[:, None] * scale[None, :]
        return jnp.sqrt(jnp.linalg.eigvalsh(a)[0])

    def output(self, states):
        return self.node_output(states, 0)

    def node_output(self, states, node):
        if node not in (0, 1):
            raise ValueError(f"TwoDiscs.node_output: node must be 0 or 1, got {node}")
        return jnp.asarray(states)[..., 4 * node : 4 * node + 4]

    @property
    def parameters(self):
        out = dict(_STRUCTURE)
        for rub in self.rubs:
            for local, parameter in rub.parameters.items():
                name = f"{rub.name}.{local}"
                out[name] = dataclasses.replace(parameter, name=name)
        return out

    def _leaf(self, name):
        """The leaf of the named parameter `name`, as a function of the model (for
        `eqx.tree_at`)."""
        if name not in self.parameters:
            raise self.unknown_parameter("parameter", name)
        if name in _STRUCTURE:
            return lambda model: getattr(model, name)
        element, _, local = name.partition(".")
        k = [rub.name for rub in self.rubs].index(element)
        return lambda model: model.rubs[k].parameter(local)

    def parameter(self, name):
        return self._leaf(name)(self)

    def with_parameters(self, values):
        parameters = self.parameters
        for name, value in values.items():
            if name not in parameters:
                raise self.unknown_parameter("with_parameters", name)
            parameters[name].check("TwoDiscs", value)
        if not values:
            return self
        leaves = [self._leaf(name) for name in values]
        new = [_scalar(value) for value in values.values()]
        return eqx.tree_at(lambda model: [leaf(model) for leaf in leaves], self, new)


# The cases. Disc 1 is the paper's symmetric rotor with 10 % damping; disc 2 is lighter and
# stiffer, so that omega_bar (the lowest natural frequency) is disc 1's when uncoupled.
M_1, K_1, E = 15.0, 2.0e6, 8.0e-5
C_1 = 2 * M_1 * math.sqrt(K_1 / M_1) * 0.1
M_2, K_2, C_2 = 10.0, 4.0e6, 1265.0
RUB_1 = (9.0e-5, 4.0e7, 0.1)  # delta (m), kc (N/m), mu
RUB_2 = (3.5e-5, 4.0e7, 0.1)
COUPLING = 5.0e5  # N/m
TIGHT = dict(rtol=1e-12, atol=1e-18)


def _two_discs(coupling=COUPLING, rub_1=RUB_1, rub_2=RUB_2, g=9.81):
    return TwoDiscs(M_1, K_1, C_1, M_2, K_2, C_2, coupling, E, rub_1, rub_2, g=g)


def _paper_rotor(g=9.81, kc=RUB_1[1]):
    """Disc 1 alone as `RotorParams` (its rub's stiffness `kc`)."""
    delta, _, mu = RUB_1
    return rj.RotorParams(
        m=M_1, kxx=K_1, kyy=K_1, kxy=0.0, c=C_1, e=E, delta=delta, mu=mu, kc=kc, g=g
    )


@pytest.fixture(scope="module")
def linear():
    """The coupled discs without contact (kc = 0 at both rubs) and without gravity."""
    return _two_discs(rub_1=(RUB_1[0], 0.0, 0.1), rub_2=(RUB_2[0], 0.0, 0.1), g=0.0)


@pytest.fixture(scope="module")
def rubbing():
    """The coupled discs at speed_ratio 1, both rubbing, on a period-1 orbit."""
    return _two_discs()


def _unbalance_response(model, speed):
    r"""The closed-form steady state of the linear structure, node by node: the complex
    amplitudes $U$ of $(K - n^2 M + i n C) U = (m_1 e n^2, 0)$, $u_x + i u_y = U e^{i\tau}$."""
    M, C, K = model.matrices()
    force = np.array([M[0, 0] * float(model.e) * speed**2, 0.0])
    return np.linalg.solve(K - speed**2 * M + 1j * speed * C, force)


def _columns(amplitude, tau):
    """$(u_x, u_x', u_y, u_y')$ of $u_x + i u_y = U e^{i\tau}$ at `tau`."""
    z = amplitude * np.exp(1j * np.asarray(tau))
    return np.stack([z.real, (1j * z).real, z.imag, (1j * z).imag], axis=-1)


def _eigenvalues(model):
    """The eigenvalues (1/s) of one direction's linear structure, first-order form."""
    M, C, K = model.matrices()
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return np.linalg.eigvals(A)


# simulate

# The paper rotor's runs at speed_ratio 1.5: one compiled simulate for every test here that
# compares against it.
PAPER_RUN = dict(revolutions=10, keep=2, samples_per_revolution=32, **TIGHT)


def test_uncoupled_disc_is_the_paper_rotor():
    """With the coupling at 0 and disc 2 unforced, disc 1 is `RotorParams` with its values:
    the same waveform in contact (speed_ratio 1.5, tight tolerances) to 1e-9 clearances,
    at the same speed (omega_bar is disc 1's)."""
    model, paper = _two_discs(coupling=0.0), _paper_rotor()
    assert float(model.omega_bar) == pytest.approx(float(paper.omega_bar), rel=1e-14)
    ours = rj.simulate(model, 1.5, **PAPER_RUN).check()
    theirs = rj.simulate(paper, 1.5, **PAPER_RUN).check()
    delta = RUB_1[0]
    assert np.max(np.hypot(theirs.ux, theirs.uy)) > 1.2 * delta  # in contact
    np.testing.assert_allclose(ours.waveform / delta, theirs.waveform / delta, rtol=0, atol=1e-9)
    # Disc 2 stays at its static deflection under gravity.
    rest = np.array([0.0, 0.0, -M_2 * 9.81 / K_2, 0.0])
    np.testing.assert_allclose(
        ours.states[:, 4:], np.broadcast_to(rest, (64, 4)), atol=1e-12 * delta
    )


@pytest.fixture(scope="module")
def linear_response(linear):
    speed = 1.5 * float(linear.omega_bar)
    return rj.simulate(linear, speed=speed, revolutions=80, keep=2, samples_per_revolution=16)


def test_linear_response_is_the_closed_form(linear, linear_response):
    """Without contact, after the transient, both discs follow the closed-form unbalance
    response (disc 2 read through `node_output`)."""
    response = linear_response.check()
    U = _unbalance_response(linear, float(response.speed))
    for node in (0, 1):
        got = linear.node_output(response.states, node)
        want = _columns(U[node], response.tau)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-8 * abs(U[node]))


# sweep


def test_a_sweep_of_the_speed_and_a_named_parameter_is_the_closed_form(linear):
    """`sweep` over a grid of the speed ratio and the model's named parameter "coupling"
    (the spring between the discs): each member's Poincaré points are the closed-form
    response at tau = 0 of its own coupling and speed (speed_ratio times omega_bar)."""
    ratios, couplings = np.array([0.8, 1.6]), np.array([0.0, 2.0e6])
    grid = {"speed_ratio": ratios, "coupling": couplings}
    result = rj.sweep(linear, grid, revolutions=80, keep=2, progress=False)
    assert np.all(result.success)
    members = np.asarray(result.params.coupling).ravel()
    speeds = np.asarray(result.speed).ravel()
    poincare = np.reshape(result.poincare, (-1, 2, 4))
    assert sorted(members) == sorted(np.repeat(couplings, 2))
    for coupling, speed, points in zip(members, speeds, poincare):
        model = linear.with_parameters({"coupling": coupling})
        assert np.min(np.abs(speed / float(model.omega_bar) - ratios)) < 1e-12
        want = _columns(_unbalance_response(model, speed)[0], 0.0)
        np.testing.assert_allclose(
            points, np.broadcast_to(want, (2, 4)), rtol=0, atol=1e-8 * abs(want).max()
        )


def test_a_sweep_of_a_rubs_named_parameter_is_the_paper_rotors():
    """`sweep` over "rub_1.kc", a parameter named by its element (not a field of the
    model): with the coupling at 0 each member is the paper rotor with that "kc", simulated
    on its own."""
    stiffnesses = np.array([2.0e7, 4.0e7])
    ours = rj.sweep(
        _two_discs(coupling=0.0),
        "rub_1.kc",
        stiffnesses,
        speed_ratio=1.5,
        revolutions=PAPER_RUN["revolutions"],
        keep=PAPER_RUN["keep"],
        progress=False,
        **TIGHT,
    )
    assert np.all(ours.success)
    delta = RUB_1[0]
    for kc, points in zip(stiffnesses, ours.poincare, strict=True):
        theirs = rj.simulate(_paper_rotor(kc=float(kc)), 1.5, **PAPER_RUN).check()
        np.testing.assert_allclose(points / delta, theirs.poincare / delta, rtol=0, atol=1e-9)


# lyapunov


def test_the_linear_orbits_largest_exponent_is_the_slowest_decay(linear):
    """Without contact the largest Lyapunov exponent of the once-per-revolution map is
    $2\\pi \\max \\operatorname{Re}\\lambda / n$ per revolution, $\\lambda$ the linear
    structure's eigenvalues: within three of its standard errors."""
    speed = 1.5 * float(linear.omega_bar)
    want = 2 * np.pi * np.max(_eigenvalues(linear).real) / speed
    exponent = rj.lyapunov(
        linear, speed=speed, revolutions=210, transient=10, tolerance_revolutions=0
    ).check()
    assert abs(float(exponent.exponent) - want) < 3 * float(exponent.stderr), (
        float(exponent.exponent),
        float(exponent.stderr),
        want,
    )


@pytest.mark.slow
def test_the_exponents_sum_to_the_damping_in_contact(rubbing):
    """The contact force does not depend on velocity, so the vector field's divergence is
    $-2 \\sum_i c_i/(m_i n)$ everywhere: the eight exponents of the rubbing orbit (both
    discs rub: `test_the_period_1_orbit_is_the_long_simulations_poincare_point`) sum to
    $-4\\pi (c_1/m_1 + c_2/m_2)/n$ per revolution."""
    speed = float(rubbing.omega_bar)
    spectrum = rj.lyapunov_spectrum(rubbing, speed=speed, revolutions=40, transient=20).check()
    want = -4 * np.pi * (C_1 / M_1 + C_2 / M_2) / speed
    assert float(np.sum(spectrum.exponents)) == pytest.approx(want, rel=1e-6)


# periodic_orbit


@pytest.mark.slow
def test_the_period_1_orbit_is_the_long_simulations_poincare_point(rubbing):
    """At speed_ratio 1 both discs rub on a period-1 orbit: shooting finds the state the
    simulation settles to after 200 revolutions."""
    orbit = rj.periodic_orbit(rubbing, 1.0, settle=50).check()
    settled = rj.simulate(rubbing, 1.0, revolutions=200, keep=1, samples_per_revolution=64)
    states = settled.check().states
    for node, delta in enumerate((RUB_1[0], RUB_2[0])):
        u = rubbing.node_output(states, node)
        assert np.max(np.hypot(u[:, 0], u[:, 2])) > delta  # both rub
    np.testing.assert_allclose(
        orbit.state / RUB_1[0], settled.final_state / RUB_1[0], rtol=0, atol=1e-8
    )
    assert np.max(np.abs(orbit.multipliers)) < 1


def test_the_linear_period_1_orbit_is_the_closed_form(linear):
    """Without contact the period-1 orbit is the closed-form response at tau = 0 and its
    Floquet multipliers are $e^{2\\pi\\lambda/n}$ (each twice: x and y)."""
    speed = 1.5 * float(linear.omega_bar)
    orbit = rj.periodic_orbit(linear, speed=speed, settle=20).check()
    U = _unbalance_response(linear, speed)
    want = np.concatenate([_columns(U[0], 0.0), _columns(U[1], 0.0)])
    np.testing.assert_allclose(orbit.state, want, rtol=0, atol=1e-9 * abs(U).max())
    multipliers = np.exp(2 * np.pi * _eigenvalues(linear) / speed)
    got = np.asarray(orbit.multipliers)
    for multiplier in multipliers:
        assert np.sum(np.abs(got - multiplier) < 1e-8) == 2, (multiplier, got)


# identify


def test_identify_refuses_a_name_that_is_not_a_parameter():
    """A fit of a name the model does not declare is refused before any work, naming the
    model's parameters (a synthetic circular record: nothing is simulated)."""
    model = _two_discs()
    speed = float(model.omega_bar)
    t = np.arange(4 * 64) * (2 * np.pi / 64) / speed
    radius = 1.2 * RUB_1[0]
    record = rj.Orbit(t, radius * np.cos(speed * t), radius * np.sin(speed * t), speed)
    with pytest.raises(ValueError, match=r"rub_1\.kc"):
        rj.identify(record, model, fit=("rub_3.kc",), progress=False)


@pytest.mark.slow
def test_identify_recovers_the_rub_it_simulated(rubbing):
    """A record of disc 1 (four revolutions of the settled period-1 rub) is fitted back from
    a guess with rub 1's kc 50 % high and mu twice the truth."""
    speed = float(rubbing.omega_bar)
    response = rj.simulate(
        rubbing,
        speed=speed,
        revolutions=150,
        keep=4,
        samples_per_revolution=32,
        rtol=1e-11,
        atol=1e-16,
    ).check()
    record = rj.Orbit(
        np.asarray(response.t), np.asarray(response.ux), np.asarray(response.uy), speed
    )
    _, kc, mu = RUB_1
    guess = rubbing.with_parameters({"rub_1.kc": 1.5 * kc, "rub_1.mu": 2 * mu})
    fit = rj.identify(
        record,
        guess,
        fit=("rub_1.kc", "rub_1.mu"),
        search="guess",
        progress=False,
        rtol=1e-10,
        atol=1e-15,
    )
    assert bool(fit.success), fit.reason
    assert float(fit.params.parameter("rub_1.kc")) == pytest.approx(kc, rel=1e-6)
    assert float(fit.params.parameter("rub_1.mu")) == pytest.approx(mu, rel=1e-6)


# save / load


def test_a_saved_response_loads_back_exactly(linear_response, tmp_path):
    """`save` then `load`: the same model (type and every leaf) and the same arrays, bit
    for bit."""
    path = rj.save(linear_response, tmp_path / "two_discs.nc")
    loaded = rj.load(path)
    assert type(loaded.params) is TwoDiscs
    for name in linear_response.params.parameters:
        assert float(loaded.params.parameter(name)) == float(linear_response.params.parameter(name))
    for field in ("tau", "waveform", "poincare", "final_state", "states", "speed"):
        np.testing.assert_array_equal(getattr(loaded, field), getattr(linear_response, field))
