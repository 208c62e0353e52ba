"""One trajectory: `rotorjax.simulate` against scipy RK45 and a compiled (numba) DOPRI5.

The paper's Fig. 4 case (symmetric parameter set 1, c = 4820 N s/m, n = 1.54 omega_n),
1500 revolutions from the static deflection at rtol 1e-9, atol 1e-13, keeping the last
40 revolutions (rotorjax with 128 waveform samples per revolution, as `simulate`'s
default). Times are after compilation (rotorjax's compile time is printed separately);
scipy's `solve_ivp(method="RK45")` integrates a few dozen revolutions and is scaled.

    python benchmarks/single.py
    python benchmarks/single.py --markdown docs/benchmarks.md   # also write its section
    python benchmarks/single.py --revolutions 500 --scipy-revolutions 20

A single trajectory is a sequential computation: rotorjax runs it on one core.
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import numpy as np  # noqa: E402
from _baselines import numba_dopri5_poincare, scipy_poincare  # noqa: E402
from _report import recorded  # noqa: E402

import rotorjax  # noqa: E402
from rotorjax import presets  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--revolutions", type=int, default=1500)
    parser.add_argument("--keep", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scipy-revolutions", type=int, default=36)
    parser.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write the output as this script's section of PATH (docs/benchmarks.md)",
    )
    args = parser.parse_args(argv)
    with recorded(args.markdown, "single", argv):
        return _benchmark(args)


def _benchmark(args) -> int:
    N, K = args.revolutions, args.keep

    params = presets.symmetric(1, c=4820.0)
    delta = float(params.delta)
    ratio = 1.54
    # The baselines' parameter vector (`_baselines.rhs`'s p), in its own fixed order.
    fields = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")
    row = [float(getattr(params, f)) for f in fields]
    p = np.array(row + [ratio * float(params.omega_bar)])
    x0 = np.asarray(rotorjax.static_state(params))
    print(
        f"rotorjax single-trajectory benchmark: Fig. 4 case, n = {ratio} omega_n, {N} "
        f"revolutions, keep {K}, rtol 1e-9, atol 1e-13; jax {jax.__version__} on "
        f"{jax.devices()[0].platform}; best of {args.repeats}"
    )

    def run(solver=None):
        response = rotorjax.simulate(params, ratio, revolutions=N, keep=K, solver=solver)
        jax.block_until_ready(response.poincare)
        return response

    start = time.perf_counter()
    run()
    first = time.perf_counter() - start
    unrolled = rotorjax.UnrolledTsit5()
    run(unrolled)
    numba_dopri5_poincare(p, x0, 2, 1)  # compile numba
    t_jax, t_nb, t_unrolled = [], [], []
    for _ in range(args.repeats):
        start = time.perf_counter()
        response = run()
        t_jax.append(time.perf_counter() - start)
        start = time.perf_counter()
        run(unrolled)
        t_unrolled.append(time.perf_counter() - start)
        start = time.perf_counter()
        nb_points, nb_acc, nb_rej = numba_dopri5_poincare(p, x0, N, K)
        t_nb.append(time.perf_counter() - start)
    response.check()
    start = time.perf_counter()
    scipy_poincare(p, x0, args.scipy_revolutions, 1, method="RK45")
    t_sp = (time.perf_counter() - start) * N / args.scipy_revolutions

    tj, tn = min(t_jax), min(t_nb)
    steps = int(response.num_steps)
    print(
        f"\n  rotorjax.simulate : {tj:8.3f} s  ({steps / N:.0f} steps/rev, "
        f"{tj / steps * 1e6:.3f} us/step; compile {max(first - tj, 0):.1f} s)"
    )
    print(f"  simulate(solver=UnrolledTsit5()): {min(t_unrolled):.3f} s (forward-only solver)")
    print(
        f"  numba DOPRI5      : {tn:8.3f} s  ({(nb_acc + nb_rej) / N:.0f} steps/rev, "
        f"{tn / (nb_acc + nb_rej) * 1e6:.3f} us/step)"
    )
    print(
        f"  scipy RK45        : {t_sp:8.1f} s  (scaled from {args.scipy_revolutions} revolutions)"
    )
    print(f"\n  rotorjax / scipy RK45 : {t_sp / tj:8.1f} x faster")
    print(f"  rotorjax / numba      : {tn / tj:8.2f} x (above 1: rotorjax faster)")
    jx = np.asarray(response.poincare)[-4:, [0, 2]] / delta
    nx = nb_points[-4:, [0, 2]] / delta
    print(f"  last Poincaré points (ux, uy)/delta, rotorjax: {np.round(jx, 5).tolist()}")
    print(f"  max |rotorjax - numba| over the last 4: {np.max(np.abs(jx - nx)):.2e} delta")
    return 0


if __name__ == "__main__":
    sys.exit(main())
