"""Files of the finite-element rotor's periodic orbits, branches and fits: `rotorjax.save`
then `rotorjax.load` gives back the result bit for bit (every leaf's value, dtype and shape,
and the tree's structure, which holds the `FERotor`'s static fields: rub node, probe node,
imbalance nodes, modes, probe nodes), for a full-order and a reduced three-node rotor."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from test_fe_analyses import _assert_same_result
from test_fe_identify import _record
from test_fe_periodic import M_E, PHASE, SPEED, _beam_rotor

import rotorjax as rj

pytest.importorskip("netCDF4")

DELTA = 2e-5  # m: the three-node rotor rubs at its disc (node 1) at SPEED
TOLERANCES = dict(rtol=1e-10, atol=1e-15)


def _round_trip(result, path):
    loaded = rj.load(rj.save(result, path))
    _assert_same_result(loaded, result)
    return loaded


def _settled(rotor):
    return rj.simulate(rotor, speed=SPEED, revolutions=40, keep=1).check().final_state


@pytest.mark.slow
def test_fe_periodic_orbit_and_branch_round_trip(tmp_path):
    rotor = _beam_rotor(DELTA)
    orbit = rj.periodic_orbit(rotor, speed=SPEED, x0=_settled(rotor), **TOLERANCES).check()
    assert float(orbit.max_radius) > 1.0  # it rubs
    loaded = _round_trip(orbit, tmp_path / "orbit.nc")
    assert loaded.params.probe_node == 0 and loaded.params.imbalance_nodes == (1,)
    assert bool(loaded.stable) == bool(orbit.stable)
    branch = rj.continuation(
        rotor, "speed", SPEED, 1.02 * SPEED, x0=orbit.state, max_points=3, **TOLERANCES
    )
    assert branch.states.shape == (3, rotor.state_size)
    loaded = _round_trip(branch, tmp_path / "branch.nc")
    assert loaded.termination == branch.termination


@pytest.mark.slow
def test_reduced_fe_periodic_orbit_round_trips_with_its_basis(tmp_path):
    full = _beam_rotor(DELTA)
    reduced = rj.FERotor(
        full.M,
        full.K,
        full.C,
        full.G,
        rub_node=1,
        delta=DELTA,
        kc=1e6,
        mu=0.1,
        imbalance={1: (M_E, PHASE)},
        probe_node=0,
        modes=2,
        probe_nodes=(0,),
    )
    orbit = rj.periodic_orbit(reduced, speed=SPEED, x0=_settled(reduced), **TOLERANCES).check()
    loaded = _round_trip(orbit, tmp_path / "reduced.nc")
    assert loaded.params.modes == 2 and loaded.params.probe_nodes == (0,)
    np.testing.assert_array_equal(loaded.params.basis, reduced.basis)


@pytest.mark.slow
def test_fe_fit_round_trips(tmp_path):
    """A fit at the bearing probe: its `params` and its `start` (both `FERotor`s) and the
    rest of the fit, bit for bit."""
    truth = _beam_rotor(DELTA)
    record = _record(truth, 0, noise=0.0)
    guess = eqx.tree_at(lambda r: (r.kc, r.mu), truth, (jnp.asarray(1.2e6), jnp.asarray(0.15)))
    fit = rj.identify(record, guess, node=0, search="guess", progress=False, **TOLERANCES)
    assert bool(fit.success), fit.reason
    loaded = _round_trip(fit, tmp_path / "fit.nc")
    assert isinstance(loaded.start, rj.FERotor) and loaded.params.probe_node == 0
    assert loaded.reason == fit.reason
