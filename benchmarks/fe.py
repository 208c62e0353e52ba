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
- The sweep: `rotorjax.sweep` of the 12-mode rotor over 64 speeds (0.8 to 1.6 times 1200
  rpm, from rest), against `rotorjax.sweep` of the two-DOF model (benchmarks/sweep.py's
  Fig. 4 case) over as many speeds and revolutions, both at the sweep's default rtol 1e-9,
  atol 1e-13: wall time per member-revolution after compilation, steps per revolution and
  time per member-step (`--sweep-only`: this part alone).

    python benchmarks/fe.py
    python benchmarks/fe.py --sweep-only
    python benchmarks/fe.py --markdown docs/benchmarks.md

Needs ROSS (the `[ross]` extra).
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from _report import recorded  # noqa: E402

import rotorjax  # noqa: E402
from rotorjax import presets  # noqa: E402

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


def _sweep_cost(label, model, control, values, revolutions, x0=None, repeats=3):
    """Run `rotorjax.sweep` once to compile, then `repeats` times, and print its cost (the
    fastest run: a 64-member sweep of the two-DOF model takes a few hundredths of a second,
    where one run's timing noise is large); returns (us per member-revolution, steps per
    member-revolution)."""

    def run():
        out = rotorjax.sweep(
            model, control, values, revolutions=revolutions, keep=1, x0=x0, progress=False
        )
        return out.num_steps, out.success

    _, first = _timed(run)
    walls = []
    for _ in range(repeats):
        (steps, ok), wall = _timed(run)
        walls.append(wall)
    wall = min(walls)
    members = len(values)
    steps = float(np.sum(steps))
    per = wall / (members * revolutions) * 1e6
    print(
        f"  {label:34s} {wall:7.2f} s run (fastest of {repeats}), compile "
        f"{max(first - wall, 0):5.1f} s, {per:8.1f} us per member-revolution "
        f"({int(np.sum(np.asarray(ok)))}/{members} succeeded), "
        f"{steps / (members * revolutions):4.0f} steps/rev, {wall / steps * 1e6:6.2f} us per "
        "member-step"
    )
    return per, steps / (members * revolutions)


def _sweep(args, ross_rotor):
    B, N = args.members, args.sweep_revolutions
    fe = _rotor(ross_rotor, 12)
    print(
        f"\nSweep: rotorjax.sweep, {B} speeds x {N} revolutions, rtol 1e-9, atol 1e-13 (its "
        f"defaults; run after jit, compile separately); the 12-mode FERotor over 0.8-1.6 x "
        f"1200 rpm from rest ({fe.state_size} states), the two-DOF model "
        f"(benchmarks/sweep.py's Fig. 4 case) over speed_ratio 1.3-1.8"
    )
    speeds = np.linspace(0.8, 1.6, B) * SPEED
    per_fe, steps_fe = _sweep_cost(
        "12-mode FERotor", fe, "speed", speeds, N, np.zeros(fe.state_size)
    )
    params = presets.symmetric(1, c=4820.0)
    per_2, steps_2 = _sweep_cost(
        "two-DOF RotorParams", params, "speed_ratio", np.linspace(1.3, 1.8, B), N
    )
    print(
        f"  ratio FERotor / two-DOF per member-revolution: {per_fe / per_2:.1f} (target <= 3): "
        f"{steps_fe / steps_2:.2f} x the steps times {per_fe / steps_fe / (per_2 / steps_2):.1f} x "
        "the cost per step"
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
