"""An FE rotor's stator: its centre offset and a flexible stator (`rotorjax._model._fe._stator`),
against the independent integrator `tests/_fe_oracle.py`, closed forms and limits."""

import functools

import _fe_oracle as oracle
import numpy as np
import pytest
from test_fe_reduce import (
    DELTA,
    DISK_NODE,
    REVOLUTIONS,
    RUB,
    SAMPLES,
    _matrices,
    _rotor,
    _simulate,
    _speed,
)

import rotorjax as rj

OFFSET = (0.3 * DELTA, -0.2 * DELTA)  # m
STATOR = dict(stator_mass=2.0, stator_kx=4e7, stator_ky=6e7, stator_cx=2e3, stator_cy=1e3)


def _oracle_stator(change):
    if "stator_mass" not in change:
        return None
    return {k: change[f"stator_{k}"] for k in ("mass", "kx", "ky", "cx", "cy")}


@functools.cache
def _oracle(offset=(0.0, 0.0), stator=False):
    """The oracle's rotor, its states at `simulate`'s sample times and its crossings."""
    change = STATOR if stator else {}
    rotor = oracle.Rotor(
        *_matrices(), speed=_speed(), **RUB, offset=offset, stator=_oracle_stator(change)
    )
    tau = oracle.tau_samples(REVOLUTIONS, REVOLUTIONS, SAMPLES)
    states, crossings = oracle.integrate(rotor, oracle.static_state(rotor), tau / _speed())
    return rotor, states, crossings


@pytest.mark.slow
def test_offset_rub_matches_the_independent_integrator():
    reference, states, crossings = _oracle(offset=OFFSET)
    assert len(crossings) >= 6  # contact comes and goes
    response = _simulate(_rotor(stator_offset=OFFSET))
    # Response.poincare and the waveform keep the rub node's absolute columns.
    expected = oracle.node_columns(reference, states, DISK_NODE)
    error = np.max(np.abs(np.asarray(response.waveform) - expected))
    assert error < 1e-5 * DELTA  # the criterion; measured 4e-11 delta
    # The offset matters: the centred stator's response is far from it.
    _, centred, _ = _oracle()
    difference = np.max(np.abs(oracle.node_columns(reference, centred, DISK_NODE) - expected))
    assert difference > 1e-2 * DELTA


@pytest.mark.slow
def test_flexible_stator_rub_matches_the_independent_integrator():
    reference, states, crossings = _oracle(offset=OFFSET, stator=True)
    assert len(crossings) >= 6
    rotor = _rotor(stator_offset=OFFSET, **STATOR)
    assert rotor.state_size == 2 * rotor.M.shape[0] + 4
    response = _simulate(rotor)
    expected = oracle.node_columns(reference, states, DISK_NODE)
    assert np.max(np.abs(np.asarray(response.waveform) - expected)) < 1e-5 * DELTA  # 5e-11
    # The stator's motion, from the whole trajectory.
    moved = oracle.stator_columns(reference, states)
    stator = np.asarray(rotor.stator_output(response.states))
    assert np.max(np.abs(moved)) > 1e-2 * DELTA  # it moves
    assert np.max(np.abs(stator - moved)) < 1e-5 * DELTA  # measured 3e-10 delta
    # A rigid stator's response is far from it.
    _, rigid, _ = _oracle(offset=OFFSET)
    difference = np.max(np.abs(oracle.node_columns(reference, rigid, DISK_NODE) - expected))
    assert difference > 1e-2 * DELTA
    # Reduced (8 modes; the stator stays physical) against the oracle's full order: within
    # the reduction's error, measured 1.6e-3 delta at the rub node and 1.4e-3 delta at the
    # stator (the same reduction's error with this rigid offset stator: 1.7e-3 delta).
    reduced = _rotor(stator_offset=OFFSET, modes=8, **STATOR)
    assert reduced.state_size == 2 * reduced.coordinates + 4
    response = _simulate(reduced)
    assert np.max(np.abs(np.asarray(response.waveform) - expected)) < 3e-3 * DELTA
    stator = np.asarray(reduced.stator_output(response.states))
    assert np.max(np.abs(stator - moved)) < 3e-3 * DELTA


# --- the one-node rotor: limits, closed forms, derivatives, bad input --------------------
M1, K1, C1 = 1.0, 1e4, 20.0  # kg, N/m, N s/m
J_DELTA, J_KC, J_MU = 1e-3, 1e5, 0.05  # m, N/m


def _jeffcott(**change):
    base = dict(rub_node=0, delta=J_DELTA, kc=J_KC, mu=J_MU, imbalance={0: (1.2e-3, 0.0)})
    return rj.FERotor(M1 * np.eye(2), K1 * np.eye(2), C1 * np.eye(2), **{**base, **change})


J_OPTIONS = dict(speed=90.0, revolutions=12, keep=2, samples_per_revolution=16)


def _run(model, **options):
    return rj.simulate(model, **{**J_OPTIONS, "rtol": 1e-10, "atol": 1e-14, **options}).check()


def test_zero_offset_is_bit_equal_to_no_offset():
    a = _run(_jeffcott())
    b = _run(_jeffcott(stator_offset=(0.0, 0.0)))
    np.testing.assert_array_equal(np.asarray(a.waveform), np.asarray(b.waveform))
    np.testing.assert_array_equal(np.asarray(a.final_state), np.asarray(b.final_state))
    assert np.max(np.hypot(a.waveform[:, 0], a.waveform[:, 2])) > J_DELTA  # it rubs


def _closed_form_equilibrium(offset, compliance):
    """The static equilibrium of an isotropic one-node rotor (stiffness `K1`) against a
    stator centred at `offset`, with the stator's compliance `compliance` (m/N) in series,
    from the force balance: with w = r (cos t, sin t) the rub node's displacement from the
    stator's centre and F_N = kc (r - delta), the force f = F_N (-cos t + mu sin t,
    -sin t - mu cos t) moves the rotor by f / k and the stator by -compliance f, so
    o = -(F_N s + r) w/r + mu F_N s (sin t, -cos t), s = 1/k + compliance: a quadratic in r,
    then t from o's components. Returns (rotor's u, stator's u_s)."""
    s = 1.0 / K1 + compliance
    # (kc (r - delta) s + r)^2 + (mu kc (r - delta) s)^2 = |o|^2, the root r > delta.
    a1, a0 = J_KC * s + 1.0, -J_KC * s * J_DELTA
    b1, b0 = J_MU * J_KC * s, -J_MU * J_KC * s * J_DELTA
    roots = np.roots(
        [a1**2 + b1**2, 2 * (a1 * a0 + b1 * b0), a0**2 + b0**2 - np.dot(offset, offset)]
    )
    r = float(max(roots.real))
    force = J_KC * (r - J_DELTA)
    a, b = -(force * s + r), J_MU * force * s
    c, sn = np.array([[a, -b], [b, a]]) @ np.asarray(offset) / (a * a + b * b)
    f = force * np.array([-c + J_MU * sn, -sn - J_MU * c])
    return f / K1, -compliance * f


@pytest.mark.parametrize("stator", [False, True])
def test_equilibrium_against_an_offset_stator_is_the_closed_form(stator):
    offset = np.array([1.5 * J_DELTA, -0.8 * J_DELTA])
    change = dict(stator_mass=0.3, stator_kx=2e5, stator_ky=2e5) if stator else {}
    rotor = _jeffcott(stator_offset=offset, imbalance=None, **change)
    state, found, _ = rotor.equilibrium_solve(rj.HardContact())
    assert bool(found)
    u, u_s = _closed_form_equilibrium(offset, 1.0 / 2e5 if stator else 0.0)
    out = np.asarray(rotor.rub_output(state))
    np.testing.assert_allclose(out[[0, 2]], u, rtol=0, atol=1e-12 * J_DELTA)
    np.testing.assert_allclose(out[[1, 3]], 0.0, atol=0)
    assert np.linalg.norm(u) > 0.1 * J_DELTA  # in contact, pushed
    stator_state = np.asarray(rotor.stator_output(state))
    np.testing.assert_allclose(stator_state[[0, 2]], u_s, rtol=0, atol=1e-12 * J_DELTA)
    # And it is an equilibrium of the field: the rates vanish there.
    rates = np.asarray(rotor.vector_field(rj.HardContact(), 90.0)(0.0, state))
    scale = K1 * np.linalg.norm(u) / (M1 * 90.0**2)  # the spring's acceleration term
    assert np.max(np.abs(rates)) < 1e-10 * scale


def _stator(k, mass=0.1, zeta=0.5):
    """A stator of stiffness `k` in x and y and damping ratio `zeta` on its own."""
    c = 2.0 * zeta * np.sqrt(k * mass)
    return dict(stator_mass=mass, stator_kx=k, stator_ky=k, stator_cx=c, stator_cy=c)


@pytest.mark.slow
def test_a_stiff_light_stator_approaches_the_rigid_one():
    """The stator's deflection is f_c / k_s, a fraction kc/k_s of the penetration's force
    scale: the response differs from the rigid stator's by O(kc/k_s) of the clearance, and
    ten times stiffer is ten times closer (first order)."""
    rigid = np.asarray(_run(_jeffcott()).waveform)
    differences = []
    for ratio in (100.0, 1000.0):  # k_s / kc
        response = _run(_jeffcott(**_stator(ratio * J_KC)), max_steps=100000)
        differences.append(np.max(np.abs(np.asarray(response.waveform) - rigid)))
        assert differences[-1] < 10.0 / ratio * J_DELTA
    assert differences[0] > 1e-3 / 100.0 * J_DELTA  # the stator's compliance shows
    np.testing.assert_allclose(differences[0] / differences[1], 10.0, rtol=0.2)


def test_without_contact_the_stator_stays_at_rest():
    wide = dict(delta=100 * J_DELTA)
    rigid = _run(_jeffcott(**wide))
    flexible = _jeffcott(**wide, **_stator(1e6))
    response = _run(flexible)
    np.testing.assert_array_equal(np.asarray(flexible.stator_output(response.states)), 0.0)
    # The rotor's unbalance response, to the integrator's accuracy.
    error = np.max(np.abs(np.asarray(response.waveform) - np.asarray(rigid.waveform)))
    assert error < 1e-8 * np.max(np.abs(np.asarray(rigid.waveform)))


@pytest.mark.parametrize(
    "change, name",
    [
        (dict(stator_offset=(0.0, 0.0, 0.0)), "stator_offset"),
        (dict(stator_offset=(np.nan, 0.0)), "stator_offset"),
        (dict(stator_mass=-1.0, stator_kx=1.0, stator_ky=1.0), "stator_mass"),
        (dict(stator_mass=0.0, stator_kx=1.0, stator_ky=1.0), "stator_mass"),
        (dict(stator_mass=1.0, stator_kx=0.0, stator_ky=1.0), "stator_kx"),
        (dict(stator_mass=1.0, stator_kx=1.0), "stator_ky"),
        (dict(stator_mass=1.0, stator_kx=1.0, stator_ky=1.0, stator_cy=-1.0), "stator_cy"),
        (dict(stator_kx=1.0), "stator_mass"),
    ],
)
def test_bad_stator_input_names_the_parameter(change, name):
    with pytest.raises(ValueError, match=name) as error:
        _jeffcott(**change)
    assert error.value.name == name


@pytest.mark.slow
def test_a_stator_round_trips_through_files(tmp_path):
    pytest.importorskip("netCDF4")
    import jax
    import xarray as xr

    rotor = _jeffcott(stator_offset=(0.2 * J_DELTA, 0.1 * J_DELTA), **_stator(1e6))
    result = _run(rotor, revolutions=2, keep=1)
    loaded = rj.load(rj.save(result, tmp_path / "stator.nc"))
    assert jax.tree.structure(loaded) == jax.tree.structure(result)
    for a, b in zip(jax.tree.leaves(loaded), jax.tree.leaves(result), strict=True):
        np.testing.assert_array_equal(a, b)
    # save always writes the stator's centre, so a file without it is damaged, and refused
    # naming the entry (no reader of files older than the unreleased format).
    plain = _run(_jeffcott(), revolutions=2, keep=1)
    path = rj.save(plain, tmp_path / "plain.nc")
    with xr.open_dataset(path) as ds:
        names = [k for k in ds.variables if k.endswith(".stator_offset")]
        assert names
        old = ds.drop_vars(names).load()
    old.to_netcdf(tmp_path / "old.nc")
    with pytest.raises(rj._io.FileError, match="stator_offset is missing"):
        rj.load(tmp_path / "old.nc")


@pytest.mark.slow
def test_derivatives_in_offset_and_stator_stiffness_match_central_differences():
    import diffrax
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    base = _jeffcott(stator_offset=(0.2 * J_DELTA, -0.1 * J_DELTA), **_stator(1e6))
    weights = jnp.asarray(np.random.default_rng(1).standard_normal(base.state_size))

    def end(values, adjoint):
        offset_x, kx = values[0] * J_DELTA, values[1] * 1e6
        rotor = eqx.tree_at(
            lambda r: (r.stator_offset, r.stator_kx),
            base,
            (base.stator_offset.at[0].set(offset_x), kx),
        )
        response = rj.simulate(
            rotor,
            **{**J_OPTIONS, "revolutions": 4, "keep": 1},
            rtol=1e-11,
            atol=1e-15,
            adjoint=adjoint,
        )
        return jnp.dot(weights, response.final_state) / J_DELTA

    values = jnp.array([0.2, 1.0])
    forward = jax.jacfwd(lambda v: end(v, diffrax.ForwardMode()))(values)
    reverse = jax.grad(lambda v: end(v, diffrax.RecursiveCheckpointAdjoint()))(values)
    h = 1e-5
    central = np.array(
        [
            (
                end(values + h * e, diffrax.ForwardMode())
                - end(values - h * e, diffrax.ForwardMode())
            )
            / (2 * h)
            for e in np.eye(2)
        ]
    )
    assert np.all(np.abs(central) > 1e-3)  # both matter
    np.testing.assert_allclose(forward, central, rtol=3e-3)
    np.testing.assert_allclose(reverse, central, rtol=3e-3)


@pytest.mark.slow
def test_a_sweep_over_the_stator_stiffness_is_simulate_solves():
    base = _jeffcott(stator_offset=(0.2 * J_DELTA, 0.0), **_stator(1e6))
    options = dict(speed=90.0, revolutions=6, keep=2, rtol=1e-11, atol=1e-15)
    values = [5e5, 2e6]
    s = rj.sweep(base, "stator_kx", values, progress=False, **options).check()
    np.testing.assert_array_equal(s.params.stator_kx, values)
    for i, k in enumerate(values):
        rotor = _jeffcott(stator_offset=(0.2 * J_DELTA, 0.0), **{**_stator(1e6), "stator_kx": k})
        reference = rj.simulate(rotor, solver=rj.UnrolledTsit5(), **options).check()
        # The same solve but for the step control at the contact kink (test_fe_analyses).
        np.testing.assert_allclose(s.poincare[i], reference.poincare, rtol=0, atol=1e-5 * J_DELTA)
    assert not np.allclose(s.poincare[0], s.poincare[1], rtol=0, atol=1e-3 * J_DELTA)
    with pytest.raises(ValueError, match="stator_mass"):
        rj.sweep(base, "stator_mass", [0.0, 1.0], progress=False, **options)


def test_figures_draw_the_orbit_relative_to_the_stator_centre():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    offset = np.array([0.4 * J_DELTA, -0.3 * J_DELTA])
    response = _run(_jeffcott(stator_offset=offset))
    # Poincare points are every revolution's first sample (what the figures shift by).
    spr = response.samples_per_revolution
    np.testing.assert_array_equal(response.poincare, response.waveform[::spr])
    fig = rj.plot.orbit_figure(response)
    line = fig.axes[0].get_lines()[1]  # after the clearance circle
    np.testing.assert_allclose(line.get_xdata(), (response.ux - offset[0]) / J_DELTA, rtol=1e-14)
    np.testing.assert_allclose(line.get_ydata(), (response.uy - offset[1]) / J_DELTA, rtol=1e-14)
    plt.close(fig)
    fig = rj.plot.response_figure(response, revolutions=None)
    orbits = [
        ln for ax in fig.axes for ln in ax.get_lines() if len(ln.get_xdata()) == len(response.ux)
    ]
    expected = (response.ux - offset[0]) / J_DELTA
    assert any(np.allclose(ln.get_xdata(), expected, rtol=1e-14, atol=0) for ln in orbits)
    plt.close(fig)
