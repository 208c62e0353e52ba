"""Identification of kc and mu from synthetic hard-law orbits: accuracy, cost, baseline.

For each case (40 revolutions, 64 samples per revolution, from kc off by a factor 2 and
mu = 0.1) this fits with `rotorjax.identify` (multiple-shooting Levenberg-Marquardt) on
noise-free data and on data with probe noise of 1 % of delta, and prints the errors, the
errors in reported standard errors, the revolutions integrated and the wall time.

`--de` also runs scipy's differential_evolution (the evolutionary approach of
Abu-Mahfouz & Banerjee 2013) on the same multiple-shooting data misfit over (kc, mu),
the window initial states held at their estimates from the data (a derivative-free
method cannot carry hundreds of state unknowns), and prints the same numbers.
`--adam` runs optax's Adam on the same loss in place of Levenberg-Marquardt.

    PYTHONPATH=. python benchmarks/identify.py [--cases ps1,asym2,asym1] [--de] [--adam]

Timings include compilation and are noisy on a shared machine.
"""

import argparse
import dataclasses
import time

import jax.numpy as jnp
import numpy as np

import rotorjax as rj
from rotorjax import _identify, presets

CASES = {
    "ps1": ("PS1 c = 4820, n = 1.54 omega_n, period 2 (Fig. 4)",
            lambda: presets.symmetric(1, c=4820.0), 1.54),
    "asym2": ("asym PS2, n = 2 omega_bar, chaotic (Fig. 13)", lambda: presets.asymmetric(2), 2.0),
    "asym1": ("asym PS1, kxy = kyy/2, n = 2 omega_bar, period 5 (Fig. 16c)",
              lambda: presets.asymmetric(1, kxy=0.5e6), 2.0),
}  # fmt: skip


def report(label, params, fit_params, stderr, revolutions, seconds):
    kc_err = float(fit_params["kc"]) / float(params.kc) - 1
    mu_err = float(fit_params["mu"]) / float(params.mu) - 1
    z = ""
    if stderr is not None:
        zk = (float(fit_params["kc"]) - float(params.kc)) / float(stderr["kc"])
        zm = (float(fit_params["mu"]) - float(params.mu)) / float(stderr["mu"])
        z = f"  (error/stderr: kc {zk:+.2f}, mu {zm:+.2f})"
    print(
        f"  {label:<24} kc {100 * kc_err:+8.3f} %  mu {100 * mu_err:+8.3f} %{z}  "
        f"{revolutions:9.0f} rev  {seconds:6.1f} s"
    )


def differential_evolution(orbit, guess, seed=0):
    from scipy.optimize import differential_evolution as de

    fit = ("kc", "mu")
    problem, z0, _, _, window_revs = _identify._shooting_problem(
        orbit, guess, fit, 0.5, 10.0, 1e-8, 1e-13, None
    )
    contact = rj.SmoothContact(width=jnp.asarray(0.002))
    n_data = problem.data.size
    evaluations = [0]

    def loss(theta):
        x = jnp.asarray(np.concatenate([theta, z0.ravel()]))
        r, ok, _ = _identify._residual(problem, x, contact)
        evaluations[0] += 1
        r = np.asarray(r)[:n_data]
        return float(r @ r) if bool(ok) else 1e30

    start = time.perf_counter()
    bounds = [(np.log(0.25), np.log(4.0)), (np.log(0.2), np.log(5.0))]  # around the guess
    result = de(loss, bounds, seed=seed, tol=1e-8, maxiter=200, polish=False)
    seconds = time.perf_counter() - start
    p = _identify._build_params(jnp.asarray(result.x), guess, fit)
    return {"kc": p.kc, "mu": p.mu}, evaluations[0] * window_revs, seconds


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", default="ps1,asym2,asym1")
    parser.add_argument("--noise", default="0,0.01")
    parser.add_argument("--de", action="store_true")
    parser.add_argument("--adam", action="store_true")
    args = parser.parse_args()
    for name in args.cases.split(","):
        title, make, ratio = CASES[name]
        params = make()
        print(f"{title}: true kc = {float(params.kc):.4g} N/m, mu = {float(params.mu):.3g}")
        guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
        for noise in (float(v) for v in args.noise.split(",")):
            orbit = rj.synthetic_orbit(
                params, ratio, revolutions=40, samples_per_rev=64, transient=300, noise=noise
            )
            fit = rj.identify(orbit, guess)
            report(
                f"LM, noise {noise:g} delta", params,
                {"kc": fit.params.kc, "mu": fit.params.mu}, fit.stderr,
                fit.simulated_revolutions, fit.wall_time,
            )  # fmt: skip
            if not bool(fit.success):
                print(f"    not converged: {fit.message}")
            if args.adam:
                import optax

                fit = rj.identify(orbit, guess, optimizer=optax.adam(1e-2), max_iterations=300)
                report(
                    f"Adam, noise {noise:g} delta", params,
                    {"kc": fit.params.kc, "mu": fit.params.mu}, fit.stderr,
                    fit.simulated_revolutions, fit.wall_time,
                )  # fmt: skip
            if args.de:
                values, revolutions, seconds = differential_evolution(orbit, guess)
                report(f"DE, noise {noise:g} delta", params, values, None, revolutions, seconds)


if __name__ == "__main__":
    main()
