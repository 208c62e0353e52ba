"""The `rotorjax` command line: `rotorjax demo`, and one subcommand per task."""

import argparse
import sys
import time
from pathlib import Path


def _demo(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from . import presets, save, simulate
    from .plot import response_figure

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = presets.symmetric(1, c=4820.0)
    print(
        "rotorjax demo: Varney & Green (2015) Fig. 4, symmetric parameter set 1, "
        f"c = 4820.0 N s/m (zeta = {float(params.zeta):.3f}), n = 1.54 omega_n; "
        f"{args.revolutions} revolutions, keeping the last {args.keep}."
    )
    start = time.perf_counter()
    response = simulate(params, 1.54, revolutions=args.revolutions, keep=args.keep)
    response.check()
    elapsed = time.perf_counter() - start
    data = out / "fig04_period2.nc"
    save(response, data, attrs={"case": "Varney & Green (2015) Fig. 4, period 2"})
    figure = out / "fig04_period2.png"
    response_figure(response).savefig(figure, dpi=120)
    print(f"  integrated in {elapsed:.2f} s (compilation included), {int(response.num_steps)} steps")
    print("  Poincaré points (ux/delta, uy/delta), last 4 revolutions:")
    for point in np.asarray(response.poincare[-4:]):
        print(f"    {point[0] / float(params.delta):+.6f}  {point[2] / float(params.delta):+.6f}")
    print(f"  wrote {data}")
    print(f"  wrote {figure}")
    return 0


def _simulate(args) -> int:
    import matplotlib

    matplotlib.use("Agg")

    from . import classify, poincare_period, presets, save, simulate
    from .plot import response_figure

    names = ("c", "zeta", "e", "g")
    overrides = {k: getattr(args, k) for k in names if getattr(args, k) is not None}
    start = time.perf_counter()
    try:
        params = presets.by_name(args.preset, **overrides)
        response = simulate(params, args.speed_ratio, revolutions=args.revolutions, keep=args.keep)
    except (TypeError, ValueError) as error:
        print(f"rotorjax simulate --preset {args.preset}: {error}", file=sys.stderr)
        return 2
    if not bool(response.success):
        print(f"rotorjax simulate: the solve failed: {response.reason}", file=sys.stderr)
        return 1
    elapsed = time.perf_counter() - start
    verdict = classify(response)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{args.preset}_n{args.speed_ratio:g}"
    data = out / f"{stem}.nc"
    period = poincare_period(response.poincare, params.delta)
    save(response, data, attrs={"classification": verdict, "period": int(period)})
    figure = out / f"{stem}.png"
    response_figure(response, classification=verdict).savefig(figure, dpi=120)
    print(
        f"rotorjax simulate: {args.preset}, n = {args.speed_ratio:g} omega_bar, "
        f"zeta = {float(params.zeta):.4g}: {verdict}"
    )
    print(f"  integrated {args.revolutions} revolutions in {elapsed:.2f} s (compilation included)")
    print(f"  wrote {data}")
    print(f"  wrote {figure}")
    return 0
def _identify(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from . import Orbit, identify, presets

    path = Path(args.orbit)
    if path.suffix == ".npz":
        orbit = Orbit.from_npz(path, speed=args.speed)
    else:
        if args.speed is None:
            raise SystemExit("rotorjax identify: --speed (rad/s) is required for a CSV orbit")
        orbit = Orbit.from_csv(path, speed=args.speed)
    overrides = {
        name: getattr(args, name)
        for name in ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g")
        if getattr(args, name) is not None
    }
    fit = tuple(s.strip() for s in args.fit.split(",") if s.strip())
    guess = presets.by_name(args.preset, **overrides)
    print(
        f"rotorjax identify: {path.name}, {orbit.revolutions:.1f} revolutions at "
        f"{float(orbit.speed):.6g} rad/s ({orbit.samples_per_revolution:.1f} samples/rev); "
        f"preset {args.preset}, fitting {', '.join(fit)}"
    )
    result = identify(orbit, guess, fit, window_revolutions=args.window)
    print(result.summary())
    figure = Path(args.figure) if args.figure else path.with_suffix(".fit.png")
    delta = float(result.params.delta)
    measured = np.asarray(result.measured) / delta
    model = np.asarray(result.model) / delta
    fig, axes = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    theta = np.linspace(0, 2 * np.pi, 400)
    ax = axes[0]
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.2, label="clearance")
    ax.plot(measured[:, 0], measured[:, 1], ".", ms=2, color="C0", label="measured")
    ax.plot(model[:, 0], model[:, 1], lw=0.7, color="C3", label="fitted model")
    ax.set_aspect("equal")
    ax.set_xlabel("x / δ")
    ax.set_ylabel("y / δ")
    ax.set_title("orbit")
    ax.legend(loc="upper right", fontsize="small")
    ax = axes[1]
    revolutions = np.asarray(result.t) * float(orbit.speed) / (2 * np.pi)
    ax.plot(revolutions, np.hypot(*measured.T), ".", ms=2, color="C0", label="measured")
    ax.plot(revolutions, np.hypot(*model.T), lw=0.7, color="C3", label="fitted model")
    ax.axhline(1.0, ls="--", color="k", lw=0.8)
    ax.set_xlabel("shaft revolutions, nt / 2π")
    ax.set_ylabel("r / δ")
    text = ", ".join(
        f"{n} = {float(getattr(result.params, n)):.4g} ± {float(result.stderr[n]):.2g}"
        for n in result.fit
    )
    ax.set_title(text, fontsize="small")
    ax.legend(loc="lower right", fontsize="small")
    fig.savefig(figure, dpi=120)
    print(f"  wrote {figure}")
    from ._io import save

    data = figure.with_suffix(".nc")
    save(result, data)
    print(f"  wrote {data} (rotorjax plot {data.name} redraws the orbits)")
    return 0 if bool(result.success) else 1


def _sweep(args) -> int:
    import os

    from . import _sweep as sweeps

    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        try:
            sweeps.use_cpu_cores()  # one JAX device per core, set before JAX starts
        except RuntimeError:  # JAX already started in this process (main() called from Python)
            pass
    import jax
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    from . import presets, save
    from .plot import bifurcation_figure, cascade_figure

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = presets.by_name(args.preset)
    values = np.linspace(args.start, args.stop, args.num)
    speed = {}
    if args.param not in ("speed_ratio", "speed"):
        speed = {"speed": args.speed} if args.speed is not None else {"speed_ratio": args.speed_ratio}
    held = ", ".join(f"{k} = {v:g}" for k, v in speed.items())
    print(
        f"rotorjax sweep: preset {args.preset}, {args.param} from {args.start:g} to "
        f"{args.stop:g} ({args.num} values{', ' + held if held else ''}), {args.revolutions} "
        f"revolutions keeping {args.keep}, mode {args.mode}; {len(jax.devices())} device(s)"
    )
    start = time.perf_counter()
    try:
        result = sweeps.sweep(
            params, args.param, values, revolutions=args.revolutions, keep=args.keep, mode=args.mode,
            chunk_size=args.chunk_size, store=out / "store", spectra=args.spectra, **speed,
        )  # fmt: skip
    except (TypeError, ValueError) as error:
        print(f"rotorjax sweep: error: {error}", file=sys.stderr)
        return 2
    elapsed = time.perf_counter() - start
    data = out / "sweep.nc"
    save(result, data)
    figure = out / f"bifurcation_{args.coordinate}.png"
    bifurcation_figure(result, coordinate=args.coordinate).savefig(figure, dpi=150)
    if args.spectra:
        cascade = out / "cascade.png"
        cascade_figure(result, style="map").savefig(cascade, dpi=150)
        print(f"  wrote {cascade}")
    failed = int((~np.asarray(result.success)).sum())
    print(f"  {result.values.size} members in {elapsed:.1f} s (compilation included); "
          f"{failed} failed")  # fmt: skip
    print(f"  wrote {data}\n  wrote {figure}\n  chunks in {out / 'store'} (rerun to resume)")
    return 0 if failed == 0 else 1


def _plot(args) -> int:
    """`rotorjax plot FILE`: redraw a result file written by `rotorjax.save` (or any
    command here) as PNGs next to it, or in --out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ._figures import redraw
    from ._io import load

    path = Path(args.file)
    try:
        result = load(path)
        figures = redraw(result, delta=args.delta)
    except (FileNotFoundError, TypeError, ValueError) as error:
        print(f"rotorjax plot: {error}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else path.parent
    out.mkdir(parents=True, exist_ok=True)
    print(f"rotorjax plot: {path} holds a {type(result).__name__}")
    for name, figure in figures.items():
        target = out / f"{path.stem}_{name}.png"
        figure.savefig(target, dpi=args.dpi)
        plt.close(figure)
        print(f"  wrote {target}")
    return 0


def _add_plot_command(sub) -> None:
    plot = sub.add_parser("plot", help="redraw a saved result file (.nc) as PNG figures")
    plot.add_argument("file", help="a result file written by rotorjax.save or a command")
    plot.add_argument("--out", default=None, help="output folder (default: the file's)")
    plot.add_argument("--delta", type=float, default=None,
                      help="clearance (m), for a measured orbit file")  # fmt: skip
    plot.add_argument("--dpi", type=int, default=120, help="resolution (default: %(default)s)")
    plot.set_defaults(run=_plot)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="rotorjax", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="simulate the paper's Fig. 4 case and write data + PNG")
    demo.add_argument("--out", default="rotorjax-out", help="output folder (default: %(default)s)")
    demo.add_argument("--revolutions", type=int, default=500, help="revolutions (default: %(default)s)")
    demo.add_argument("--keep", type=int, default=40, help="kept revolutions (default: %(default)s)")
    demo.set_defaults(run=_demo)

    simulate = sub.add_parser(
        "simulate", help="simulate a preset, write the result (.nc) + four-panel PNG, classify"
    )
    simulate.add_argument("--preset", required=True, help="sym1..sym6 or asym1..asym4")
    simulate.add_argument("--speed-ratio", type=float, required=True, help="n / omega_bar")
    simulate.add_argument("--c", type=float, help="damping c (N s/m), overrides the preset")
    simulate.add_argument("--zeta", type=float, help="mean damping ratio, instead of --c")
    simulate.add_argument("--e", type=float, help="eccentricity e (m), overrides the preset")
    simulate.add_argument("--g", type=float, help="gravity (m/s^2); 0 switches it off")
    simulate.add_argument(
        "--revolutions", type=int, default=1500, help="revolutions (default: %(default)s)"
    )
    simulate.add_argument(
        "--keep", type=int, default=96, help="kept revolutions (default: %(default)s)"
    )
    simulate.add_argument(
        "--out", default="rotorjax-out", help="output folder (default: %(default)s)"
    )
    simulate.set_defaults(run=_simulate)
    ident = sub.add_parser(
        "identify", help="fit contact stiffness, friction (or other fields) to a measured orbit"
    )
    ident.add_argument("orbit", help="CSV with a header t,x,y (s, m), or .npz with t, x, y")
    ident.add_argument("--preset", required=True, help="known rotor: sym1..sym6, asym1..asym4")
    ident.add_argument("--speed", type=float, help="shaft speed (rad/s)")
    ident.add_argument("--fit", default="kc,mu", help="fields to fit (default: %(default)s)")
    ident.add_argument("--window", type=float, default=0.5, help="revolutions per shooting window")
    ident.add_argument("--figure", help="output PNG (default: next to the orbit file)")
    for name in ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g"):
        ident.add_argument(f"--{name}", type=float, help=f"override the preset's {name} (SI)")
    ident.set_defaults(run=_identify)

    sw = sub.add_parser("sweep", help="bifurcation diagram: Poincaré points against a parameter")
    sw.add_argument("--preset", default="asym2", help="parameter set, sym1..sym6 or asym1..asym4 "
                    "(default: %(default)s; sym1 and sym2 need c, not settable here)")
    sw.add_argument("--param", default="kxx/kyy", help="control: speed_ratio, speed, a "
                    "RotorParams field, kxx/kyy or kxy/kyy (default: %(default)s)")
    sw.add_argument("--from", dest="start", type=float, required=True, help="first value")
    sw.add_argument("--to", dest="stop", type=float, required=True, help="last value")
    sw.add_argument("--num", type=int, default=200, help="values (default: %(default)s)")
    sw.add_argument("--speed-ratio", type=float, default=2.0, help="n / omega_bar of each "
                    "member when the control is not the speed (default: %(default)s, Fig. 18)")
    sw.add_argument("--speed", type=float, default=None, help="or n in rad/s, the same for all")
    sw.add_argument("--revolutions", type=int, default=500, help="revolutions (default: %(default)s)")
    sw.add_argument("--keep", type=int, default=100, help="Poincaré points (default: %(default)s)")
    sw.add_argument("--mode", choices=("independent", "follow"), default="independent")
    sw.add_argument("--chunk-size", type=int, default=None, help="members per chunk")
    sw.add_argument("--coordinate", choices=("ux", "uy"), default="ux")
    sw.add_argument("--spectra", action="store_true", help="keep each member's full spectrum "
                    "and draw the cascade (cascade.png)")  # fmt: skip
    sw.add_argument("--out", default="rotorjax-sweep", help="output folder (default: %(default)s)")
    sw.set_defaults(run=_sweep)
    _add_plot_command(sub)

    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
