"""What the analyses ask a model, answered by both models (`AbstractModel`'s questions in
place of a type test): the clearance, the eccentricity and damping ratio of the paper's
rotor against its parameter set, the start and equilibrium against `equilibrium_state`,
the refusals that name each model's state and controls, and the store's record of a model.
No integration: every check runs before one would."""

import dataclasses
import hashlib

import numpy as np
import pytest

import rotorjax as rj
import rotorjax.plot
from rotorjax._model._interface import Parameter
from rotorjax._model._rigid import as_model

P = rj.presets.symmetric(1, zeta=0.48)
M = np.diag([10.0, 10.0, 0.1, 0.1])
K = np.diag([1e6, 1e6, 1e4, 1e4])
ROTOR = rj.FERotor(M, K, 1e-4 * K, rub_node=0, delta=1e-4, kc=1e7, mu=0.1)


def test_the_paper_rotor_answers_from_its_parameter_set():
    model = as_model(P)
    assert model.public is P
    assert float(model.clearance) == float(P.delta)
    assert float(model.eccentricity) == float(P.e)
    assert float(model.damping_ratio) == pytest.approx(0.48, rel=1e-12)  # the preset's zeta
    assert model.output_is_state and model.nodes == 1 and model.observes_rub
    assert not model.has_modes
    assert model.describe() == {
        f.name: float(getattr(P, f.name)) for f in dataclasses.fields(rj.RotorParams)
    }
    assert model.observed_at(0) is model
    with pytest.raises(ValueError, match="observed_at: a RotorParams has one node"):
        model.observed_at(1)


def test_an_fe_rotor_answers_from_its_fields():
    assert ROTOR.public is ROTOR and float(ROTOR.clearance) == 1e-4
    assert ROTOR.eccentricity is None and ROTOR.damping_ratio is None
    assert not ROTOR.output_is_state and ROTOR.has_modes and ROTOR.nodes == 1
    record = ROTOR.describe()
    assert record["type"] == "FERotor" and record["delta"] == 1e-4
    assert record["M"]["sha256"] == hashlib.sha256(np.ascontiguousarray(M)).hexdigest()


def test_the_paper_rotors_equilibrium_is_equilibrium_state():
    state, found, _ = as_model(P).equilibrium_solve(rj.HardContact())
    assert bool(found)
    np.testing.assert_array_equal(state, rj.equilibrium_state(P))


def test_a_parameter_contains_its_range():
    strict = Parameter("delta", 0.0, True)
    np.testing.assert_array_equal(strict.contains([-1.0, 0.0, 1e-4, np.nan]), [0, 0, 1, 0])
    np.testing.assert_array_equal(Parameter("kc").contains([-1.0, 0.0]), [0, 1])
    assert Parameter("kxy", -np.inf).contains(-1e9)


@pytest.mark.parametrize(
    "params, words",
    [(P, r"\[ux, ux', uy, uy'\] of shape \(4,\)"), (ROTOR, r"\(q, q'\) of shape \(8,\)")],
)
def test_start_refusals_name_each_models_state(params, words):
    with pytest.raises(ValueError, match=f"x0 must be a state {words}"):
        rj.sweep(params, "speed", [100.0], revolutions=2, keep=1, x0=np.zeros(3))
    with pytest.raises(ValueError, match=f"x0 must be a state {words}"):
        rj.simulate(params, speed=100.0, revolutions=2, keep=1, x0=np.zeros(3))


def test_control_refusals_list_each_models_controls():
    with pytest.raises(ValueError, match="controls of this RotorParams: .* m, kxx, .*kxy/kyy"):
        rj.sweep(P, "spin", [1.0], speed_ratio=1.5, revolutions=2, keep=1)
    with pytest.raises(ValueError, match="continued in one of speed, speed_ratio, m, kxx"):
        rj.continuation(P, "spin", 1.0, 2.0, speed_ratio=1.5)
    with pytest.raises(ValueError, match=r"start \(c\) must be >= 0 for a RotorParams.*damping"):
        rj.continuation(P, "c", -1.0, 100.0, speed_ratio=1.5)


def test_figures_and_maps_ask_for_what_they_draw():
    with pytest.raises(TypeError, match="campbell: rotor must be an FERotor"):
        rj.plot.campbell(P, [1.0, 100.0])
    with pytest.raises(TypeError, match="gravity_threshold: params must be RotorParams"):
        rj.gravity_threshold(ROTOR)
    with pytest.raises(TypeError, match="params must be RotorParams or an FERotor, got dict"):
        rj.simulate({"m": 1.0}, speed=100.0, revolutions=2, keep=1)
