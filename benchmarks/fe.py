"""A flexible rotor's rub: ROSS's `run_rubbing` against `rotorjax.simulate`, and a speed sweep.

The case is ROSS's rub tutorial (the example of `Rotor.run_rubbing`):
`ross.rotor_example_with_damping()` (34 nodes), the rub at shaft element 12 (its left node
12, a disk) with clearance 7.95e-5 m and contact stiffness 1.1e6 N/m, contact damping 0 and
mu = 0 (where ROSS's friction direction does not matter), an unbalance of 5e-4 kg m at the
disk node 12 (phase -pi/2), 1200 rpm, 10 revolutions from rest. Accuracy is the largest
distance, over the rub node's (x, y) at 100 samples a revolution of revolutions 9 and 10,
from a reference solution, in units of the clearance delta.

- ROSS: its fixed-step Newmark scheme (the contact force from the previous step) at each
  `--ross-dt`; the first call, which compiles its numba kernel, is a short warm-up and not
  timed.
- rotorjax: `FERotor.from_ross(..., modes=k)` for each `--modes` k (and full order with
  `--full`), `simulate` at `--rtol`/`--atol`. Compile time (the first call less the second)
  and run time (the second call, after jit) are printed separately.
- The reference: rotorjax at rtol 1e-11, atol 1e-16 with `--reference-modes` modes (full
  order where 0): the explicit full-order solve is too slow for a default run here.
- The sweep: `rotorjax.sweep` of the 12-mode rotor over `--members` speeds (0.8 to 1.6
  times 1200 rpm, `--sweep-revolutions` from rest, the last Poincare point kept) on every
  JAX device (one per core, as benchmarks/sweep.py), against the numba Dormand-Prince 5(4)
  loop of the same reduced model (`_baselines.numba_dopri5_fe_sweep`: the rotor's M, K, C,
  G projected on its basis, the hard rub law and the unbalance), one speed after another
  on one core, both at the sweep's default rtol 1e-9, atol 1e-13. Each runs `--repeats`
  times after compiling, interleaved, and the fastest run counts. Printed: both times
  (wall and CPU), their ratio, steps per revolution, time per member-step, and the
  Poincare points' error on `--reference-members` members against rotorjax at rtol
  1e-12, atol 1e-16, beside the numba loop's own tight solve (that both integrate one
  model). `--sweep-only`: this part alone.

    python benchmarks/fe.py
    python benchmarks/fe.py --sweep-only --repeats 5
    python benchmarks/fe.py --markdown docs/benchmarks.md

Needs ROSS (the `[ross]` extra).
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

# One JAX device per core, as benchmarks/sweep.py (before jax is imported).
if "jax" not in sys.modules and "xla_force_host_platform_device_count" not in os.environ.get(
    "XLA_FLAGS", ""
):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "")
        + f" --xla_force_host_platform_device_count={os.cpu_count()}"
    ).strip()

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from _baselines import ReducedRotor, numba_dopri5_fe_sweep  # noqa: E402
from _report import recorded  # noqa: E402

import rotorjax  # noqa: E402

DELTA, KC, UNBALANCE, PHASE, NODE = 7.95e-5, 1.1e6, 5e-4, -math.pi / 2, 12
SPEED = 1200 * 2 * math.pi / 60
REVOLUTIONS, KEEP, SAMPLES = 10, 2, 100


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ross-dt", type=float, nargs="+", default=[1e-4, 5e-5])
    parser.add_argument("--modes", type=int, nargs="+", default=[8, 12, 16])
    parser.add_argument("--full", action="store_true", help="also time full order")
    parser.add_argument("--reference-modes", type=int, default=24)
    parser.add_argument("--rtol", type=float, default=1e-6)
    parser.add_argument("--atol", type=float, default=1e-11)
    parser.add_argument("--members", type=int, default=64)
    parser.add_argument("--sweep-revolutions", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3, help="sweep runs each, best kept")
    parser.add_argument(
        "--reference-members", type=int, default=4, help="members checked at tight tolerance"
    )
    parser.add_argument("--sweep-only", action="store_true", help="only the sweep section")
    parser.add_argument("--markdown", metavar="PATH", default=None)
    args = parser.parse_args(argv)
    with recorded(args.markdown, "fe", argv):
        return _benchmark(args)


def _rotor(ross_rotor, modes):
    return rotorjax.FERotor.from_ross(
        ross_rotor,
        SPEED,
        rub_node=NODE,
        delta=DELTA,
        kc=KC,
        mu=0.0,
        imbalance={NODE: (UNBALANCE, PHASE)},
        modes=None if modes == 0 else modes,
    )


def _simulate(fe, rtol, atol, speed=SPEED, revolutions=REVOLUTIONS, keep=KEEP):
    return rotorjax.simulate(
        fe,
        speed=speed,
        revolutions=revolutions,
        keep=keep,
        samples_per_revolution=SAMPLES,
        x0=jnp.zeros(fe.state_size),
        rtol=rtol,
        atol=atol,
        max_steps=40000 if fe.modes is None else None,
    )


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    jax.block_until_ready(out)
    return out, time.perf_counter() - start


def _ross(ross_rotor, dt, revolutions=REVOLUTIONS):
    period = 2 * math.pi / SPEED
    t = np.arange(0.0, revolutions * period - 0.5 * dt, dt)
    result = ross_rotor.run_rubbing(
        n=NODE,
        distance=DELTA,
        contact_stiffness=KC,
        contact_damping=0.0,
        friction_coeff=0.0,
        node=[d.n for d in ross_rotor.disk_elements],
        unbalance_magnitude=[UNBALANCE, 0.0],
        unbalance_phase=[PHASE, 0.0],
        speed=SPEED,
        t=t,
    )
    skip = revolutions - KEEP
    samples = period * (skip + np.arange(KEEP * SAMPLES) / SAMPLES)
    index = np.rint(samples / dt).astype(int)
    x = ross_rotor.number_dof * NODE
    return result.yout[index][:, [x, x + 1]]


def _error(xy, reference) -> float:
    return float(np.max(np.hypot(*(xy - reference).T))) / DELTA


def _xy(response):
    if not bool(response.success):
        return np.full((KEEP * SAMPLES, 2), np.nan)
    return np.asarray(response.waveform)[:, [0, 2]]


def _trajectories(args, ross_rotor):
    print(
        f"ROSS rub tutorial (rotor_example_with_damping, rub at node {NODE}, mu = 0, 1200 rpm, "
        f"{REVOLUTIONS} revolutions from rest); error = max distance of the rub node's (x, y) "
        f"over revolutions {REVOLUTIONS - KEEP + 1}-{REVOLUTIONS} from the reference, in delta"
    )
    ref_fe = _rotor(ross_rotor, args.reference_modes)
    reference, t_ref = _timed(lambda: _xy(_simulate(ref_fe, 1e-11, 1e-16)))
    label = "full order" if args.reference_modes == 0 else f"{args.reference_modes} modes"
    print(f"  reference: rotorjax {label}, rtol 1e-11, atol 1e-16 ({t_ref:.1f} s with compile)")
    _ross(ross_rotor, 5e-4, revolutions=KEEP)  # compiles ROSS's numba kernel
    ross_best = None
    print(f"\n  {'contestant':34s} {'run (s)':>9s} {'compile (s)':>12s} {'error/delta':>12s}")
    for dt in args.ross_dt:
        xy, wall = _timed(lambda dt=dt: _ross(ross_rotor, dt))
        err = _error(xy, reference)
        print(f"  {'ROSS run_rubbing dt = %g s' % dt:34s} {wall:9.2f} {'-':>12s} {err:12.3e}")
        if ross_best is None or err < ross_best[1]:
            ross_best = (wall, err, dt)
    rows = []
    for modes in ([0] if args.full else []) + list(args.modes):
        fe = _rotor(ross_rotor, modes)
        _, first = _timed(lambda fe=fe: _xy(_simulate(fe, args.rtol, args.atol)))
        xy, wall = _timed(lambda fe=fe: _xy(_simulate(fe, args.rtol, args.atol)))
        err = _error(xy, reference)
        name = f"rotorjax {'full order' if modes == 0 else f'{modes} modes'}"
        print(f"  {name:34s} {wall:9.2f} {max(first - wall, 0):12.1f} {err:12.3e}")
        rows.append((name, wall, err))
    wall, err, dt = ross_best
    print(f"\n  ROSS / rotorjax wall time (run, after jit), against ROSS at dt = {dt:g} s:")
    for name, t, e in rows:
        verdict = "equal or better accuracy" if e <= err else "WORSE accuracy"
        print(f"    {name:28s} {wall / t:8.1f} x  ({verdict}: {e:.2e} vs {err:.2e} delta)")


def _reduced(fe) -> ReducedRotor:
    """The numba loop's model: `fe`'s matrices projected on its basis with NumPy, the
    unbalance and gravity written from this script's constants (not read from rotorjax's
    projected operator), the rub node's rows of the basis."""
    T = np.asarray(fe.basis)
    dofs = T.shape[0]
    x, y = 4 * NODE, 4 * NODE + 1
    cos_load, sin_load = np.zeros(dofs), np.zeros(dofs)
    # m_e (cos(tau + phase), sin(tau + phase)) expanded in cos tau, sin tau.
    cos_load[[x, y]] = UNBALANCE * math.cos(PHASE), UNBALANCE * math.sin(PHASE)
    sin_load[[x, y]] = -UNBALANCE * math.sin(PHASE), UNBALANCE * math.cos(PHASE)
    e_y = np.zeros(dofs)
    e_y[1::4] = 1.0
    M, K, C, G = (np.asarray(a) for a in (fe.M, fe.K, fe.C, fe.G))
    return ReducedRotor(
        *(T.T @ a @ T for a in (M, K, C, G)),
        gravity=T.T @ (-float(fe.g) * M @ e_y),
        cos_load=T.T @ cos_load,
        sin_load=T.T @ sin_load,
        rub_rows=T[[x, y]],
        delta=DELTA,
        kc=KC,
        mu=0.0,
    )


def _rotorjax_sweep(fe, speeds, revolutions, rtol=1e-9, atol=1e-13):
    """(rub node's Poincare points over delta (members, 4), steps (members,))."""
    out = rotorjax.sweep(
        fe,
        "speed",
        speeds,
        revolutions=revolutions,
        keep=1,
        x0=np.zeros(fe.state_size),
        rtol=rtol,
        atol=atol,
        progress=False,
    )
    if not bool(np.all(out.success)):
        raise RuntimeError(f"rotorjax.sweep: {int(np.sum(~np.asarray(out.success)))} failed")
    return np.asarray(out.poincare)[:, -1] / DELTA, np.asarray(out.num_steps)


def _numba_sweep(fe, reduced, speeds, revolutions, rtol=1e-9, atol=1e-13):
    """As `_rotorjax_sweep`, from the numba loop (the rub node's columns by `fe.output`)."""
    points, accepted, rejected = numba_dopri5_fe_sweep(
        reduced, speeds, np.zeros(fe.state_size), revolutions, 1, rtol, atol
    )
    return np.asarray(fe.output(points[:, -1])) / DELTA, accepted + rejected


def _run(fn):
    """(fn's result, its wall time, its CPU time) (s)."""
    start, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - start, time.process_time() - cpu


def _sweep(args, ross_rotor):
    B, N = args.members, args.sweep_revolutions
    fe = _rotor(ross_rotor, 12)
    reduced = _reduced(fe)
    speeds = np.linspace(0.8, 1.6, B) * SPEED
    print(
        f"\nSweep: the 12-mode FERotor ({fe.state_size} states) over {B} speeds, 0.8-1.6 x 1200 "
        f"rpm, {N} revolutions from rest, rtol 1e-9, atol 1e-13 (the sweep's defaults), keep "
        f"the last Poincare point; rotorjax.sweep on {len(jax.devices())} device(s) against "
        "the numba DOPRI5 loop of the same reduced model on one core "
        "(_baselines.numba_dopri5_fe_sweep); run after compiling, best of "
        f"{args.repeats}, interleaved"
    )
    start = time.perf_counter()
    _rotorjax_sweep(fe, speeds, N)
    compile_jax = time.perf_counter() - start
    start = time.perf_counter()
    _numba_sweep(fe, reduced, speeds[:2], 1)
    compile_numba = time.perf_counter() - start
    jax_runs, numba_runs = [], []
    for _ in range(args.repeats):
        jax_runs.append(_run(lambda: _rotorjax_sweep(fe, speeds, N)))
        numba_runs.append(_run(lambda: _numba_sweep(fe, reduced, speeds, N)))
    (jax_points, jax_steps), t_jax, cpu_jax = min(jax_runs, key=lambda r: r[1])
    (nb_points, nb_steps), t_nb, cpu_nb = min(numba_runs, key=lambda r: r[1])

    print(
        f"\n  {'':30s} {'run (s)':>8s} {'CPU (s)':>8s} {'steps/rev':>10s} {'us/member-step':>15s}"
    )
    for name, t, cpu, steps in (
        ("rotorjax.sweep", t_jax, cpu_jax, jax_steps),
        ("numba DOPRI5 loop (1 core)", t_nb, cpu_nb, nb_steps),
    ):
        total = float(np.sum(steps))
        print(f"  {name:30s} {t:8.3f} {cpu:8.3f} {total / (B * N):10.0f} {t / total * 1e6:15.3f}")
    print(
        f"  runs (s): rotorjax {', '.join(f'{r[1]:.3f}' for r in jax_runs)}; numba "
        f"{', '.join(f'{r[1]:.3f}' for r in numba_runs)}; compile: rotorjax "
        f"{max(compile_jax - t_jax, 0):.1f} s, numba {compile_numba:.1f} s"
    )
    print(
        f"  numba / rotorjax wall time: {t_nb / t_jax:.2f} x (target >= 3; above 1: rotorjax "
        f"faster); CPU time: {cpu_nb / cpu_jax:.2f} x"
    )

    # Accuracy on a few members against a tight solve; the numba loop's tight solve is the
    # check that it integrates rotorjax's model.
    pick = np.linspace(0, B - 1, min(args.reference_members, B)).astype(int)
    tight = dict(rtol=1e-12, atol=1e-16)
    reference, _ = _rotorjax_sweep(fe, speeds[pick], N, **tight)
    nb_tight, _ = _numba_sweep(fe, reduced, speeds[pick], N, **tight)
    print(
        f"\n  Poincare points of the rub node's (u_x, u_x', u_y, u_y') over delta, {len(pick)} "
        f"members, against rotorjax at rtol {tight['rtol']:g}, atol {tight['atol']:g}:"
    )
    print(
        f"    rotorjax.sweep: {np.max(np.abs(jax_points[pick] - reference)):.2e}; numba loop: "
        f"{np.max(np.abs(nb_points[pick] - reference)):.2e}"
    )
    print(
        f"    the same model: numba loop at rtol {tight['rtol']:g} against the reference: "
        f"{np.max(np.abs(nb_tight - reference)):.2e}; at rtol 1e-9, numba against rotorjax "
        f"over all {B} members: {np.max(np.abs(nb_points - jax_points)):.2e}"
    )
    print(f"  load average at the end of the sweeps: {os.getloadavg()[0]:.1f}")


def _benchmark(args) -> int:
    try:
        import ross
    except ImportError:
        print("benchmarks/fe.py needs ROSS: pip install rotorjax[ross]")
        return 1
    print(f"jax {jax.__version__} on {jax.devices()[0].platform}, {len(jax.devices())} device(s)")
    ross_rotor = ross.rotor_example_with_damping()
    if not args.sweep_only:
        _trajectories(args, ross_rotor)
    _sweep(args, ross_rotor)
    return 0


if __name__ == "__main__":
    sys.exit(main())
