"""The modal reduction's error against full order, and the solver choice, measured.

For each rotor (the five-node beam rotor of `tests/test_fe_reduce.py`; ROSS's `rotor_example`
and `rotor_example_with_damping` where ross is installed), rubbing at a disk node from the
static deflection over `REVOLUTIONS` revolutions at a speed near the first critical, with the
clearance set to `CLEARANCE_FRACTION` of the linear unbalance response there (so that it rubs):

- the reduction table: k = 4, 8, 12, 16 modes (with the static correction) against full
  order, both Tsit5 at the same tolerances: the largest difference at the rub node over every
  kept sample, in clearances, the steps and the wall time of a second (compiled) run;
- the solver table: Tsit5 against Kvaerno5 (implicit) on full order and on 8 modes over the
  first `SOLVER_REVOLUTIONS` revolutions: steps, wall time, and the difference from
  full-order Tsit5.

Run: `python experiments/fe_reduction.py [--fast] [--out DIR]` (in an environment
with the `[ross]` extra for ROSS's two examples). Prints markdown tables
(docs/flexible_rotor_reduction.md) and writes them to DIR/fe_reduction.md when `--out` is
given; `--fast`: the beam rotor only, 1 revolution for both tables, 4 and 8 modes (a smoke test).
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

import diffrax
import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

import rotorjax as rj  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

REVOLUTIONS, SAMPLES = 10, 32
SOLVER_REVOLUTIONS = 2  # the implicit solver's steps cost far more: a shorter window
CLEARANCE_FRACTION = 0.7
MODES = (4, 8, 12, 16)
TOLERANCES = dict(rtol=1e-9, atol=1e-14)


def _beam():
    """The five-node beam rotor of the tests (disk and rub at node 1)."""
    import test_fe_reduce

    M, K, C, G = test_fe_reduce._matrices()
    return "beam rotor (5 nodes)", (M, K, C, G), 1


def _ross(name, rub_node):
    """ROSS's example `name` (lateral DOFs x, y, alpha, beta of ROSS's six a node)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import ross

    rotor = getattr(ross, name)()
    lateral = [i for i in range(rotor.M().shape[0]) if i % rotor.number_dof in (0, 1, 3, 4)]
    pick = np.ix_(lateral, lateral)
    matrices = (rotor.M()[pick], rotor.K(0)[pick], rotor.C(0)[pick], rotor.G()[pick])
    return f"ROSS {name} ({len(rotor.nodes)} nodes)", matrices, rub_node


def _linear_amplitude(matrices, speed, node, m_e):
    M, K, C, G = matrices
    force = np.zeros(M.shape[0], dtype=complex)
    force[4 * node], force[4 * node + 1] = m_e * speed**2, -1j * m_e * speed**2
    q = np.linalg.solve(K - speed**2 * M + 1j * speed * (C + speed * G), force)
    return float(np.max(np.abs(q[[4 * node, 4 * node + 1]])))


def _case(matrices, rub_node):
    """The rubbing rotor's keyword arguments and its speed."""
    probe = rj.FERotor(*matrices, rub_node=rub_node, delta=1.0, kc=0.0, mu=0.0)
    speed = 1.1 * float(probe.omega_bar)
    m_e = 1e-4
    delta = CLEARANCE_FRACTION * _linear_amplitude(matrices, speed, rub_node, m_e)
    rub = dict(rub_node=rub_node, delta=delta, kc=2e7, mu=0.1)
    return dict(**rub, imbalance={rub_node: (m_e, 0.0)}), speed


def _run(rotor, speed, solver=None, revolutions=None):
    """A second, compiled run over `revolutions` (default `REVOLUTIONS`): (response, wall
    time in s)."""
    revolutions = REVOLUTIONS if revolutions is None else revolutions
    kw = dict(
        speed=speed,
        revolutions=revolutions,
        keep=revolutions,
        samples_per_revolution=SAMPLES,
        solver=solver,
        max_steps=200000,
        **TOLERANCES,
    )
    rj.simulate(rotor, **kw)
    start = time.perf_counter()
    response = rj.simulate(rotor, **kw)
    return response, time.perf_counter() - start


def _error(response, reference, delta):
    return float(np.max(np.abs(np.asarray(response.waveform) - reference.waveform)) / delta)


def measure(title, matrices, rub_node):
    rub, speed = _case(matrices, rub_node)
    dofs = matrices[0].shape[0]
    full_rotor = rj.FERotor(*matrices, **rub)
    full, full_time = _run(full_rotor, speed)
    full.check()
    delta = rub["delta"]
    rubbing = float(np.max(np.hypot(full.waveform[:, 0], full.waveform[:, 2])) / delta)
    emit = LINES.append
    emit(f"\n### {title}: {dofs} DOFs, speed {speed:.1f} rad/s, delta {delta:.3g} m")
    emit(f"(max |u| at the rub node {rubbing:.2f} delta)\n")
    emit("| modes | coordinates | max error / delta | steps | wall (s) |")
    emit("|---|---|---|---|---|")
    emit(f"| full | {dofs} | 0 | {int(full.num_steps)} | {full_time:.2f} |")
    for k in MODES:
        if k >= dofs:
            continue
        rotor = rj.FERotor(*matrices, **rub, modes=k)
        response, wall = _run(rotor, speed)
        emit(
            f"| {k} | {rotor.coordinates} | {_error(response, full, delta):.2e} | "
            f"{int(response.num_steps)} | {wall:.2f} |"
        )
    emit(f"\nThe first {SOLVER_REVOLUTIONS} revolutions:\n")
    emit("| model | solver | steps | wall (s) | difference from full Tsit5 / delta |")
    emit("|---|---|---|---|---|")
    full, _ = _run(full_rotor, speed, revolutions=SOLVER_REVOLUTIONS)
    for label, rotor in (("full", full_rotor), ("8 modes", rj.FERotor(*matrices, **rub, modes=8))):
        for name, solver in (("Tsit5", None), ("Kvaerno5", diffrax.Kvaerno5())):
            response, wall = _run(rotor, speed, solver, SOLVER_REVOLUTIONS)
            ok = "" if bool(response.success) else f" (failed: {response.reason})"
            emit(
                f"| {label} | {name} | {int(response.num_steps)} | {wall:.2f} | "
                f"{_error(response, full, delta):.2e}{ok} |"
            )


LINES = []


def main():
    global REVOLUTIONS, SOLVER_REVOLUTIONS, MODES
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="the beam rotor, a short run")
    parser.add_argument("--out", type=Path, default=None, help="write fe_reduction.md here")
    args = parser.parse_args()
    cases = [_beam()]
    if args.fast:
        # One window for both tables: the solver table's full-order and 8-mode Tsit5 runs
        # then reuse the reduction table's compiled solves.
        REVOLUTIONS, SOLVER_REVOLUTIONS, MODES = 1, 1, (4, 8)
    else:
        try:
            cases += [_ross("rotor_example", 2), _ross("rotor_example_with_damping", 12)]
        except ImportError:
            LINES.append("(ross is not installed: the beam rotor only)")
    for case in cases:
        measure(*case)
    text = "\n".join(LINES) + "\n"
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fe_reduction.md").write_text(text)


if __name__ == "__main__":
    main()
