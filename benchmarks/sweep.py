"""Sweep throughput: rotorjax.sweep against scipy RK45 and a compiled (numba) DOPRI5 loop.

The same work for every contestant: B shaft speeds of the paper's Fig. 4 case (symmetric
parameter set 1, c = 4820 N s/m, n / omega_n from 1.3 to 1.8), N revolutions each from
the static deflection at rtol 1e-9, atol 1e-13, keeping the last K Poincaré points.
Reported: trajectory-revolutions per second (B N / wall time) and its ratios; also
microseconds per member-step (wall time / all steps of all members), which compares the
cost of one step but not the work (Tsit5 and DOPRI5 take different numbers of steps).

- rotorjax: `rotorjax.sweep` over all JAX devices, timed after a first call that compiles.
- scipy: `solve_ivp(method="RK45")` per member, revolution by revolution (Poincaré
  points are integration end points); a few members over fewer revolutions, scaled.
- numba: a hand-written Dormand-Prince 5(4) with PI step control compiled with numba, one
  member after another on one core (`_baselines.numba_dopri5_sweep`).

On a CPU, JAX runs one device per core only if XLA_FLAGS asks for it before jax is
imported; this script sets `--xla_force_host_platform_device_count` to the number of
cores unless XLA_FLAGS already says otherwise.

    python benchmarks/sweep.py                      # B = 256, N = 200
    python benchmarks/sweep.py --members 64 --revolutions 50 --repeats 1

The machine's other load makes single timings noisy: each contestant runs `--repeats`
times, interleaved, and the best time is reported.
"""

import argparse
import os
import sys
import time
from pathlib import Path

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
import numpy as np  # noqa: E402
from _baselines import numba_dopri5_sweep, scipy_poincare  # noqa: E402
from _report import recorded  # noqa: E402

import rotorjax  # noqa: E402
from rotorjax import presets  # noqa: E402


def _period(points: np.ndarray, tol: float = 1e-6, max_period: int = 8) -> int | None:
    """Smallest k <= max_period with x_{j+k} = x_j for the kept points (scaled by delta)."""
    for k in range(1, max_period + 1):
        if len(points) > k and np.max(np.abs(points[k:] - points[:-k])) < tol:
            return k
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--members", type=int, default=256, help="B (default %(default)s)")
    parser.add_argument("--revolutions", type=int, default=200, help="N (default %(default)s)")
    parser.add_argument("--keep", type=int, default=20, help="K (default %(default)s)")
    parser.add_argument("--chunk-size", type=int, default=None, help="rotorjax chunk size")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scipy-members", type=int, default=2)
    parser.add_argument("--scipy-revolutions", type=int, default=20)
    parser.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write the output as this script's section of PATH (docs/benchmarks.md)",
    )
    args = parser.parse_args(argv)
    with recorded(args.markdown, "sweep", argv):
        return _benchmark(args)


def _benchmark(args) -> int:
    B, N, K = args.members, args.revolutions, args.keep

    params = presets.symmetric(1, c=4820.0)
    delta = float(params.delta)
    ratios = np.linspace(1.3, 1.8, B)
    omega_n = float(params.omega_bar)
    # The baselines' parameter vector (`_baselines.rhs`'s p), in its own fixed order.
    fields = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")
    row = [float(getattr(params, f)) for f in fields]
    P = np.array([row + [r * omega_n] for r in ratios])
    x0 = np.asarray(rotorjax.static_state(params))

    print(
        f"rotorjax sweep benchmark: Fig. 4 case, B = {B} speeds in [1.3, 1.8] omega_n, "
        f"N = {N} revolutions, keep {K}, rtol 1e-9, atol 1e-13"
    )
    print(
        f"  jax {jax.__version__}, devices: {len(jax.devices())} x {jax.devices()[0].platform}, "
        f"{os.cpu_count()} cores; best of {args.repeats}"
    )

    def run_rotorjax():
        return rotorjax.sweep(
            params,
            "speed_ratio",
            ratios,
            revolutions=N,
            keep=K,
            chunk_size=args.chunk_size,
            progress=False,
        )

    start = time.perf_counter()
    run_rotorjax()  # compile
    first_call = time.perf_counter() - start
    numba_dopri5_sweep(P[:1], x0, 2, 1)  # compile numba

    jax_times, jax_cpu, nb_times, nb_cpu = [], [], [], []
    for _ in range(args.repeats):
        start, cpu = time.perf_counter(), time.process_time()
        sweep = run_rotorjax()
        jax_times.append(time.perf_counter() - start)
        jax_cpu.append(time.process_time() - cpu)
        start, cpu = time.perf_counter(), time.process_time()
        nb_points, nb_acc, nb_rej = numba_dopri5_sweep(P, x0, N, K)
        nb_times.append(time.perf_counter() - start)
        nb_cpu.append(time.process_time() - cpu)
    t_jax, t_nb = min(jax_times), min(nb_times)
    compile_time = max(first_call - t_jax, 0.0)

    sp_members = np.linspace(0, B - 1, args.scipy_members).astype(int)
    start = time.perf_counter()
    for i in sp_members:
        scipy_poincare(P[i], x0, args.scipy_revolutions, 1, method="RK45")
    t_sp = time.perf_counter() - start
    sp_rate = args.scipy_members * args.scipy_revolutions / t_sp

    assert bool(np.all(sweep.success)), "some rotorjax members failed"
    jax_steps = int(np.sum(sweep.num_steps))
    nb_steps = int(np.sum(nb_acc + nb_rej))
    jax_rate = B * N / t_jax
    nb_rate = B * N / t_nb

    print(f"\n  {'':34s} {'traj-rev/s':>12s} {'us/member-step':>15s} {'steps/rev':>10s}")
    print(
        f"  {'rotorjax.sweep':34s} {jax_rate:12.0f} {t_jax / jax_steps * 1e6:15.3f} "
        f"{jax_steps / (B * N):10.1f}"
    )
    print(
        f"  {'numba DOPRI5 loop (1 core)':34s} {nb_rate:12.0f} {t_nb / nb_steps * 1e6:15.3f} "
        f"{nb_steps / (B * N):10.1f}"
    )
    print(f"  {'scipy solve_ivp RK45 (scaled)':34s} {sp_rate:12.1f}")
    print(
        f"\n  rotorjax: {t_jax:.3f} s per sweep (best of {args.repeats}: "
        f"{', '.join(f'{t:.3f}' for t in jax_times)}; CPU time {min(jax_cpu):.3f} s), "
        f"compile {compile_time:.1f} s"
    )
    print(
        f"  numba:    {t_nb:.3f} s ({', '.join(f'{t:.3f}' for t in nb_times)}; CPU time "
        f"{min(nb_cpu):.3f} s)"
    )
    print(
        f"  scipy:    {t_sp:.2f} s for {args.scipy_members} members x "
        f"{args.scipy_revolutions} revolutions"
    )
    print(f"\n  rotorjax / scipy RK45 : {jax_rate / sp_rate:8.1f} x")
    print(f"  rotorjax / numba loop : {jax_rate / nb_rate:8.2f} x   (wall time)")
    print(
        f"  CPU time, numba / rotorjax (all cores): {min(nb_cpu) / min(jax_cpu):5.2f} x   "
        "(work per core; wall-time gain on an idle machine is this x min(cores, devices))"
    )

    # Agreement on periodic members: their attractor does not depend on the integrator.
    jax_points = np.asarray(sweep.poincare)[:, :, [0, 2]] / delta
    nb_xy = nb_points[:, :, [0, 2]] / delta
    periodic = [
        i
        for i in range(B)
        if _period(nb_xy[i]) is not None and _period(nb_xy[i]) == _period(jax_points[i])
    ]
    if periodic:
        worst = max(np.max(np.abs(jax_points[i] - nb_xy[i])) for i in periodic)
        print(
            f"\n  periodic members (period <= 8 in both): {len(periodic)} of {B}; "
            f"max |rotorjax - numba| of their Poincaré points = {worst:.2e} delta"
        )
    else:
        print("\n  no periodic members to compare (increase --revolutions)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
