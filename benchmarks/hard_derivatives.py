"""Accuracy of derivatives through the adaptive solve with the hard contact law.

d/dtheta of J = sum(P[:, 0] + P[:, 2]) / delta over the Poincare points of `revolutions`
revolutions of the Fig. 4 case (PS1, c = 4820, n = 1.54 omega_n, `HardContact()`), for
theta = mu and kc (relative: d/dlog kc), in forward mode (`jax.jvp`, `ForwardMode`) and
reverse mode (`jax.grad`, `RecursiveCheckpointAdjoint`), against central differences of the
solve at rtol 1e-12 / atol 1e-16.

First, the landings of the switching step control (`rotorjax._integrate._controller.SwitchingController`)
on the same case, for its default landing cap `widest` and the former 0.5 side by side:
steps and rejections over 5 revolutions, and over the landing steps the largest ratio of the
straying of the stages at c = 1 (|g(stage) - g(end)|, stages recomputed from Tsit5's
tableau) to the gap g(end) left before the kink: below 1 the stages stay off the kink.

Run: `PYTHONPATH=$PWD python benchmarks/hard_derivatives.py [--revolutions 5 20]
[--rtols 1e-7 1e-9 1e-11] [--params mu kc] [--widest 0.5 0.1]`.
"""

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

import rotorjax as rj

sys.path.insert(0, str(Path(__file__).resolve().parent))
# The step recorder lives with the tests (benchmarks may import tests, never the reverse).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _report import recorded  # noqa: E402
from _steps import recorded_steps, stage_gaps  # noqa: E402

P = rj.presets.symmetric(1, c=4820.0)
D = float(P.delta)
# A parameter perturbation: theta -> params; mu absolute, kc relative.
PERTURB = {
    "mu": lambda p, s: dataclasses.replace(p, mu=p.mu + s),
    "kc": lambda p, s: dataclasses.replace(p, kc=p.kc * (1.0 + s)),
}


def objective(name, revolutions, rtol, atol, adjoint):
    def f(s):
        p = PERTURB[name](P, s)
        r = rj.simulate(
            p,
            1.54,
            revolutions=revolutions,
            keep=revolutions,
            samples_per_revolution=1,
            rtol=rtol,
            atol=atol,
            adjoint=adjoint,
        )
        return jnp.sum(r.poincare[:, 0] + r.poincare[:, 2]) / D, r.num_steps

    return f


def central_difference(name, revolutions, h=1e-6):
    f = objective(name, revolutions, 1e-12, 1e-16, diffrax.RecursiveCheckpointAdjoint())
    return (f(h)[0] - f(-h)[0]) / (2 * h)


def landings(widest, revolutions=5):
    """Steps, rejections, and the largest straying/gap ratio over the landing steps."""
    from rotorjax._integrate._controller import _LANDED_CLOSE, _LANDED_FAR, SwitchingController

    field = rj.VectorField(P, rj.HardContact(), 1.54 * float(P.omega_bar))
    controller = SwitchingController(
        diffrax.PIDController(rtol=1e-9, atol=1e-13), field.switching, widest=widest
    )
    x0 = rj.simulate(P, 1.54, revolutions=100, keep=1).final_state
    entries = recorded_steps(field, controller, x0, 2 * np.pi * revolutions)
    worst, steps, rejected = 0.0, 0, 0
    for t0, t1, y0, accepted, state in entries:
        steps += 1
        rejected += int(not accepted)
        if not accepted or int(np.asarray(state[1])) not in (_LANDED_FAR, _LANDED_CLOSE):
            continue
        g = stage_gaps(field, D, float(t0), float(t1), y0)
        worst = max(worst, abs(g[-2] - g[-1]) / abs(g[-1]))
    return steps, rejected, worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--revolutions", type=int, nargs="+", default=[5, 20])
    ap.add_argument("--rtols", type=float, nargs="+", default=[1e-7, 1e-9, 1e-11])
    ap.add_argument("--params", nargs="+", default=["mu", "kc"])
    ap.add_argument("--widest", type=float, nargs="+", default=[0.5, 0.1])
    ap.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write the output as this script's section of PATH",
    )
    args = ap.parse_args(argv)
    with recorded(args.markdown, "hard_derivatives", argv):
        return _run(args)


def _run(args) -> int:
    print("landings of the switching control, Fig. 4 case, 5 revolutions, rtol 1e-9:")
    for widest in args.widest:
        steps, rejected, worst = landings(widest)
        print(
            f"  widest {widest}: {steps} steps ({rejected} rejected); largest straying of "
            f"the c = 1 stages over the gap left, on the landing steps: {worst:.3f}"
        )
    for revolutions in args.revolutions:
        for name in args.params:
            cd = float(central_difference(name, revolutions))
            print(f"{name} revolutions={revolutions}: central difference (rtol 1e-12) {cd:.6e}")
            for rtol in args.rtols:
                atol = rtol * 1e-4
                t = time.perf_counter()
                fwd = objective(name, revolutions, rtol, atol, diffrax.ForwardMode())
                (_, steps), (dj, _) = jax.jvp(fwd, (0.0,), (1.0,))
                rev = objective(name, revolutions, rtol, atol, diffrax.RecursiveCheckpointAdjoint())
                gj = jax.grad(lambda s, rev=rev: rev(s)[0])(0.0)
                print(
                    f"  rtol {rtol:.0e} atol {atol:.0e}: forward {float(dj):.6e} "
                    f"(err {float(dj) / cd - 1:+.2e}), reverse {float(gj):.6e} "
                    f"(err {float(gj) / cd - 1:+.2e}), steps {int(steps)}, "
                    f"{time.perf_counter() - t:.1f} s",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
