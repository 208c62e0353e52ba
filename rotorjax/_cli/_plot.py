"""`rotorjax plot FILE`: redraw the figures of a saved result file."""

from pathlib import Path

from ._args import UserError, add_force, epilog, formatter, positive_float, positive_int
from ._runs import check_out, prepare, use_agg


def add_parser(sub) -> None:
    plot = sub.add_parser(
        "plot",
        help="redraw a saved result file (.nc) as PNG figures",
        description="Redraw the figures of a result file written by rotorjax.save or by "
        "demo, simulate, sweep or identify: a response's four panels and orbit, a sweep's "
        "bifurcation diagrams (and cascade, with --spectra), a regime map (rotorjax map's "
        "map.nc), basins, a fit's orbits, a branch.",
        epilog=epilog(
            "rotorjax plot runs/RUN/sweep.nc", what=" (unreadable file)", run_folder=False
        ),
        formatter_class=formatter,
    )
    plot.add_argument("file", help="a result file (.nc)")
    plot.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default: the file's)"
    )
    plot.add_argument(
        "--delta",
        type=positive_float,
        default=None,
        help="clearance (m), for a measured orbit file",
    )
    plot.add_argument(
        "--dpi", type=positive_int, default=120, help="resolution (default: %(default)s)"
    )
    add_force(plot, "figures drawn earlier from the same file")
    plot.set_defaults(run=run)


def run(args) -> int:
    """Redraw a result file written by `rotorjax.save` (or by any command here) as PNGs
    next to it, or in --out."""
    use_agg()
    import matplotlib.pyplot as plt

    from .. import load
    from ..plot import redraw

    path = Path(args.file)
    out = Path(args.out) if args.out else path.parent
    check_out(out)
    try:
        result = load(path)
        figures = redraw(result, delta=args.delta)
    except (FileNotFoundError, TypeError, ValueError) as error:
        raise UserError(str(error)) from None
    targets = {name: f"{path.stem}_{name}.png" for name in figures}
    prepare(out, args, tuple(targets.values()))
    out.mkdir(parents=True, exist_ok=True)
    print(f"rotorjax plot: {path} holds a {type(result).__name__}")
    for name, figure in figures.items():
        target = out / targets[name]
        figure.savefig(target, dpi=args.dpi)
        plt.close(figure)
        print(f"  wrote {target}")
    return 0
