"""Identification of kc and mu from synthetic hard-law orbits: accuracy, cost, baseline.

For each case (40 revolutions, 64 samples per revolution, the guess kc off by a factor 2
and mu = 0.1) and each probe noise level this prints:

- `equation error`: the closed-form start `identify` computes from the record (no
  simulation).
- `LM`: `rotorjax.identify` with its defaults (multiple-shooting Levenberg-Marquardt from
  the equation-error start, smoothing annealed 0.05 -> 0.01 -> 0.002): errors, errors in
  reported standard errors, revolutions integrated, wall time.
- `DE`: scipy's differential_evolution (the evolutionary approach of Abu-Mahfouz &
  Banerjee 2013) on the same loss, the LM's final-stage multiple-shooting loss
  1/2 |r|^2 (data misfit and joins, SmoothContact(0.002)), over (kc, mu) only: a
  derivative-free method cannot carry the hundreds of window states, so they are held
  fixed, either at their estimates from the data (what DE has on its own), or at the LM
  fit's final states (generous to DE: the loss minimum then lies at the LM's answer).
  DE gets the same start as LM: its first member is the equation-error estimate, its
  bounds a factor 2 either way around it. It stops when its population converges or
  after `--de-budget` times the LM's revolutions.
- for each method, the revolutions it integrated until its estimate (DE: its best member)
  entered an accuracy level for good (both kc and mu, against the true values), for two
  levels: the acceptance tolerance (noise-free 0.5 % / 0.5 %, noisy 2 % / 5 %) and the
  LM's final accuracy; and the ratio DE / LM. "> N" means not within the level at the
  end of N revolutions.

`--adam` adds optax's Adam (learning rate 1e-2) on the same loss, stages and start.

`--optimisers` prints instead the optimiser comparison (issue 11), per case at 1 % noise
and `--keep` revolutions, every optimiser from the same equation-error start through the
same stages: the hand-written Levenberg-Marquardt on the block-structured Jacobian (the
default: `len(fit) + 4` forward tangents per window), optax Adam (1e-2), optax L-BFGS
with its zoom line search (`optax.lbfgs()`, gradients J^T r), and optimistix's
Levenberg-Marquardt and Gauss-Newton on the same residual function (their Jacobian is
dense forward mode over every unknown: `len(fit) + 4 * windows` tangents; revolutions
counted as steps x (1 + unknowns) x the record's). Columns: errors of kc and mu,
simulated revolutions, wall time, success.

The default run's `LM` row is `identify` as a user calls it: the global start (candidates
screened in one vmap) and Levenberg-Marquardt polish; DE runs on the same loss.

    PYTHONPATH=. python benchmarks/identify.py [--cases ps1,asym2,asym1] [--noise 0,0.01]
        [--keep 40] [--no-de] [--adam] [--optimisers] [--markdown docs/benchmarks.md]

Timings include compilation and are noisy on a shared machine.
"""

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np

import rotorjax as rj
from rotorjax import presets

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import recorded  # noqa: E402

CASES = {
    "ps1": (
        "PS1 c = 4820, n = 1.54 omega_n, period 2 (Fig. 4)",
        lambda: presets.symmetric(1, c=4820.0),
        1.54,
    ),
    "asym2": ("asym PS2, n = 2 omega_bar, chaotic (Fig. 13)", lambda: presets.asymmetric(2), 2.0),
    "asym1": (
        "asym PS1, kxy = kyy/2, n = 2 omega_bar, period 5 (Fig. 16c)",
        lambda: presets.asymmetric(1, kxy=0.5e6),
        2.0,
    ),
}


def equation_error_start(orbit, guess):
    """The closed-form equation-error estimate `identify` starts from: `Fit.start` of a
    fit told to start there (`search="equation_error"`; the guess where the record gives
    no estimate), stopped after its first step."""
    fit = rj.identify(
        orbit,
        guess,
        method="shooting",
        search="equation_error",
        anneal=(),
        max_iterations=1,
        reseeds=0,
        progress=False,
    )
    return fit.start


def _scaled_params(theta, start):
    """kc and mu at log(value / start) = `theta`, the baselines' unknowns."""
    theta = jnp.asarray(theta)
    return dataclasses.replace(
        start, kc=start.kc * jnp.exp(theta[0]), mu=start.mu * jnp.exp(theta[1])
    )


def errors(params, kc, mu):
    return float(kc) / float(params.kc) - 1, float(mu) / float(params.mu) - 1


def first_reached(errs, revolutions, level):
    """Revolutions after which the estimate stays within the level: |kc err| <= level[0]
    and |mu err| <= level[1] from there to the end (None when the last one is not)."""
    hit = None
    for (ek, em), rev in zip(errs, revolutions):
        inside = abs(ek) <= level[0] and abs(em) <= level[1]
        hit = (rev if hit is None else hit) if inside else None
    return hit


def row(label, err, revolutions, seconds, z=None, note=""):
    zs = f"  z: kc {z[0]:+6.2f} mu {z[1]:+6.2f}" if z is not None else " " * 25
    rev = f"{revolutions:9.0f} rev" if revolutions is not None else " " * 13
    sec = f"{seconds:6.1f} s" if seconds is not None else " " * 8
    print(
        f"  {label:<26} kc {100 * err[0]:+9.4f} %  mu {100 * err[1]:+9.4f} %{zs}  {rev}  {sec}"
        f"{note}"
    )


def differential_evolution(params, problem, window_revs, start, z, budget, seed=0):
    """DE over log(kc/start), log(mu/start) with the window states z held fixed."""
    from scipy.optimize import differential_evolution as de

    contact = rj.SmoothContact(width=jnp.asarray(0.002))
    revs = [0.0]
    best = [np.inf, None]
    track_err, track_rev = [], []

    def loss(theta):
        x = jnp.asarray(np.concatenate([theta, np.asarray(z).ravel()]))
        r, ok = problem.residual(x, contact)
        revs[0] += window_revs
        value = 0.5 * float(np.asarray(r) @ np.asarray(r)) if bool(ok) else 1e30
        if value < best[0]:
            best[0], best[1] = value, np.array(theta)
            p = _scaled_params(theta, start)
            track_err.append(errors(params, p.kc, p.mu))
            track_rev.append(revs[0])
        return value

    def stop(intermediate_result):
        return revs[0] >= budget

    t0 = time.perf_counter()
    bound = np.log(2.0)
    result = de(
        loss,
        [(-bound, bound)] * 2,
        x0=np.zeros(2),
        seed=seed,
        tol=1e-10,
        atol=0,
        maxiter=100000,
        polish=False,
        callback=stop,
    )
    seconds = time.perf_counter() - t0
    p = _scaled_params(result.x, start)
    return errors(params, p.kc, p.mu), track_err, track_rev, revs[0], seconds


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", default="ps1,asym2,asym1")
    parser.add_argument("--noise", default="0,0.01")
    parser.add_argument("--no-de", action="store_true")
    parser.add_argument(
        "--de-budget",
        type=float,
        default=12.0,
        help="DE revolutions at most, as a multiple of the LM's",
    )
    parser.add_argument("--adam", action="store_true")
    parser.add_argument("--optimisers", action="store_true")
    parser.add_argument("--keep", type=int, default=40)
    parser.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write the output as this script's section of PATH (docs/benchmarks.md)",
    )
    args = parser.parse_args()
    with recorded(
        args.markdown,
        "identify" if not args.optimisers else "identify-optimisers",
        script="identify",
    ):
        _optimisers(args) if args.optimisers else _benchmark(args)


def _optimistix_fit(orbit, start, solver):
    """optimistix least squares through the same stages from the equation-error start."""
    import optimistix as optx

    fit = ("kc", "mu")
    t0 = time.perf_counter()
    # `identify`'s own multiple-shooting residual, with its default settings.
    problem = rj.multiple_shooting(orbit, start, fit)
    window_revs = problem.window_revolutions
    x = problem.x0
    revolutions, ok = 0.0, True
    for width in (0.05, 0.01, 0.002):
        contact = rj.SmoothContact(width=jnp.asarray(width))

        def fn(x, args, contact=contact):
            return problem.residual(x, contact)[0]

        sol = optx.least_squares(fn, solver, x, max_steps=100, throw=False)
        x = sol.value
        steps = int(sol.stats["num_steps"])
        revolutions += steps * (1 + x.size) * window_revs
        ok = ok and sol.result == optx.RESULTS.successful
    p = _scaled_params(x[:2], start)
    return p, revolutions, time.perf_counter() - t0, ok


def _optimisers(args):
    import optax
    import optimistix as optx

    print(
        "optimiser comparison: same start (equation error), stages 0.05 -> 0.01 -> 0.002, "
        f"1 % noise, {args.keep} revolutions at 64 samples"
    )
    for name in args.cases.split(","):
        title, make, ratio = CASES[name]
        params = make()
        orbit = rj.synthetic_orbit(
            params,
            ratio,
            revolutions=300 + args.keep,
            keep=args.keep,
            samples_per_revolution=64,
            noise=0.01,
        )
        guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
        print(f"\n{title}")
        runs = {
            "LM (rotorjax, block Jacobian)": {},
            "optax adam(1e-2)": {"optimizer": optax.adam(1e-2), "max_iterations": 300},
            "optax lbfgs (zoom line search)": {"optimizer": optax.lbfgs()},
        }
        for label, kw in runs.items():
            fit = rj.identify(orbit, guess, search="equation_error", progress=False, **kw)
            row(
                label,
                errors(params, fit.params.kc, fit.params.mu),
                fit.simulated_revolutions,
                fit.wall_time,
                note="" if bool(fit.success) else "  NOT a success",
            )
        start = equation_error_start(orbit, guess)
        for label, solver in (
            ("optimistix LevenbergMarquardt", optx.LevenbergMarquardt(rtol=1e-8, atol=1e-8)),
            ("optimistix GaussNewton", optx.GaussNewton(rtol=1e-8, atol=1e-8)),
        ):
            p, revolutions, seconds, ok = _optimistix_fit(orbit, start, solver)
            row(
                label,
                errors(params, p.kc, p.mu),
                revolutions,
                seconds,
                note="" if ok else "  not converged",
            )


def _benchmark(args):
    summary = []
    for name in args.cases.split(","):
        title, make, ratio = CASES[name]
        params = make()
        print(f"\n{title}: true kc = {float(params.kc):.4g} N/m, mu = {float(params.mu):.3g}")
        guess = dataclasses.replace(params, kc=2 * params.kc, mu=0.1)
        for noise in (float(v) for v in args.noise.split(",")):
            orbit = rj.synthetic_orbit(
                params,
                ratio,
                revolutions=300 + args.keep,
                keep=args.keep,
                samples_per_revolution=64,
                noise=noise,
            )
            tolerance = (0.005, 0.005) if noise == 0 else (0.02, 0.05)
            print(
                f" noise {noise:g} delta (acceptance: kc {100 * tolerance[0]:g} %, "
                f"mu {100 * tolerance[1]:g} %)"
            )
            fit = rj.identify(orbit, guess, progress=False)
            start = equation_error_start(orbit, guess)
            row("equation error (start)", errors(params, start.kc, start.mu), 0, None)
            err = errors(params, fit.params.kc, fit.params.mu)
            z = [
                (float(getattr(fit.params, f)) - float(getattr(params, f))) / float(fit.stderr[f])
                for f in ("kc", "mu")
            ]
            ok = abs(err[0]) <= tolerance[0] and abs(err[1]) <= tolerance[1]
            if noise > 0:  # the truth within about 3 reported standard errors
                ok = ok and max(abs(v) for v in z) <= 3.5
            row(
                "global start + LM",
                err,
                fit.simulated_revolutions,
                fit.wall_time,
                z,
                "" if bool(fit.success) else f"  NOT a success: {fit.reason}",
            )
            lm_errs = [errors(params, *v) for v in np.asarray(fit.value_history)]
            lm_revs = list(np.asarray(fit.revolution_history))
            # LM's final accuracy, as a level the others are asked to reach.
            final = (max(abs(err[0]), 1e-6), max(abs(err[1]), 1e-6))
            levels = {"acceptance": tolerance, "LM final": final}
            reached = {"LM": {k: first_reached(lm_errs, lm_revs, v) for k, v in levels.items()}}
            totals = {"LM": fit.simulated_revolutions}
            if args.adam:
                import optax

                adam = rj.identify(
                    orbit, guess, optimizer=optax.adam(1e-2), max_iterations=300, progress=False
                )
                row(
                    "Adam",
                    errors(params, adam.params.kc, adam.params.mu),
                    adam.simulated_revolutions,
                    adam.wall_time,
                )
                a_errs = [errors(params, *v) for v in np.asarray(adam.value_history)]
                a_revs = list(np.asarray(adam.revolution_history))
                reached["Adam"] = {k: first_reached(a_errs, a_revs, v) for k, v in levels.items()}
                totals["Adam"] = adam.simulated_revolutions
            if not args.no_de:
                # The DE baselines minimise `identify`'s residual at fixed window states.
                problem = rj.multiple_shooting(orbit, start, ("kc", "mu"))
                window_revs = problem.window_revolutions
                z_data = np.asarray(problem.x0[2:]).reshape(-1, 4)
                budget = args.de_budget * fit.simulated_revolutions
                z_fit = np.asarray(fit.window_states) / float(params.delta)
                runs = [("DE, states from data", z_data)]
                # A periodic (steady-state) fit has one orbit state, not one a window.
                if z_fit.shape == z_data.shape:
                    runs.append(("DE, states from LM fit", z_fit))
                else:
                    print(f"  (DE from the LM fit's states: not run, the fit is {fit.method})")
                for label, states in runs:
                    de_err, errs, revs, total, seconds = differential_evolution(
                        params, problem, window_revs, start, states, budget
                    )
                    row(label, de_err, total, seconds)
                    reached[label] = {k: first_reached(errs, revs, v) for k, v in levels.items()}
                    totals[label] = total
            start_err = errors(params, start.kc, start.mu)
            for level, value in levels.items():
                lm = reached["LM"][level]
                if abs(start_err[0]) <= value[0] and abs(start_err[1]) <= value[1]:
                    print(
                        f"    kc {100 * value[0]:.3g} %, mu {100 * value[1]:.3g} %: met by the "
                        "equation-error start, before any simulation (all methods)"
                    )
                    continue
                parts = []
                for method, hits in reached.items():
                    hit = hits[level]
                    text = f"{hit:.0f}" if hit is not None else f">{totals[method]:.0f}"
                    if method != "LM" and lm:
                        ratio_text = (
                            f"{hit / lm:.1f}x"
                            if hit is not None
                            else (f">{totals[method] / lm:.1f}x")
                        )
                        text += f" ({ratio_text} LM)"
                    parts.append(f"{method} {text}")
                print(
                    f"    revolutions to kc {100 * value[0]:.3g} %, mu {100 * value[1]:.3g} %: "
                    + "; ".join(parts)
                )
            summary.append((name, noise, ok, fit.wall_time))
    print("\nacceptance (accuracy, under a minute):")
    for name, noise, ok, seconds in summary:
        print(
            f"  {name:<6} noise {noise:<5g} {'pass' if ok and seconds < 60 else 'FAIL'}"
            f"  ({seconds:.1f} s)"
        )


if __name__ == "__main__":
    main()
