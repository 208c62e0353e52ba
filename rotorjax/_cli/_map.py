"""`rotorjax map`: a two-parameter grid of members, each classified with its largest
Lyapunov exponent; the regime map and its data, resumable through RUN/store."""

import argparse
import math
import time
from pathlib import Path

from ._args import (
    UserError,
    control,
    add_chunk_size,
    add_integration,
    add_out,
    add_rotor,
    epilog,
    fe_controls,
    formatter,
    given_speed,
)
from ._fe import library_control, rubs
from ._rotor import placeholders, rotor, source
from ._runs import (
    RECORDS,
    Run,
    failed_members,
    folder_name,
    prepare,
    short_number,
    speed_parts,
    stored,
    use_agg,
    use_every_core,
    write_records,
)

OUTPUTS = RECORDS + ("map.nc", "regime_map.png")


def axis(text: str) -> tuple[str, float, float, int]:
    """``CONTROL:FROM:TO:NUM`` of `rotorjax map`'s --x and --y: a control of a preset
    (`rotorjax.CONTROLS`) or of an FE rotor (`fe_controls`, a rub's NAME.<field>; which one
    the rotor takes is checked with the rotor)."""
    parts = text.split(":")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"expected CONTROL:FROM:TO:NUM, got {text!r}")
    name, start, stop, num = parts
    control(name)
    try:
        start, stop, num = float(start), float(stop), int(num)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"FROM and TO must be numbers, NUM an integer: {text!r}"
        ) from None
    if not (math.isfinite(start) and math.isfinite(stop)) or num < 1:
        raise argparse.ArgumentTypeError(f"FROM, TO finite and NUM >= 1: {text!r}")
    return name, start, stop, num


def add_parser(sub) -> None:
    regimes = sub.add_parser(
        "map",
        help="regime map: every member of a two-parameter grid classified",
        description="A two-parameter grid of members, each with its largest Lyapunov "
        "exponent; writes RUN/map.nc (classification, exponents, Poincaré points; `rotorjax plot` redraws it), "
        "RUN/regime_map.png and RUN/params.json; resumable (RUN/store).",
        epilog=epilog(
            "rotorjax map --preset asym2 --x speed_ratio:1:3:200 --y kxx/kyy:0.05:1:200 --out DIR",
            more=", the two axes",
            what=" (some members failed; they are flagged in map.nc)",
        ),
        formatter_class=formatter,
    )
    add_rotor(
        regimes, preset_default="asym2", speed_help=" when neither axis is the speed (default: 2)"
    )
    regimes.add_argument(
        "--x",
        type=axis,
        required=True,
        metavar="CONTROL:FROM:TO:NUM",
        help="horizontal axis, e.g. speed_ratio:1:3:200",
    )
    regimes.add_argument(
        "--y",
        type=axis,
        required=True,
        metavar="CONTROL:FROM:TO:NUM",
        help="vertical axis, e.g. kxx/kyy:0.05:1:200",
    )
    add_integration(regimes, 1000, 500)
    add_chunk_size(regimes)
    add_out(regimes, "rotorjax-map")
    regimes.set_defaults(run=run)


def _speed_and_varied(args) -> tuple[dict, list[str]]:
    """The speed each member runs at (none where an axis is the speed) and the parameters
    the two axes vary."""
    from .._model._controls import CONTROLS, RATIOS

    (xname, *_), (yname, *_) = args.x, args.y
    if xname == yname:
        raise UserError("--x and --y must be different controls")
    for flag, name in (("--x", xname), ("--y", yname)):
        if args.rotor is not None and not rubs(args) and name not in fe_controls():
            raise UserError(
                f"{flag}: an FE rotor's map varies two of {', '.join(fe_controls())}, got {name!r}"
            )
        if args.rotor is None and name not in CONTROLS:
            raise UserError(
                f"{flag}: {name} is a control of an FE rotor (--rotor FILE); a preset's map "
                f"varies two of {', '.join(CONTROLS)}"
            )
    speed = given_speed(args)
    varies_speed = {xname, yname} & {"speed_ratio", "speed"}
    if varies_speed and speed:
        raise UserError("a map axis is the speed: leave out --speed/--speed-ratio")
    if not varies_speed and not speed:
        speed = {"speed_ratio": 2.0}
    varied = [RATIOS.get(n, (n,))[0] for n in (xname, yname)]
    if args.keep >= args.revolutions:
        raise UserError(f"--keep must be < --revolutions ({args.revolutions}), got {args.keep}")
    return speed, varied


def run(args) -> int:
    """Sweep the grid with exponents; write RUN/map.nc, RUN/regime_map.png and the run
    records; exit 1 where members failed."""
    speed, varied = _speed_and_varied(args)
    (xname, x0, x1, xn), (yname, y0, y1, yn) = args.x, args.y
    params, given = rotor(args, extra=placeholders(args, varied))
    xlib, ylib = xname, yname  # the library's names of the axes (a rub's NAME.kc)
    if args.rotor is not None:
        xlib = library_control(args, params, "--x", xname)
        ylib = library_control(args, params, "--y", yname)
    parts = ["map", *_axis_parts(args.x), *_axis_parts(args.y), *speed_parts(speed)]
    folder = Path(args.out) / folder_name(args, given, *parts, skip=set(varied))
    prepare(folder, args, OUTPUTS, store=True)
    use_every_core()
    import numpy as np

    use_agg()
    from .. import save, sweep
    from ..plot import regime_map

    xs, ys = np.linspace(x0, x1, xn), np.linspace(y0, y1, yn)
    settings = {"revolutions": args.revolutions, "keep": args.keep, "max_steps": args.max_steps}
    print(
        f"rotorjax map: {source(args)}, {xname} {x0:g}..{x1:g} ({xn}) x {yname} "
        f"{y0:g}..{y1:g} ({yn}), {args.revolutions} revolutions, exponents over the last "
        f"{args.keep}"
    )
    start = time.perf_counter()
    result = stored(
        folder,
        sweep,
        params,
        {xlib: xs, ylib: ys},
        lyapunov=True,
        chunk_size=args.chunk_size,
        store=folder / "store",
        **speed,
        **settings,
    )
    elapsed = time.perf_counter() - start
    record = write_records(
        Run(args, params, given, folder),
        x=[xname, x0, x1, xn],
        y=[yname, y0, y1, yn],
        chunk_size=args.chunk_size,
        **speed,
        **settings,
    )
    data = save(result, folder / "map.nc")  # `rotorjax plot RUN/map.nc` redraws the maps
    figure = folder / "regime_map.png"
    regime_map(result).savefig(figure, dpi=120)
    failed = int((~np.asarray(result.success)).sum())
    kinds, counts = np.unique(result.classification, return_counts=True)
    print(
        f"  {xn * yn} members in {elapsed:.1f} s (compilation included); {failed} failed; "
        + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts))
    )
    for path in (record, data, figure):
        print(f"  wrote {path}")
    return failed_members("map", failed, xn * yn, data)


def _axis_parts(axis: tuple[str, float, float, int]) -> list[str]:
    """The run-name parts of one axis: its control, its range and its number of values."""
    name, start, stop, num = axis
    return [name, short_number(start), short_number(stop), str(num)]
