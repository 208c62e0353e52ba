"""The package-wide conventions of the public API: one vocabulary in every signature, the
same speed_ratio/speed error everywhere, max_steps as a budget per revolution in every
entry point, failures reported in the result (`success`, `reason`, `check()`), and
`_periodic` independent of `_sweep`."""

import ast
import inspect
import warnings

import numpy as np
import pytest

import rotorjax as rj
import rotorjax.plot
from rotorjax import presets

import test_layers

RATIO = 1.54
# Clearance of 1 m: the rotor never touches the stator, so every revolution costs the
# integrator about the same: measured 59-60 steps at the default tolerances (1e-9, 1e-13),
# 222 at periodic_orbit's and continuation's (1e-11, 1e-17).
LINEAR = presets.symmetric(1, c=4820.0, delta=1.0)
STEPS = 60
TIGHT_STEPS = 222

RETIRED = {"periods", "samples_per_period", "samples_per_rev", "n_periods", "exponent_periods"}


def public_callables():
    for module in (rj, rotorjax.plot, presets):
        for name in dir(module):
            obj = getattr(module, name)
            if name.startswith("_") or not callable(obj) or inspect.ismodule(obj):
                continue
            yield f"{module.__name__}.{name}", obj
            if inspect.isclass(obj):
                for method_name, method in inspect.getmembers(obj, callable):
                    if not method_name.startswith("_"):
                        yield f"{module.__name__}.{name}.{method_name}", method


def test_public_signatures_use_only_the_vocabulary():
    checked = 0
    offending = []
    for qualname, obj in public_callables():
        try:
            signature = inspect.signature(obj)
        except (TypeError, ValueError):  # builtins without a signature
            continue
        checked += 1
        offending += [f"{qualname}({p})" for p in signature.parameters if p in RETIRED]
    assert checked > 40  # the walk did reach the package (measured 130 callables)
    assert offending == []
    # And the words that replaced them are there.
    assert "revolutions" in inspect.signature(rj.simulate).parameters
    assert "samples_per_revolution" in inspect.signature(rj.simulate).parameters
    assert "exponent_revolutions" in inspect.signature(rj.classify).parameters


def _package_imports(module: str) -> set[str]:
    """The rotorjax modules that `module` (dotted, e.g. "rotorjax._analysis._periodic")
    imports, relative or absolute, by dotted module name."""
    modules = test_layers.MODULES
    # A result's `to_xarray()` hands itself to the file layer `_io` at call time; `_io`
    # imports every result type (`Sweep` too) and sits above the numerics (LAYOUT), so that
    # one call-time reference is not a dependency of the numerics and is not followed.
    tree = ast.parse(modules[module].read_text())
    delegations = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef) and node.name == "to_xarray"
        for inner in ast.walk(node)
        if isinstance(inner, ast.ImportFrom)
    }
    return {
        target for target, _ in test_layers.imports_of(module, skip=delegations) if target != module
    }


def test_periodic_does_not_depend_on_sweep():
    """Neither `_periodic` nor any module it imports, directly or not, imports `_sweep`."""
    seen, todo = set(), ["rotorjax._analysis._periodic"]
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        todo += sorted(_package_imports(module))
    # the walk follows imports
    assert "rotorjax._integrate._solve" in seen and "rotorjax._model._misc" in seen
    assert "rotorjax._batch._sweep" not in seen


SPEED_CALLS = {
    "simulate": lambda **s: rj.simulate(LINEAR, revolutions=2, keep=1, **s),
    "sweep": lambda **s: rj.sweep(LINEAR, "c", [4820.0], revolutions=2, keep=1, **s),
    "periodic_orbit": lambda **s: rj.periodic_orbit(LINEAR, **s),
    "harmonic_balance": lambda **s: rj.harmonic_balance(LINEAR, **s),
    "lyapunov": lambda **s: rj.lyapunov(LINEAR, revolutions=2, transient=1, **s),
    "lyapunov_spectrum": lambda **s: rj.lyapunov_spectrum(LINEAR, revolutions=2, transient=1, **s),
    "classify": lambda **s: rj.classify(LINEAR, revolutions=4, keep=2, **s),
    "synthetic_orbit": lambda **s: rj.synthetic_orbit(LINEAR, revolutions=2, keep=1, **s),
    "continuation": lambda **s: rj.continuation(LINEAR, "c", 4820.0, 4900.0, **s),
}


@pytest.mark.parametrize("caller", list(SPEED_CALLS))
@pytest.mark.parametrize(
    "speeds", [{}, {"speed_ratio": RATIO, "speed": 500.0}], ids=["neither", "both"]
)
def test_speed_ratio_xor_speed_error_is_the_same_everywhere(caller, speeds):
    with pytest.raises(TypeError) as error:
        SPEED_CALLS[caller](**speeds)
    assert str(error.value) == f"{caller}: {rj._model._misc.SPEED_ERROR}"


def _quiet(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return call()


# Each entry point with a budget of `max_steps` per revolution over several revolutions:
# (call, revolutions whose steps the budget must cover, steps needed per revolution).
BUDGET_CALLS = {
    "simulate": (
        lambda k: rj.simulate(LINEAR, RATIO, revolutions=10, keep=2, max_steps=k),
        10,
        STEPS,
    ),
    "sweep": (
        lambda k: rj.sweep(
            LINEAR,
            "c",
            [4820.0],
            speed_ratio=RATIO,
            revolutions=10,
            keep=2,
            max_steps=k,
            progress=False,
        ),
        10,
        STEPS,
    ),
    "lyapunov": (
        lambda k: rj.lyapunov(LINEAR, RATIO, revolutions=10, transient=5, max_steps=k),
        10,
        STEPS,
    ),
    "periodic_orbit": (
        lambda k: rj.periodic_orbit(LINEAR, RATIO, period=3, x0=np.zeros(4), max_steps=k),
        3,
        TIGHT_STEPS,
    ),
}


@pytest.mark.parametrize(
    "caller",
    [
        pytest.param(c, marks=pytest.mark.slow)
        if c in ("lyapunov", "sweep", "periodic_orbit")
        else c
        for c in BUDGET_CALLS
    ],
)
def test_max_steps_is_a_budget_per_revolution(caller):
    """Half the steps a revolution needs fails; 1.35 times them succeeds, although that
    budget is far below what all the revolutions together need (a total budget would fail)."""
    call, revolutions, needed = BUDGET_CALLS[caller]
    enough = int(1.35 * needed)
    assert enough < needed * revolutions / 2
    short = _quiet(lambda: call(needed // 2))
    assert not np.any(np.asarray(short.success))
    with pytest.raises(RuntimeError, match="max_steps"):
        short.check()
    assert call(enough).check().success.all()


@pytest.mark.slow
def test_sweep_check_names_the_failed_members():
    # Steps per revolution grow at low speed (more natural oscillations per revolution):
    # with 1.35x what n = 1.54 omega needs, n = 0.3 omega runs out.
    result = _quiet(
        lambda: rj.sweep(
            LINEAR,
            "speed_ratio",
            [RATIO, 0.3, RATIO],
            revolutions=10,
            keep=2,
            max_steps=int(1.35 * STEPS),
            progress=False,
        )
    )
    np.testing.assert_array_equal(result.success, [True, False, True])
    assert result.reason[0] == "success" and "max_steps" in result.reason[1]
    first = r"1 of 3 sweep members failed, first #1 \(speed_ratio = 0.3\)"
    with pytest.raises(RuntimeError, match=first):
        result.check()
    good = rj.sweep(
        LINEAR,
        "speed_ratio",
        [RATIO],
        revolutions=10,
        keep=2,
        max_steps=int(1.35 * STEPS),
        progress=False,
    )
    assert good.check() is good


@pytest.mark.slow
def test_simulate_reports_a_missing_equilibrium():
    # No support, no stator stiffness: nothing holds the rotor up against gravity.
    with pytest.warns(UserWarning, match="positive definite"):
        params = presets.symmetric(3, kxx=0.0, kyy=0.0, kc=0.0)
    with pytest.warns(RuntimeWarning, match="no static equilibrium"):
        response = rj.simulate(params, 1.0, revolutions=2, keep=1, x0="equilibrium")
    assert not bool(response.success) and int(response.result) == 4
    assert "no static equilibrium" in response.reason
    assert np.all(np.isnan(np.asarray(response.waveform)))
    assert np.all(np.isnan(np.asarray(response.final_state)))
    with pytest.raises(RuntimeError, match="no static equilibrium"):
        response.check()
    # Where there is one, the same call succeeds and starts there.
    ok = rj.simulate(LINEAR, RATIO, revolutions=1, keep=1, x0="equilibrium")
    np.testing.assert_allclose(ok.check().waveform[0], rj.equilibrium_state(LINEAR), rtol=1e-14)


@pytest.mark.slow
def test_sweep_reports_members_without_an_equilibrium():
    """sweep(x0="equilibrium") reports a member with no equilibrium as failed (code 4, NaN
    data), as simulate does, and runs the others from theirs."""
    params = presets.symmetric(3, kc=0.0)
    with pytest.warns(UserWarning, match="positive definite"):
        # kyy = 0: nothing holds the rotor up against gravity.
        result = rj.sweep(
            params,
            "kyy",
            [0.0, float(params.kyy)],
            speed=500.0,
            revolutions=2,
            keep=1,
            x0="equilibrium",
            progress=False,
        )
    np.testing.assert_array_equal(result.success, [False, True])
    np.testing.assert_array_equal(result.result, [4, 0])
    assert "no static equilibrium" in result.reason[0] and result.reason[1] == "success"
    assert np.all(np.isnan(np.asarray(result.poincare[0])))
    assert np.all(np.isnan(np.asarray(result.final_state[0])))
    assert result.classification[0] == "failed"
    # The member that has one starts from it: the same state as simulate from there.
    alone = rj.simulate(
        params, speed=500.0, revolutions=2, keep=1, x0="equilibrium", solver=rj.UnrolledTsit5()
    )
    np.testing.assert_allclose(
        result.final_state[1], alone.final_state, rtol=1e-9, atol=1e-9 * float(params.delta)
    )
    with pytest.raises(RuntimeError, match="first #0"):
        result.check()
