"""Regime-map benchmark: a two-parameter sweep with and without Lyapunov exponents against
the numba DOPRI5 loop doing the same integration.

The map of the issue: asymmetric set 2, n/ω̄ in [1, 3] x kxx/kyy in [0.05, 1], N1 x N2
members, `revolutions` each (`transient` discarded first, the rest averaged / kept). The
sizes are arguments: the full 200 x 200 x 1000 map is meant for an otherwise idle machine;
a smaller run is extrapolated to it linearly in members x revolutions and the output says
so (compilation is reported separately and not extrapolated).

Printed: wall time of each run, cost per member-revolution (µs) of the plain sweep,
the sweep with exponents and the numba loop (one core, a subset of the members, same
revolutions), the ratio exponents / plain, and the extrapolated wall time of the full map
against the 15-minute target (and the 3x target on the exponents' cost).

    python benchmarks/regime_map.py --n1 16 --n2 16 --revolutions 200 --transient 100
    python benchmarks/regime_map.py ... --markdown docs/benchmarks.md   # also write its section

`--balance off` runs the sweeps without their cost ordering (`sweep(balance=False)`), to
measure what it buys; the default is the sweep's own (on for 1024 members or more).
"""

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import rotorjax  # noqa: E402
from _report import recorded  # noqa: E402

FULL = dict(n1=200, n2=200, revolutions=1000, transient=500)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n1", type=int, default=16, help="speed values (default %(default)s)")
    parser.add_argument("--n2", type=int, default=16, help="kxx/kyy values (default %(default)s)")
    parser.add_argument("--revolutions", type=int, default=200)
    parser.add_argument("--transient", type=int, default=100)
    parser.add_argument(
        "--tolerance-revolutions",
        type=int,
        default=0,
        help="lyapunov's tolerance check per member (default 0)",
    )
    parser.add_argument(
        "--chunk-size",
        type=int,
        default=64,
        help="members per chunk (default %(default)s); the untimed warm-up compiles this width",
    )
    parser.add_argument(
        "--numba-members",
        type=int,
        default=8,
        help="members the numba loop integrates (its cost is per member)",
    )
    parser.add_argument(
        "--balance",
        choices=("auto", "on", "off"),
        default="auto",
        help="the sweeps' cost ordering (default: the sweep's own choice)",
    )
    parser.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write this run's output as its section of PATH",
    )
    args = parser.parse_args(argv)
    with recorded(args.markdown, "regime_map", argv):
        return _run(args)


def _run(args) -> int:
    try:
        rotorjax.use_cpu_cores()
    except RuntimeError:
        pass
    import jax
    from _baselines import numba_dopri5_sweep

    n1, n2, R, T = args.n1, args.n2, args.revolutions, args.transient
    keep = R - T
    params = rotorjax.presets.asymmetric(2)
    speeds = np.linspace(1.0, 3.0, n1)
    ratios = np.linspace(0.05, 1.0, n2)
    controls = {"speed_ratio": speeds, "kxx/kyy": ratios}
    members = n1 * n2
    print(
        f"regime map benchmark: asymmetric set 2, {n1} x {n2} members (n/ω̄ 1..3 x "
        f"kxx/kyy 0.05..1), {R} revolutions ({T} transient, {keep} kept/averaged), "
        "rtol 1e-9, atol 1e-13"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"  jax {jax.__version__}, {len(jax.devices())} x {jax.devices()[0].platform} "
        f"devices, {os.cpu_count()} cores, load average {load:.1f} at start"
    )

    chunk = min(args.chunk_size, members)
    balance = {"auto": None, "on": True, "off": False}[args.balance]
    # What the sweep decides for these sizes (see `sweep`'s `balance`).
    balanced = (members >= 1024 and members >= 4 * chunk) if balance is None else balance
    print(f"  cost ordering (balance): {'on' if balanced else 'off'}")

    def timed(**kwargs):
        kwargs = dict(revolutions=R, keep=keep, chunk_size=chunk, progress=False) | kwargs
        start = time.perf_counter()
        # Warm-up (compilation, the cost ordering's short solve's too, + one chunk of the
        # same width), not timed.
        rotorjax.sweep(
            params,
            {"speed_ratio": speeds[:1], "kxx/kyy": np.linspace(0.05, 1.0, chunk)},
            balance=balanced,
            **kwargs,
        )
        first = time.perf_counter() - start
        kwargs["balance"] = balance
        start = time.perf_counter()
        result = rotorjax.sweep(params, controls, **kwargs)
        return result, time.perf_counter() - start, first

    plain, t_plain, c_plain = timed()
    with_exp, t_exp, c_exp = timed(lyapunov=True, tolerance_revolutions=args.tolerance_revolutions)

    # numba: the same integration (all R revolutions, Poincaré points of the last `keep`)
    # for a subset of the members, one after another on one core.
    fields = ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")
    flat = [(s, q) for s in speeds for q in ratios]
    pick = np.linspace(0, members - 1, min(args.numba_members, members)).astype(int)
    rows = []
    for i in pick:
        s, q = flat[i]
        p = rotorjax._model._rigid.as_model(params).with_control("kxx/kyy", q).public
        rows.append([float(getattr(p, f)) for f in fields] + [s * float(p.omega_bar)])
    P = np.array(rows)
    x0 = np.asarray(
        jax.vmap(rotorjax.static_state)(
            rotorjax.RotorParams(**{f: P[:, k] for k, f in enumerate(fields)})
        )
    )
    numba_dopri5_sweep(P[:1], x0[:1], 2, 1)  # compile
    start = time.perf_counter()
    numba_dopri5_sweep(P, x0, R, keep)
    t_numba = time.perf_counter() - start

    per = 1e6 / (members * R)
    us_plain, us_exp = t_plain * per, t_exp * per
    us_numba = t_numba * 1e6 / (len(pick) * R)
    ok_plain = int(np.sum(np.asarray(plain.success)))
    ok_exp = int(np.sum(np.asarray(with_exp.success)))
    labels = with_exp.classification
    kinds, counts = np.unique(labels, return_counts=True)

    print(f"\n  {'':38s} {'wall (s)':>9s} {'µs / member-rev':>16s}  ok")
    print(f"  {'rotorjax.sweep (plain)':38s} {t_plain:9.1f} {us_plain:16.2f}  {ok_plain}/{members}")
    print(
        f"  {'rotorjax.sweep(lyapunov=True)':38s} {t_exp:9.1f} {us_exp:16.2f}  {ok_exp}/{members}"
    )
    print(
        f"  {'numba DOPRI5 loop, 1 core (plain)':38s} {t_numba:9.1f} {us_numba:16.2f}  "
        f"({len(pick)} members)"
    )
    print(
        f"  untimed warm-up (compilation + one chunk): plain {c_plain:.1f} s, with exponents "
        f"{c_exp:.1f} s"
    )
    print(f"  exponents / plain: {t_exp / t_plain:.2f} x (target <= 3)")
    print(
        f"  rotorjax plain / numba per member-revolution: {us_plain / us_numba:.2f} x; "
        f"with exponents / numba plain: {us_exp / us_numba:.2f} x"
    )
    print("  classification: " + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts)))
    full = FULL["n1"] * FULL["n2"] * FULL["revolutions"]
    measured = members * R
    if measured == full:
        print(f"\n  full map measured: {t_exp / 60:.1f} min with exponents (target < 15)")
    else:
        scale = full / measured
        print(
            f"\n  EXTRAPOLATED (not measured) to the full {FULL['n1']} x {FULL['n2']} map, "
            f"{FULL['revolutions']} revolutions ({FULL['transient']} transient): x{scale:.0f} "
            "the member-revolutions of this run"
        )
        print(
            f"    with exponents: {t_exp * scale / 60:.1f} min (target < 15), "
            f"plain: {t_plain * scale / 60:.1f} min, numba loop on one core: "
            f"{us_numba * full / 1e6 / 60:.1f} min"
        )
        print(
            "    (linear in members x revolutions; the transient/window split of this run is "
            f"{T}/{keep}, the full map's 500/500; on a machine under the load above)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
