"""Accuracy of derivatives through the adaptive solve with the hard contact law.

d/dtheta of J = sum(P[:, 0] + P[:, 2]) / delta over the Poincare points of `revolutions`
revolutions of the Fig. 4 case (PS1, c = 4820, n = 1.54 omega_n, `HardContact()`), for
theta = mu and kc (relative: d/dlog kc), in forward mode (`jax.jvp`, `ForwardMode`) and
reverse mode (`jax.grad`, `RecursiveCheckpointAdjoint`), against central differences of the
solve at rtol 1e-12 / atol 1e-16.

Run: `PYTHONPATH=$PWD python benchmarks/hard_derivatives.py [--revolutions 5 20]
[--rtols 1e-7 1e-9 1e-11] [--params mu kc]`.
"""

import argparse
import dataclasses
import time

import diffrax
import jax
import jax.numpy as jnp

import rotorjax as rj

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
            samples_per_period=1,
            rtol=rtol,
            atol=atol,
            adjoint=adjoint,
        )
        return jnp.sum(r.poincare[:, 0] + r.poincare[:, 2]) / D, r.num_steps

    return f


def central_difference(name, revolutions, h=1e-6):
    f = objective(name, revolutions, 1e-12, 1e-16, diffrax.RecursiveCheckpointAdjoint())
    return (f(h)[0] - f(-h)[0]) / (2 * h)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--revolutions", type=int, nargs="+", default=[5, 20])
    ap.add_argument("--rtols", type=float, nargs="+", default=[1e-7, 1e-9, 1e-11])
    ap.add_argument("--params", nargs="+", default=["mu", "kc"])
    args = ap.parse_args()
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


if __name__ == "__main__":
    main()
